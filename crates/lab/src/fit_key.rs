//! What a robot declares it can fit to a log ([`crate::capabilities::Fitting::fit_keys`], used by
//! [`crate::identify`]).

/// A scenario key a robot can fit, declared once on the robot
/// ([`crate::capabilities::Fitting::fit_keys`]).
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

/// Where `identify` may start a replay of a robot's plant ([`crate::capabilities::Fitting::replay_start`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReplayStart {
    /// From any logged state: the log is cut into segments, each replayed from its own
    /// start (multiple shooting).
    AnyLoggedState,
    /// Only from rest at the log's first sample. The plant holds state that no log records
    /// and that a plant placed on a logged state would not have (the depth of each tyre's
    /// contact, its wheels' spin), so the fitted part is replayed as one segment from the
    /// log's start, and the held-out part is scored on that replay's continuation.
    Rest {
        /// The input that is 0 while the robot is at rest (a speed command): the log's first
        /// row must have it at 0.
        still_input: usize,
        /// Why this plant needs it, for error messages and reports.
        why: &'static str,
    },
}

impl FitKey {
    /// A dimensionless scale factor (unit `1`) on `[lower, upper]`, explaining `explains`,
    /// read by the analytic models too when `in_models`.
    pub const fn scale(
        key: &'static str,
        lower: f64,
        upper: f64,
        explains: &'static [&'static str],
        in_models: bool,
    ) -> Self {
        Self {
            key,
            lower,
            upper,
            unit: "1",
            explains,
            in_models,
        }
    }
}
