//! How hard each wheel presses on the ball, on both plants: the sum of the solver's normal
//! forces over a wheel's touching rollers, or the ideal omniwheel's constraint force along
//! the contact normal (which may pull, since that lock is bilateral). What a recovery from
//! a large tilt asks of the wheels' grip follows from it ([`fall_loads`]).

use super::experiment::BallbotExperiment;
use super::generator::{WheelKind, BALL};
use super::plants::PhysicsBallbot;
use super::scenario::BallbotScenario;
use serde::Serialize;
use twinlab_lab::twin::Plant;
use twinlab_lab::Robot as _;
use twinlab_lab::RobotError;
use twinlab_sim::Omniwheel;

/// One wheel's grip on the ball over the last physics step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct WheelLoad {
    /// Normal force (N): > 0 presses the wheel on the ball; < 0 (ideal omniwheels only)
    /// holds it on by pulling.
    pub normal: f64,
    /// Rollers touching the ball (the ideal omniwheel counts as one).
    pub touching: usize,
}

impl PhysicsBallbot {
    /// Each wheel's load over the last step (wheel 1 first).
    pub fn wheel_loads(&self) -> [WheelLoad; 3] {
        let mut loads = [WheelLoad::default(); 3];
        let dt = self.world.options().dt;
        for s in self.world.contacts(BALL, 0.0) {
            let Some(w) = s.other.as_deref().and_then(roller_wheel) else {
                continue;
            };
            loads[w].normal += s.normal_impulse / dt;
            loads[w].touching += 1;
        }
        for e in self.world.extensions() {
            let Some(o) = e.as_any().downcast_ref::<Omniwheel>() else {
                continue;
            };
            let index = (0..3).find(|&i| Self::wheel_link(i) == o.wheel_link());
            if let (Some(i), Some(f)) = (index, o.normal_force(&self.world.physics)) {
                loads[i].normal += f;
                loads[i].touching += 1;
            }
        }
        loads
    }

    /// The weight (N) the ball carries: every link but the ball, under gravity.
    pub fn weight_on_ball(&self) -> f64 {
        let g = self.world.options().gravity;
        let g = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
        let mass: f64 = self
            .world
            .urdf()
            .robot
            .links
            .iter()
            .filter(|l| l.name != BALL)
            .map(|l| l.inertial.mass.value)
            .sum();
        mass * g
    }
}

/// The wheel (0-based) a roller link belongs to (`roller_<wheel>_<row>_<k>`).
pub(crate) fn roller_wheel(link: &str) -> Option<usize> {
    let wheel: usize = link
        .strip_prefix("roller_")?
        .split('_')
        .next()?
        .parse()
        .ok()?;
    wheel.checked_sub(1).filter(|w| *w < 3)
}

/// The static load of each wheel with the robot upright at rest: the weight on the ball
/// `W` (plus any preload) shared by three contact normals at the zenith angle α,
/// `W / (3 cos α)`, when the normals alone carry it.
pub fn static_wheel_load(weight: f64, contact_zenith_deg: f64) -> f64 {
    weight / (3.0 * contact_zenith_deg.to_radians().cos())
}

/// What the wheels' grip did during a closed-loop recovery from a tilt.
#[derive(Clone, Debug, Serialize)]
pub struct FallLoads {
    /// The plant (`wheels`).
    pub wheels: WheelKind,
    /// Initial lean about x (rad), towards +x.
    pub tilt: f64,
    /// Whether the physics recovered (never past 1 rad, under 0.02 rad at the end).
    pub recovered: bool,
    /// The smallest normal force of any wheel over the window (N).
    pub min_normal: f64,
    /// The wheel (1-based) and time (s) of that smallest force.
    pub min_at: (usize, f64),
    /// Share of the window's steps in which some wheel carried less than a tenth of its
    /// static load ([`static_wheel_load`]; on the rollers: had lifted off or nearly so).
    pub unloaded_share: f64,
    /// Share of the window's steps in which some wheel's force was below zero (only the
    /// bilateral ideal omniwheel can do that: it pulls where a roller would lift off).
    pub pulling_share: f64,
    /// Share of the window's steps in which some wheel touched the ball with no roller.
    pub lifted_share: f64,
}

/// When the loads start to count (s): the engine finds the rollers' contacts of a tilted
/// start within its first steps (3 steps of 1.25 ms without any, measured).
pub const LOADS_FROM: f64 = 0.01;

/// Runs the closed loop (physics only) from `tilt` for `seconds`, reading the wheel loads
/// every step from [`LOADS_FROM`] to `window` seconds.
pub fn fall_loads(
    base: &BallbotScenario,
    tilt: f64,
    seconds: f64,
    window: f64,
) -> Result<FallLoads, RobotError> {
    let mut s = base.clone();
    s.initial.lean_x = tilt;
    s.initial.lean_y = 0.0;
    s.push.time = -1.0;
    s.path = Vec::new();
    let exp = BallbotExperiment::build(s)?;
    let mut plant = exp.physics()?;
    let mut controller = exp.chosen_controller();
    let static_load = static_wheel_load(
        plant.weight_on_ball() + exp.scenario.preload,
        exp.params.wheel.contact_zenith_deg,
    );
    let dt = exp.scenario.dt;
    let steps = (seconds / dt).round() as usize;
    let first = (LOADS_FROM / dt).round() as usize;
    let in_window = (window / dt).round() as usize;
    let (mut min_normal, mut min_at) = (f64::INFINITY, (0, 0.0));
    let (mut unloaded, mut pulling, mut lifted) = (0usize, 0usize, 0usize);
    let mut fell = false;
    let lean = |x: &nalgebra::DVector<f64>| x[0].abs().max(x[4].abs());
    let mut last = f64::NAN;
    for k in 0..steps {
        let t = k as f64 * dt;
        let x = plant.state();
        last = lean(&x);
        fell |= !last.is_finite() || last > 1.0;
        if fell {
            break;
        }
        let u = controller.control(t, &x);
        controller.applied(&u);
        plant.set_input(&u);
        plant.step();
        if (first..in_window).contains(&k) {
            let loads = plant.wheel_loads();
            for (i, l) in loads.iter().enumerate() {
                if l.normal < min_normal {
                    min_normal = l.normal;
                    min_at = (i + 1, t + dt);
                }
            }
            unloaded += loads.iter().any(|l| l.normal < 0.1 * static_load) as usize;
            pulling += loads.iter().any(|l| l.normal < 0.0) as usize;
            lifted += loads.iter().any(|l| l.touching == 0) as usize;
        }
    }
    let n = in_window.saturating_sub(first).max(1) as f64;
    Ok(FallLoads {
        wheels: exp.scenario.wheels,
        tilt,
        recovered: !fell && last < 0.02,
        min_normal,
        min_at,
        unloaded_share: unloaded as f64 / n,
        pulling_share: pulling as f64 / n,
        lifted_share: lifted as f64 / n,
    })
}

/// The tilts of the lift-off table in the validation report (rad).
pub const LIFT_OFF_TILTS: [f64; 6] = [0.1, 0.15, 0.2, 0.25, 0.3, 0.35];

/// The plants of the lift-off table: name, wheels, preload (N).
pub const LIFT_OFF_PLANTS: [(&str, WheelKind, f64); 4] = [
    ("jointed rollers", WheelKind::Rollers, 0.0),
    ("ideal omniwheels", WheelKind::Ideal, 0.0),
    ("rollers, 20 N clamp", WheelKind::Rollers, 20.0),
    ("rollers, 60 N clamp", WheelKind::Rollers, 60.0),
];

/// The validation report's lift-off section: for every plant of [`LIFT_OFF_PLANTS`] and
/// tilt of [`LIFT_OFF_TILTS`], whether it recovered and what its wheels' loads did over the
/// first second.
pub fn lift_off_markdown(base: &BallbotScenario) -> Result<String, RobotError> {
    let mut md = String::from(include_str!("templates/loads_lift_off_markdown.md"));
    for (name, _, _) in LIFT_OFF_PLANTS {
        md.push_str(&format!(" {name} |"));
    }
    md.push_str("\n|---|");
    md.push_str(&"---|".repeat(LIFT_OFF_PLANTS.len()));
    md.push('\n');
    for tilt in LIFT_OFF_TILTS {
        md.push_str(&format!("| {tilt} |"));
        for (_, wheels, preload) in LIFT_OFF_PLANTS {
            let s = BallbotScenario {
                wheels,
                preload,
                ..base.clone()
            };
            let f = fall_loads(&s, tilt, 6.0, 1.0)?;
            let (share, what) = match wheels {
                WheelKind::Rollers => (f.lifted_share, "off"),
                WheelKind::Ideal => (f.pulling_share, "pulling"),
            };
            md.push_str(&format!(
                " {}, {:.1} N, {:.0}% {what} |",
                if f.recovered { "recovered" } else { "fell" },
                f.min_normal,
                100.0 * share
            ));
        }
        md.push('\n');
    }
    Ok(md)
}
