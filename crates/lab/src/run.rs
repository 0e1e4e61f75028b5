//! What a run of a robot produced ([`Run`]): every plant's trajectory and telemetry, in the
//! twin's order, and the run's timings. The generic run that makes it is
//! [`crate::runner::run`].

use crate::outputs::Column;
use crate::signal::Signal;
use crate::twin::{Role, Trajectory, TwinTimings};

/// One plant's part of a finished run.
#[derive(Clone, Debug)]
pub struct PlantRun {
    /// What the plant stands for.
    pub role: Role,
    /// Its label in plots, CSV columns and reports.
    pub label: String,
    /// Its states and inputs at every control tick.
    pub trajectory: Trajectory,
    /// Every telemetry signal of the plant and of its controller, one value per control
    /// tick, by name: the plant's first, then the controller's, in the order they first
    /// appeared. A name that is one of the robot's states or inputs is left out (the
    /// trajectory has it); a tick where a signal was not reported holds NaN.
    pub telemetry: Vec<Column>,
}

impl PlantRun {
    /// Telemetry signal `name`, per tick.
    pub fn signal(&self, name: &str) -> Option<&[f64]> {
        self.telemetry
            .iter()
            .find(|c| c.name == name)
            .map(|c| c.values.as_slice())
    }
}

/// What a run of a robot produced: each plant's trajectory and telemetry, in the twin's
/// order (physics first), and the wall-clock timings.
#[derive(Clone, Debug, Default)]
pub struct Run {
    /// The plants, in the twin's order.
    pub plants: Vec<PlantRun>,
    /// Where the wall time went, and whether the run was interrupted.
    pub timings: TwinTimings,
}

/// An empty trajectory, for a plant a run does not have.
static NO_TRAJECTORY: Trajectory = Trajectory {
    t: Vec::new(),
    x: Vec::new(),
    u: Vec::new(),
};

impl Run {
    /// The plant of role `role`, if the run has one.
    pub fn plant(&self, role: Role) -> Option<&PlantRun> {
        self.plants.iter().find(|p| p.role == role)
    }
    /// The trajectory of role `role` (empty if the run has no such plant).
    pub fn trajectory(&self, role: Role) -> &Trajectory {
        self.plant(role).map_or(&NO_TRAJECTORY, |p| &p.trajectory)
    }
    /// The physics' trajectory.
    pub fn physics(&self) -> &Trajectory {
        self.trajectory(Role::Physics)
    }
    /// The robot's main model's trajectory (`Role::Model("model")`).
    pub fn model(&self) -> &Trajectory {
        self.trajectory(Role::Model("model"))
    }
    /// Telemetry signal `name` of the plant of role `role`, per tick (empty if absent).
    pub fn signal(&self, role: Role, name: &str) -> &[f64] {
        self.plant(role).and_then(|p| p.signal(name)).unwrap_or(&[])
    }
    /// The run as time-series columns: `t`, then for every plant `<label>.<state>`,
    /// `<label>.<input>` and `<label>.<telemetry>`.
    pub fn columns(&self, states: &[Signal], inputs: &[Signal]) -> Vec<Column> {
        let mut out = Vec::new();
        if let Some(first) = self.plants.first() {
            out.push(Column {
                name: "t".into(),
                values: first.trajectory.t.clone(),
            });
        }
        for p in &self.plants {
            let t = &p.trajectory;
            for (i, s) in states.iter().enumerate() {
                out.push(Column {
                    name: format!("{}.{}", p.label, s.name),
                    values: t.component(i),
                });
            }
            for (i, s) in inputs.iter().enumerate() {
                out.push(Column {
                    name: format!("{}.{}", p.label, s.name),
                    values: t.input(i),
                });
            }
            out.extend(p.telemetry.iter().map(|c| Column {
                name: format!("{}.{}", p.label, c.name),
                values: c.values.clone(),
            }));
        }
        out
    }
}
