//! How wrong the model may be before the controller fails on the physics: the LQR designed
//! on the URDF's parameters, run on a physics whose pole is heavier or lighter, longer or
//! shorter (`physics.pole_mass_scale`, `physics.pole_length_scale`), from one demanding
//! start. Each point also says how far the nominal model's prediction is off.

use super::scenario::CartPoleScenario;
use super::sweeps::{evaluate, SweepSettings};
use twinlab_lab::outputs::Column;
use twinlab_lab::study::Grid;
use twinlab_lab::RobotError;

/// The study's grid: rows [`MASS_SCALES`], columns [`LENGTH_SCALES`].
pub const GRID: Grid = Grid::new("pole mass × \\ length ×", &MASS_SCALES, &LENGTH_SCALES);

/// The pole mass factors of the study.
pub const MASS_SCALES: [f64; 6] = [0.25, 0.5, 1.0, 2.0, 4.0, 8.0];
/// The pole length factors of the study.
pub const LENGTH_SCALES: [f64; 7] = [0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0];

/// The initial pole angle of the study (rad): large enough that the force limit matters.
pub const START_ANGLE: f64 = 0.5;

/// One physics body of the study.
#[derive(Clone, Copy, Debug)]
pub struct RobustnessPoint {
    /// Pole mass factor.
    pub mass_scale: f64,
    /// Pole length factor.
    pub length_scale: f64,
    /// Whether the nominal LQR recovered this physics.
    pub recovered: bool,
    /// The nominal nonlinear model's prediction error against this physics
    /// (`max |Δθ| / θ0` over the first 3 s).
    pub model_error: f64,
}

/// Every combination of [`MASS_SCALES`] and [`LENGTH_SCALES`] from [`START_ANGLE`].
pub fn robustness(base: &CartPoleScenario) -> Result<Vec<RobustnessPoint>, RobotError> {
    let settings = SweepSettings::default();
    GRID.run(|mass_scale, length_scale| {
        let mut sc = base.clone();
        sc.initial.theta = START_ANGLE;
        sc.physics.pole_mass_scale = mass_scale;
        sc.physics.pole_length_scale = length_scale;
        let row = evaluate(&sc, &settings)?;
        Ok(RobustnessPoint {
            mass_scale,
            length_scale,
            recovered: row.physics_recovered,
            model_error: row.model_error,
        })
    })
}

/// The report's robustness section (Markdown) and its table.
pub fn robustness_section(base: &CartPoleScenario) -> Result<(String, Vec<Column>), RobotError> {
    let points = robustness(base)?;
    let mut md = format!(
        include_str!("templates/robustness_section.md"),
        base.force_limit,
        START_ANGLE = START_ANGLE,
    );
    md.push_str(&GRID.table(&points, |p| {
        if p.recovered {
            format!(" ✓ {:.1}% |", 100.0 * p.model_error)
        } else {
            " ✗ fell |".to_string()
        }
    }));
    let nominal_mass: Vec<&RobustnessPoint> =
        points.iter().filter(|p| p.mass_scale == 1.0).collect();
    let longest = nominal_mass
        .iter()
        .take_while(|p| p.length_scale <= 1.0 || p.recovered)
        .filter(|p| p.recovered)
        .map(|p| p.length_scale)
        .fold(f64::NAN, f64::max);
    let heaviest = points
        .iter()
        .filter(|p| p.length_scale == 1.0 && p.mass_scale >= 1.0)
        .take_while(|p| p.recovered)
        .map(|p| p.mass_scale)
        .fold(f64::NAN, f64::max);
    let within10 = points.iter().filter(|p| p.model_error <= 0.10).count();
    md.push_str(&format!(
        include_str!("templates/robustness_section_2.md"),
        points.len(),
        longest = longest,
        heaviest = heaviest,
        within10 = within10,
    ));
    let table = Column::table(
        &points,
        &[
            ("pole_mass_scale", &|p| p.mass_scale),
            ("pole_length_scale", &|p| p.length_scale),
            ("physics_recovered", &|p| f64::from(u8::from(p.recovered))),
            ("model_error", &|p| p.model_error),
        ],
    );
    Ok((md, table))
}
