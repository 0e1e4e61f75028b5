//! [`Lab`]: the one implementation of the lab commands, for any [`Robot`].

use crate::bench::bench_twin;
use crate::capabilities::{Capabilities, Studies};
use crate::engine::{EngineDrive, EngineStart};
use crate::env::{Env, RobotEnv};
use crate::interface::LabRobot;
use crate::outputs::{
    lab_err, typed, untyped, BenchOutput, LabError, LinearizationOutput, LinearizationSource,
    ReportSection, RunOutput,
};
use crate::robot::Robot;
use crate::run::Run;
use crate::twin::Saturation;
use std::marker::PhantomData;
use std::path::Path;
use twinlab_sim::assets::AssetRef;

/// Any [`Robot`] as a [`LabRobot`]: `run` with a recording finished even when the run
/// fails, CSV columns named `<role>.<signal>`, the summary JSON with signals and
/// provenance, `evaluate` for sweeps, `linearize`, `validate`, `bench`, `export mjcf` and
/// environments.
pub struct Lab<R>(PhantomData<fn() -> R>);

impl<R: Robot> Default for Lab<R> {
    fn default() -> Self {
        Self(PhantomData)
    }
}

impl<R: Robot> Lab<R> {
    /// The lab of robot `R`.
    pub fn new() -> Self {
        Self::default()
    }

    /// The lab of robot `R`, boxed for a [`crate::interface::Registry`].
    pub fn boxed() -> Box<dyn LabRobot> {
        Box::new(Self::new())
    }

    fn err(&self) -> impl Fn(&dyn std::fmt::Display) -> LabError {
        lab_err(R::NAME)
    }

    /// The prepared experiment of a scenario value.
    pub fn experiment(&self, v: &toml::Value) -> Result<R, LabError> {
        R::build(typed(R::NAME, v)?).map_err(|e| self.err()(&e))
    }

    /// The summary JSON with the robot's signals, the run's telemetry and its provenance
    /// added.
    fn summary_json(&self, exp: &R, run: &Run, mut json: serde_json::Value) -> serde_json::Value {
        let groups = exp.capabilities();
        let notes = groups.studies.map_or(&[][..], |s| s.metric_notes());
        if let serde_json::Value::Object(map) = &mut json {
            map.entry("robot").or_insert_with(|| R::NAME.into());
            let telemetry: serde_json::Map<String, serde_json::Value> = run
                .plants
                .iter()
                .map(|p| {
                    let names: Vec<&str> = p.telemetry.iter().map(|c| c.name.as_str()).collect();
                    (p.label.clone(), serde_json::json!(names))
                })
                .collect();
            map.insert(
                "signals".into(),
                serde_json::json!({ "states": R::STATES, "inputs": R::INPUTS, "telemetry": telemetry }),
            );
            // A metric the run could not define is NaN (null in JSON): say why, where the
            // robot knows.
            let undefined: serde_json::Map<String, serde_json::Value> = map
                .get("metrics")
                .and_then(|m| m.as_object())
                .into_iter()
                .flatten()
                .filter(|(_, v)| v.is_null())
                .filter_map(|(name, _)| {
                    let note = notes.iter().find(|(m, _)| m == name)?.1;
                    Some((name.clone(), serde_json::json!(note)))
                })
                .collect();
            if !undefined.is_empty() {
                map.insert("undefined_metrics".into(), undefined.into());
            }
            if let Some(t) = run.timings.interrupted_at {
                map.insert(
                    "interrupted".into(),
                    serde_json::json!({ "at": t, "reason": "stopped by a signal" }),
                );
            }
            if let Some(every) = run.timings.thinned_to {
                map.insert(
                    "thinned".into(),
                    serde_json::json!({
                        "every": every,
                        "bound": crate::history::DEFAULT_KEPT_TICKS,
                        "reason": format!(
                            "the run was longer than {} control ticks: its tables and metrics \
                             keep one control tick in {every}, and the last, so that memory stays flat \
                             (the recording keeps its own period)",
                            crate::history::DEFAULT_KEPT_TICKS
                        ),
                    }),
                );
            }
            let assets: Vec<AssetRef> =
                assets_of(&groups).iter().map(|p| AssetRef::of(p)).collect();
            let mut provenance = crate::provenance::json();
            provenance["assets"] = serde_json::json!(assets);
            provenance["seeds"] = seeds_of(&groups)
                .into_iter()
                .map(|(what, seed)| (what, serde_json::json!(seed)))
                .collect::<serde_json::Map<_, _>>()
                .into();
            map.insert("provenance".into(), provenance);
        }
        json
    }

    /// The experiment of the default scenario, which answers what the robot has whatever
    /// the scenario (its linearisation sources, its report).
    fn default_experiment(&self) -> Result<R, LabError> {
        R::build(R::Scenario::default()).map_err(|e| self.err()(&e))
    }

    /// The robot's report section with its random numbers drawn from `seed` (none: the
    /// fixed ones), or the error of a robot without one.
    fn section(&self, seed: Option<u64>) -> Result<ReportSection, LabError> {
        let exp = self.default_experiment()?;
        let none = || LabError {
            robot: R::NAME,
            message: "no validation report for this robot".into(),
        };
        let studies = exp.capabilities().studies.ok_or_else(none)?;
        studies
            .validate(seed)
            .map_err(|e| self.err()(&e))?
            .ok_or_else(none)
    }

    /// The export group of `exp`, or the error of a robot without one.
    fn export_of<'a>(&self, exp: &'a R) -> Result<&'a dyn crate::capabilities::Export, LabError> {
        exp.capabilities().export.ok_or_else(|| LabError {
            robot: R::NAME,
            message: "no MJCF export for this robot: it has no export group".into(),
        })
    }
}

/// The files a robot's experiment is built from ([`crate::capabilities::Provenance`]).
fn assets_of(groups: &Capabilities<'_>) -> Vec<std::path::PathBuf> {
    groups.provenance.map(|p| p.assets()).unwrap_or_default()
}

/// The seeds of a robot's experiment.
fn seeds_of(groups: &Capabilities<'_>) -> Vec<(String, u64)> {
    groups.provenance.map(|p| p.seeds()).unwrap_or_default()
}

/// What `bench` ran, by default: the robot's name and timing.
fn bench_description<R: Robot>(exp: &R) -> String {
    let own = exp
        .capabilities()
        .studies
        .and_then(Studies::bench_description);
    own.unwrap_or_else(|| {
        let t = exp.timing();
        format!(
            "{}, physics every {} s ({} substeps), control every {} s, recording off",
            R::NAME,
            t.dt,
            t.substeps,
            t.control_period
        )
    })
}

/// Runs `run` with a recorder writing `rrd` (if given), finishing the recording even when
/// the run fails so that what was logged stays readable; errors name `robot`.
pub fn record_run<T, E: std::fmt::Display>(
    robot: &'static str,
    app_id: &str,
    rrd: Option<&Path>,
    run: impl FnOnce(Option<&twinlab_record::Recorder>) -> Result<T, E>,
) -> Result<T, LabError> {
    let rec = rrd
        .map(|p| twinlab_record::Recorder::create(app_id, p))
        .transpose()
        .map_err(|e| lab_err(robot)(&e))?;
    let result = run(rec.as_ref());
    if let Some(rec) = rec {
        rec.finish().map_err(|e| lab_err(robot)(&e))?;
    }
    result.map_err(|e| lab_err(robot)(&e))
}

impl<R: Robot> LabRobot for Lab<R> {
    fn name(&self) -> &'static str {
        R::NAME
    }
    fn describe(&self) -> &'static str {
        R::DESCRIPTION
    }
    fn default_scenario(&self) -> toml::Value {
        untyped(R::NAME, &R::Scenario::default()).unwrap_or(toml::Value::Table(Default::default()))
    }
    fn parse_scenario(&self, text: &str, source_name: &str) -> Result<toml::Value, LabError> {
        crate::scenario::parse_value::<R::Scenario>(text, source_name).map_err(|e| self.err()(&e))
    }
    fn check_scenario(&self, v: &toml::Value) -> Result<(), LabError> {
        self.experiment(v).map(|_| ())
    }
    fn seeds(&self, v: &toml::Value) -> Result<Vec<(String, u64)>, LabError> {
        Ok(seeds_of(&self.experiment(v)?.capabilities()))
    }
    fn assets(&self, v: &toml::Value) -> Result<Vec<AssetRef>, LabError> {
        let exp = self.experiment(v)?;
        Ok(assets_of(&exp.capabilities())
            .iter()
            .map(|p| AssetRef::of(p))
            .collect())
    }
    fn run_keeping(
        &self,
        v: &toml::Value,
        rrd: Option<&Path>,
        history: crate::history::History,
    ) -> Result<RunOutput, LabError> {
        let exp = self.experiment(v)?;
        let app_id = format!("twinlab_{}", R::NAME);
        let (run, summary) = record_run(R::NAME, &app_id, rrd, |rec| {
            let run = crate::runner::run_keeping(&exp, rec, history).map_err(|e| e.to_string())?;
            let summary = exp.summary(&run).map_err(|e| e.to_string())?;
            if let Some(rec) = rec {
                rec.markdown("summary", &summary.markdown)
                    .map_err(|e| e.to_string())?;
            }
            Ok::<_, String>((run, summary))
        })?;
        Ok(RunOutput {
            markdown: summary.markdown,
            json: self.summary_json(&exp, &run, summary.json),
            series: run.columns(R::STATES, R::INPUTS),
        })
    }
    fn evaluate(&self, v: &toml::Value) -> Result<Vec<(String, f64)>, LabError> {
        let exp = self.experiment(v)?;
        let own = match exp.capabilities().studies {
            Some(studies) => studies.evaluate().map_err(|e| self.err()(&e))?,
            None => None,
        };
        match own {
            Some(metrics) => Ok(metrics),
            None => {
                let run = crate::runner::run(&exp, None).map_err(|e| self.err()(&e))?;
                Ok(exp.metrics(&run))
            }
        }
    }
    fn linearizations(
        &self,
        v: &toml::Value,
        sources: &[LinearizationSource],
    ) -> Result<Vec<LinearizationOutput>, LabError> {
        let exp = self.experiment(v)?;
        let studies = exp.capabilities().studies;
        sources
            .iter()
            .map(|source| {
                let lin = match studies {
                    Some(s) => s.linearize(*source).map_err(|e| self.err()(&e))?,
                    None => None,
                };
                lin.ok_or_else(|| LabError {
                    robot: R::NAME,
                    message: format!("no `{}` linearisation for this robot", source.name()),
                })
            })
            .collect()
    }
    fn metric_notes(&self) -> Vec<(&'static str, &'static str)> {
        let exp = self.default_experiment().ok();
        let notes = exp.as_ref().and_then(|e| e.capabilities().studies);
        notes.map(|s| s.metric_notes().to_vec()).unwrap_or_default()
    }
    fn linearization_sources(&self) -> Vec<LinearizationSource> {
        let exp = self.default_experiment().ok();
        let studies = exp.as_ref().and_then(|e| e.capabilities().studies);
        studies
            .map(|s| s.linearization_sources().to_vec())
            .unwrap_or_default()
    }
    fn validate(&self) -> Result<ReportSection, LabError> {
        self.section(None)
    }
    fn validate_seeded(&self, seed: u64) -> Result<ReportSection, LabError> {
        self.section(Some(seed))
    }
    fn report_seeds(&self, seed: Option<u64>) -> Vec<(String, u64)> {
        let exp = self.default_experiment().ok();
        let studies = exp.as_ref().and_then(|e| e.capabilities().studies);
        studies.map(|s| s.report_seeds(seed)).unwrap_or_default()
    }
    fn export_mjcf(&self, v: &toml::Value) -> Result<String, LabError> {
        let exp = self.experiment(v)?;
        let export = self.export_of(&exp)?;
        let mut options = export.mjcf_options().map_err(|e| self.err()(&e))?;
        // The step the engine integrates: the physics step over its substeps, from the one
        // source of timing (a robot's options do not set it).
        let t = exp.timing();
        options.timestep = t.dt / t.substeps as f64;
        twinlab_sim::mjcf::to_mjcf(export.physics_urdf(), &options).map_err(|e| self.err()(&e))
    }
    fn engine_drive(
        &self,
        v: &toml::Value,
    ) -> Result<(EngineDrive, crate::timing::Timing), LabError> {
        let exp = self.experiment(v)?;
        let no_stage = || LabError {
            robot: R::NAME,
            message: "no engine stage: this robot's physics cannot be run on a second engine"
                .into(),
        };
        let stage = match exp.capabilities().export {
            Some(export) => export.engine_stage().map_err(|e| self.err()(&e))?,
            None => return Err(no_stage()),
        };
        let mut twin = exp.twin(false).map_err(|e| self.err()(&e))?;
        let physics = twin.members.swap_remove(0);
        let start = physics
            .plant
            .world()
            .map(EngineStart::of_world)
            .ok_or_else(no_stage)?;
        let drive = EngineDrive {
            controller: physics.controller,
            saturation: Saturation(nalgebra::DVector::from_vec(exp.input_limits())),
            stage,
            start,
            states: R::STATES,
            inputs: R::INPUTS,
        };
        Ok((drive, exp.timing()))
    }
    fn metrics_of(
        &self,
        v: &toml::Value,
        trajectory: crate::twin::Trajectory,
    ) -> Result<Vec<(String, f64)>, LabError> {
        let exp = self.experiment(v)?;
        let (n, m) = (R::STATES.len(), R::INPUTS.len());
        let bad = |what: &str, want: usize, got: usize| LabError {
            robot: R::NAME,
            message: format!("trajectory: a {what} row has {got} values, the robot has {want}"),
        };
        if let Some(x) = trajectory.x.iter().find(|x| x.len() != n) {
            return Err(bad("state", n, x.len()));
        }
        if let Some(u) = trajectory.u.iter().find(|u| u.len() != m) {
            return Err(bad("input", m, u.len()));
        }
        // The models run as in `run` (each under its own controller, independent of the
        // physics), so that model-vs-physics figures compare them with this trajectory.
        let mut models = exp.twin(true).map_err(|e| self.err()(&e))?;
        models
            .members
            .retain(|m| m.role != crate::twin::Role::Physics);
        let limits = Saturation(nalgebra::DVector::from_vec(exp.input_limits()));
        models
            .run(&exp.timing(), &limits, |_| Ok(()))
            .map_err(|e| self.err()(&e))?;
        let physics = crate::run::PlantRun {
            role: crate::twin::Role::Physics,
            label: crate::twin::Role::Physics.label().into(),
            trajectory,
            telemetry: Vec::new(),
        };
        let plants = std::iter::once(physics)
            .chain(models.members.into_iter().map(|m| crate::run::PlantRun {
                role: m.role,
                label: m.label,
                trajectory: m.trajectory,
                telemetry: Vec::new(),
            }))
            .collect();
        let run = Run {
            plants,
            timings: Default::default(),
        };
        Ok(exp.metrics(&run))
    }
    fn identify(
        &self,
        v: &toml::Value,
        log: &Path,
        settings: &crate::identify::Settings,
        noise: Option<(f64, u64)>,
        progress: &mut dyn FnMut(&str),
    ) -> Result<(crate::identify::Report, toml::Value), LabError> {
        crate::identify::identify_file::<R>(v, log, settings, noise, progress)
            .map_err(|e| self.err()(&e))
    }
    fn unfitted_format(
        &self,
        v: &toml::Value,
        log: &Path,
    ) -> Result<Option<&'static str>, LabError> {
        let exp = self.experiment(v)?;
        Ok(crate::identify::unfitted_format(&exp, log))
    }
    fn generate_urdf(
        &self,
        params: Option<&Path>,
        variant: Option<&str>,
    ) -> Option<Result<crate::interface::GeneratedUrdf, LabError>> {
        let exp = match self.default_experiment() {
            Ok(exp) => exp,
            Err(e) => return Some(Err(e)),
        };
        let generator = exp.capabilities().generator?;
        let params = params.map_or_else(|| generator.default_params(), Path::to_path_buf);
        Some(
            generator
                .urdf(&params, variant)
                .map(|text| crate::interface::GeneratedUrdf {
                    text,
                    default_out: generator.default_out(variant),
                    params,
                })
                .map_err(|e| self.err()(&e)),
        )
    }
    fn make_env(
        &self,
        scenario: &toml::Value,
        plant: &str,
        action: &str,
    ) -> Result<Box<dyn Env + '_>, LabError> {
        Ok(Box::new(RobotEnv::<R>::new(scenario, plant, action)?))
    }
    fn bench(&self, v: &toml::Value, recorded_run: bool) -> Result<BenchOutput, LabError> {
        let exp = self.experiment(v)?;
        let twin = exp.twin(false).map_err(|e| self.err()(&e))?;
        let limits = Saturation(nalgebra::DVector::from_vec(exp.input_limits()));
        bench_twin(
            R::NAME,
            bench_description(&exp),
            twin,
            &exp.timing(),
            &limits,
            recorded_run,
            |rec| {
                crate::runner::run(&exp, Some(rec))
                    .map(|r| r.timings)
                    .map_err(|e| e.to_string())
            },
        )
    }
}
