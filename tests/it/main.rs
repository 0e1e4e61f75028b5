//! Every integration test of twinlab in one binary (one link step instead of one per file):
//! a module per robot and per command, and [`common`], what they share.

mod common;

mod acrobot;
mod bad_input;
mod bad_input_properties;
mod ballbot;
mod ballbot_loads;
mod cartpole_control;
mod cartpole_dynamics;
mod cartpole_linearisation;
mod cartpole_passive;
mod determinism;
mod engine_stage;
mod env;
mod export;
mod fit_termination;
mod identify;
mod identify_ulog;
mod import_graph;
mod installed;
mod interruption;
mod lab;
mod layout;
mod long_runs;
mod parquet;
mod particle;
mod passive;
mod quadrotor;
mod quadrotor_linearisation;
mod recording;
mod sweep_shards;
mod vehicle;
