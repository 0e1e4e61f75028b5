//! How wrong the ballbot's body may be: the LQ gain and the planar model keep the URDF's
//! body, the physics' is heavier or lighter (`physics.body_mass_scale`) and carries its
//! centre of mass lower or higher (`physics.body_com_scale`), from one tilt.

use super::scenario::BallbotScenario;
use super::sweeps::sweep_run;
use twinlab_lab::outputs::Column;
use twinlab_lab::study::Grid;
use twinlab_lab::RobotError;

/// The study's grid: rows [`COM_SCALES`], columns [`MASS_SCALES`].
pub const GRID: Grid = Grid::new("COM height × \\ body mass ×", &COM_SCALES, &MASS_SCALES);

/// The body mass factors of the study.
pub const MASS_SCALES: [f64; 5] = [0.5, 0.75, 1.0, 1.5, 2.0];
/// The centre-of-mass height factors of the study.
pub const COM_SCALES: [f64; 5] = [0.5, 0.75, 1.0, 1.5, 2.0];

/// The initial lean (rad, towards +x).
pub const TILT: f64 = 0.1;

/// One body of the study.
#[derive(Clone, Copy, Debug)]
pub struct BodyPoint {
    /// Body mass factor.
    pub mass_scale: f64,
    /// Centre-of-mass height factor.
    pub com_scale: f64,
    /// Whether the physics recovered, and the nominal planar model's largest lean error
    /// over the first 3 s relative to the tilt; `None` where the run diverged.
    pub result: Option<(bool, f64)>,
}

/// Every combination of [`MASS_SCALES`] and [`COM_SCALES`] from [`TILT`], 8 s, no path.
pub fn body_study(base: &BallbotScenario) -> Result<Vec<BodyPoint>, RobotError> {
    GRID.run(|com_scale, mass_scale| {
        let mut s = base.clone();
        s.physics.body_mass_scale = mass_scale;
        s.physics.body_com_scale = com_scale;
        s.initial.lean_x = TILT;
        s.initial.lean_y = 0.0;
        s.push.time = -1.0;
        s.path = Vec::new();
        s.duration = 8.0;
        s.record_period = s.balance_period;
        let result = sweep_run(s)?.map(|(e, ok)| (ok, e / TILT));
        Ok(BodyPoint {
            mass_scale,
            com_scale,
            result,
        })
    })
}

/// The report's robustness section (Markdown) and its table.
pub fn robustness_section(base: &BallbotScenario) -> Result<(String, Vec<Column>), RobotError> {
    let points = body_study(base)?;
    let mut md = format!(include_str!("templates/robustness_section.md"), TILT = TILT,);
    md.push_str(&GRID.table(&points, |p| match p.result {
        Some((true, e)) => format!(" ✓ {:.0}% |", 100.0 * e),
        Some((false, _)) | None => " ✗ |".to_string(),
    }));
    let recovered = points
        .iter()
        .filter(|p| matches!(p.result, Some((true, _))))
        .count();
    let all_masses_at = |c: f64| {
        points
            .iter()
            .filter(|p| p.com_scale == c)
            .all(|p| matches!(p.result, Some((true, _))))
    };
    let highest = COM_SCALES
        .iter()
        .copied()
        .filter(|&c| c >= 1.0)
        .take_while(|&c| all_masses_at(c))
        .last();
    md.push_str(&format!(
        include_str!("templates/robustness_section_2.md"),
        points.len(),
        highest.map_or("none of".to_string(), |c| format!("{c}×")),
        recovered = recovered,
        TILT = TILT,
    ));
    let table = Column::table(
        &points,
        &[
            ("body_mass_scale", &|p| p.mass_scale),
            ("body_com_scale", &|p| p.com_scale),
            ("physics_recovered", &|p| {
                p.result.map_or(0.0, |r| f64::from(u8::from(r.0)))
            }),
            ("model_error", &|p| p.result.map_or(f64::NAN, |r| r.1)),
        ],
    );
    Ok((md, table))
}
