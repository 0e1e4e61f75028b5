//! What the kinematic bicycle does not know: the car's mass and its tyres' grip. The
//! physics' chassis is lighter or heavier (`physics.chassis_mass_scale`) on floors of less
//! grip (`friction`), under the same commands, in a hard turn; the model's path stays the
//! same, since it has neither.

use super::experiment::VehicleExperiment;
use super::scenario::VehicleScenario;
use twinlab_lab::metrics::largest;
use twinlab_lab::outputs::Column;
use twinlab_lab::study::Grid;
use twinlab_lab::Robot as _;
use twinlab_lab::RobotError;

/// The study's grid: rows [`FRICTIONS`], columns [`MASS_SCALES`].
pub const GRID: Grid = Grid::new("friction \\ chassis mass ×", &FRICTIONS, &MASS_SCALES);

/// The chassis mass factors of the study.
pub const MASS_SCALES: [f64; 4] = [0.5, 1.0, 2.0, 4.0];
/// The tyre–floor friction coefficients of the study.
pub const FRICTIONS: [f64; 4] = [0.2, 0.4, 0.6, 0.9];

/// The turn: commanded speed (m/s) and steering angle (rad).
pub const TURN: (f64, f64) = (3.0, 0.35);

/// One car of the study.
#[derive(Clone, Copy, Debug)]
pub struct CarPoint {
    /// Chassis mass factor.
    pub chassis_mass_scale: f64,
    /// Friction coefficient.
    pub friction: f64,
    /// Largest distance between the physics' and the model's paths (m).
    pub max_path_error: f64,
    /// The physics' speed over the steady window (m/s).
    pub physics_speed: f64,
    /// |κ_physics − κ_model| / κ_model.
    pub curvature_error: f64,
}

/// Every combination of [`MASS_SCALES`] and [`FRICTIONS`] in the [`TURN`].
pub fn car_study(base: &VehicleScenario) -> Result<Vec<CarPoint>, RobotError> {
    GRID.run(|friction, mass_scale| {
        let mut sc = base.clone();
        (sc.speed, sc.steer) = TURN;
        sc.friction = friction;
        sc.physics.chassis_mass_scale = mass_scale;
        let m = VehicleExperiment::build(sc)?.run_metrics()?;
        Ok(CarPoint {
            chassis_mass_scale: mass_scale,
            friction,
            max_path_error: m.max_path_error,
            physics_speed: m.physics_speed,
            curvature_error: m.curvature_error,
        })
    })
}

/// The report's robustness section (Markdown) and its table.
pub fn robustness_section(base: &VehicleScenario) -> Result<(String, Vec<Column>), RobotError> {
    let points = car_study(base)?;
    let (v, phi) = TURN;
    let mut md = format!(
        include_str!("templates/robustness_section.md"),
        base.drive_torque_limit,
        v = v,
        phi = phi,
    );
    md.push_str(&GRID.table(&points, |p| {
        format!(
            " {:.2} m, {:.2} m/s, {:.0}% |",
            p.max_path_error,
            p.physics_speed,
            100.0 * p.curvature_error
        )
    }));
    let lateral = v * v * phi.tan() / VehicleExperiment::build(base.clone())?.geometry.wheelbase;
    let grip = largest(FRICTIONS.iter().copied());
    let held = largest(
        points
            .iter()
            .filter(|p| p.friction == grip)
            .map(|p| p.curvature_error),
    );
    md.push_str(&format!(
        include_str!("templates/robustness_section_2.md"),
        lateral / 9.81,
        100.0 * held,
        lateral = lateral,
        grip = grip,
    ));
    let table = twinlab_lab::field_columns!(points =>
        chassis_mass_scale, friction, max_path_error, physics_speed, curvature_error);
    Ok((md, table))
}
