//! How wrong the particle's mass may be: the PD gains and the model keep the URDF's mass,
//! the physics' particle is lighter or heavier (`physics.mass_scale`). The closed form of
//! the true mass says what the physics should do; the nominal model, what the design
//! expected.

use super::experiment::{position_errors, ParticleExperiment};
use super::scenario::ParticleScenario;
use twinlab_lab::metrics::{largest, max_abs_difference};
use twinlab_lab::outputs::Column;
use twinlab_lab::Robot as _;
use twinlab_lab::RobotError;
use twinlab_models::particle::Particle;

/// The mass factors of the study.
pub const MASS_SCALES: [f64; 7] = [0.1, 0.25, 0.5, 1.0, 2.0, 4.0, 10.0];

/// One mass of the study.
#[derive(Clone, Copy, Debug)]
pub struct MassPoint {
    /// The physics' mass over the URDF's.
    pub mass_scale: f64,
    /// The closed loop's damping ratio with the true mass, `kD / (2 √(kP m))`.
    pub damping_ratio: f64,
    /// The physics' overshoot past the target, over the move.
    pub overshoot: f64,
    /// Largest |p_physics − p_closed form of the true mass| over the move.
    pub closed_form_error: f64,
    /// Largest |p_physics − p_nominal model| over the move: what the design got wrong.
    pub model_error: f64,
}

/// The default PD move (0 → 1 m, 5 s) on each mass of [`MASS_SCALES`].
pub fn mass_study(base: &ParticleScenario) -> Result<Vec<MassPoint>, RobotError> {
    let mut out = Vec::new();
    for &mass_scale in &MASS_SCALES {
        let mut sc = base.clone();
        sc.physics.mass_scale = mass_scale;
        let exp = ParticleExperiment::build(sc)?;
        let run = twinlab_lab::runner::run(&exp, None)?;
        let (_, model_error) = position_errors(&run);
        let s = &exp.scenario;
        let truth = Particle::new(exp.model.mass * mass_scale)?;
        let closed: Vec<f64> = run
            .physics()
            .t
            .iter()
            .map(|&t| truth.pd_response(s.kp, s.kd, s.target, s.p0, s.v0, t)[0])
            .collect();
        let size = (s.target - s.p0).abs();
        let p = run.physics().component(0);
        out.push(MassPoint {
            mass_scale,
            damping_ratio: s.kd / (2.0 * (s.kp * truth.mass).sqrt()),
            overshoot: p.iter().map(|x| (x - s.target) / size).fold(0.0, f64::max),
            closed_form_error: max_abs_difference(&p, &closed) / size,
            model_error: model_error / size,
        });
    }
    Ok(out)
}

/// The report's robustness section (Markdown) and its table.
pub fn robustness_section(base: &ParticleScenario) -> Result<(String, Vec<Column>), RobotError> {
    let points = mass_study(base)?;
    let mut md = format!(
        include_str!("templates/robustness_section.md"),
        base.kp, base.kd, base.target, base.duration
    );
    for p in &points {
        md.push_str(&format!(
            "| {} | {:.3} | {:.1}% | {:.3}% | {:.1}% |\n",
            p.mass_scale,
            p.damping_ratio,
            100.0 * p.overshoot,
            100.0 * p.closed_form_error,
            100.0 * p.model_error
        ));
    }
    let worst_cf = largest(points.iter().map(|p| p.closed_form_error));
    md.push_str(&format!(
        include_str!("templates/robustness_section_2.md"),
        100.0 * worst_cf
    ));
    let table = twinlab_lab::field_columns!(points =>
        mass_scale, damping_ratio, overshoot, closed_form_error, model_error);
    Ok((md, table))
}
