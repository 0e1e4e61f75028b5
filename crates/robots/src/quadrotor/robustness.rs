//! How wrong the quadrotor's mass and inertia may be: the cascade and the model keep the
//! URDF's airframe, the physics' is heavier or lighter (`physics.mass_scale`) and has more
//! or less inertia (`physics.inertia_scale`), on the default figure-eight.

use super::experiment::QuadrotorExperiment;
use super::scenario::QuadrotorScenario;
use twinlab_lab::outputs::Column;
use twinlab_lab::study::Grid;
use twinlab_lab::Robot as _;
use twinlab_lab::RobotError;

/// The study's grid: rows [`INERTIA_SCALES`], columns [`MASS_SCALES`].
pub const GRID: Grid = Grid::new("inertia × \\ mass ×", &INERTIA_SCALES, &MASS_SCALES);

/// The airframe mass factors of the study.
pub const MASS_SCALES: [f64; 7] = [0.7, 0.85, 1.0, 1.15, 1.3, 1.5, 2.0];
/// The airframe inertia factors of the study.
pub const INERTIA_SCALES: [f64; 4] = [0.5, 1.0, 2.0, 4.0];

/// A flight whose largest position error passes this (m) has lost the figure-eight.
pub const LOST: f64 = 1.0;

/// One airframe of the study: the RMS and largest position error against the reference,
/// or `None` where the run stopped (diverged).
#[derive(Clone, Copy, Debug)]
pub struct AirframePoint {
    /// Airframe mass factor.
    pub mass_scale: f64,
    /// Airframe inertia factor.
    pub inertia_scale: f64,
    /// RMS and largest position error (m), if the flight ran to the end.
    pub errors: Option<(f64, f64)>,
}

/// Every combination of [`MASS_SCALES`] and [`INERTIA_SCALES`].
pub fn airframe_study(base: &QuadrotorScenario) -> Result<Vec<AirframePoint>, RobotError> {
    GRID.run(|inertia_scale, mass_scale| {
        let mut sc = base.clone();
        sc.physics.mass_scale = mass_scale;
        sc.physics.inertia_scale = inertia_scale;
        let exp = QuadrotorExperiment::build(sc)?;
        let errors = exp
            .run_metrics()
            .ok()
            .map(|(_, m)| (m.rms_position_error, m.max_position_error));
        Ok(AirframePoint {
            mass_scale,
            inertia_scale,
            errors,
        })
    })
}

/// The report's robustness section (Markdown) and its table.
pub fn robustness_section(base: &QuadrotorScenario) -> Result<(String, Vec<Column>), RobotError> {
    let points = airframe_study(base)?;
    let mut md = String::from(include_str!("templates/robustness_section.md"));
    md.push_str(&GRID.table(&points, |p| match p.errors {
        Some((_, max)) if max > LOST => " lost |".to_string(),
        Some((rms, _)) => format!(" {:.1} |", 100.0 * rms),
        None => " diverged |".to_string(),
    }));
    // The scales of `varied` flown along the line where the other scale is nominal.
    let flown_span = |other: fn(&AirframePoint) -> f64, varied: fn(&AirframePoint) -> f64| {
        let v: Vec<f64> = points
            .iter()
            .filter(|p| other(p) == 1.0 && p.errors.is_some_and(|(_, max)| max <= LOST))
            .map(varied)
            .collect();
        match (v.first(), v.last()) {
            (Some(a), Some(b)) => format!("{a}–{b}×"),
            _ => "none".into(),
        }
    };
    md.push_str(&format!(
        include_str!("templates/robustness_section_2.md"),
        flown_span(|p| p.inertia_scale, |p| p.mass_scale),
        flown_span(|p| p.mass_scale, |p| p.inertia_scale)
    ));
    let table = Column::table(
        &points,
        &[
            ("mass_scale", &|p| p.mass_scale),
            ("inertia_scale", &|p| p.inertia_scale),
            ("rms_position_error", &|p| {
                p.errors.map_or(f64::NAN, |e| e.0)
            }),
            ("max_position_error", &|p| {
                p.errors.map_or(f64::NAN, |e| e.1)
            }),
        ],
    );
    Ok((md, table))
}
