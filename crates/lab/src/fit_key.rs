//! What a robot declares it can fit to a log ([`crate::Robot::FIT_KEYS`], used by
//! [`crate::identify`]).

/// A scenario key a robot can fit, declared once on the robot ([`crate::Robot::FIT_KEYS`]).
#[derive(Clone, Copy, Debug)]
pub struct FitKey {
    /// The dotted scenario key (`physics.pole_mass_scale`).
    pub key: &'static str,
    /// Its lower bound.
    pub lower: f64,
    /// Its upper bound.
    pub upper: f64,
    /// Its unit (`1` for a scale).
    pub unit: &'static str,
    /// The logged signals it explains, for reports.
    pub explains: &'static [&'static str],
    /// Whether the robot's analytic models read it too (`against = model`).
    pub in_models: bool,
}
