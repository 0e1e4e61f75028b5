//! Named signals with units: a robot's states and inputs, an action level's inputs.

use serde::Serialize;

/// A named signal with its unit (a state component or an input).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Signal {
    /// Name, as in CSV columns (`<plant>.<name>`).
    pub name: &'static str,
    /// SI unit (`m`, `rad/s`, `N`, `1` for dimensionless).
    pub unit: &'static str,
}

impl Signal {
    /// A signal.
    pub const fn new(name: &'static str, unit: &'static str) -> Self {
        Self { name, unit }
    }
}

/// Signals from parallel arrays of names and units (for `const` tables).
pub const fn signals<const N: usize>(
    names: [&'static str; N],
    units: [&'static str; N],
) -> [Signal; N] {
    let mut out = [Signal::new("", ""); N];
    let mut i = 0;
    while i < N {
        out[i] = Signal::new(names[i], units[i]);
        i += 1;
    }
    out
}

/// The names of `signals`, in order.
pub fn names(signals: &[Signal]) -> Vec<&'static str> {
    signals.iter().map(|s| s.name).collect()
}
