//! The cart-pole twin: URDF `assets/cartpole.urdf` in Rapier, the analytic model of the
//! course notes' §5.2 beside it, LQR or cascaded PID on both.
//!
//! State everywhere: `[p, θ, ṗ, θ̇]` (cart position, pole tilt from upright — positive
//! towards +x — and rates); input `[F]`, the force on the cart along +x.

mod controller;
pub mod excitation;
mod experiment;
mod export;
mod params;
mod plants;
mod robot;
pub mod robustness;
mod scenario;
mod summary;
mod sweeps;
mod validation;

pub use controller::CascadedPid;
pub use experiment::{CartPoleExperiment, MODEL, STATES, STATE_NAMES};
pub use params::{params_from_urdf, CART_JOINT, CART_LINK, POLE_JOINT, POLE_LINK};
pub use plants::{model_link_poses, physics_cartpole, PhysicsCartPole};
pub use scenario::{
    CartPoleScenario, ControllerKind, InitialState, LqrSettings, PhysicsScales, PidSettings,
    RESET_RANGES,
};
pub use summary::{summarise, summary_markdown, PlantMetrics, Summary};
pub use sweeps::{
    first_angle_exceeding, linearisation_sweep, physics_recovers, recoverable_angle, sweep_table,
    SweepRow, SweepSettings,
};
pub use validation::{physics_linearization, seed_linearization};
