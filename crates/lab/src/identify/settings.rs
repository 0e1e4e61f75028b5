//! How to fit: the settings, the keys asked (checked against what the robot declares), and
//! the scenario they live in.

use super::log::LogError;
use crate::error::RobotError;
use crate::fit_key::FitKey;
use crate::twin::Role;

/// How to fit.
#[derive(Clone, Debug)]
pub struct Settings {
    /// The keys to fit.
    pub keys: Vec<String>,
    /// The plant replayed: [`Role::Physics`] or a model's role.
    pub against: Role,
    /// The share of the log, at its end, held out of the fit and scored (0 ≤ h < 1).
    pub holdout: f64,
    /// Segment length (s) of the multiple shooting.
    pub segment: f64,
    /// Levenberg–Marquardt iterations at most.
    pub max_iterations: usize,
    /// Residuals at every `stride`-th sample (0: the stride that keeps them at 50 Hz or
    /// slower; consecutive samples at a fast rate add little but cost the solver).
    pub stride: usize,
    /// Start from the robot's equation-error first guesses where it has them
    /// ([`crate::capabilities::Fitting::first_guess`]); false: from the scenario's values.
    pub first_guess: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            keys: Vec::new(),
            against: Role::Physics,
            holdout: 0.3,
            segment: 1.0,
            max_iterations: 50,
            stride: 0,
            first_guess: true,
        }
    }
}

/// Why a fit cannot be made.
#[derive(Debug, thiserror::Error)]
pub enum IdentifyError {
    /// The log is unusable.
    #[error(transparent)]
    Log(#[from] LogError),
    /// A key or setting is wrong.
    #[error("{0}")]
    Settings(String),
    /// The robot cannot be built or replayed.
    #[error(transparent)]
    Robot(#[from] RobotError),
    /// The optimiser failed.
    #[error("the fit failed: {0}")]
    Fit(String),
    /// A signal stopped the fit (Ctrl-C).
    #[error("interrupted: a signal stopped the fit between two replays")]
    Interrupted,
}

/// The keys asked, each with what the robot declares of it and where the fit starts.
#[derive(Clone, Debug)]
pub struct Keys {
    /// The dotted scenario keys, in the order asked.
    pub names: Vec<String>,
    /// Each key's bounds.
    pub bounds: Vec<[f64; 2]>,
    /// Each key's unit.
    pub units: Vec<String>,
    /// The scenario's value of each, within its bounds.
    pub nominal: Vec<f64>,
}

impl Keys {
    /// The number of keys.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// Whether no key is asked.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// Each key's range, `upper − lower`.
    pub fn widths(&self) -> Vec<f64> {
        self.bounds.iter().map(|[lo, hi]| hi - lo).collect()
    }
}

/// The keys of `settings` checked against the robot `robot`'s declared `fittable` keys and
/// read from the scenario `base`; and the settings' own ranges.
pub fn resolve(
    robot: &str,
    fittable: &[FitKey],
    base: &toml::Value,
    settings: &Settings,
) -> Result<Keys, IdentifyError> {
    let bad = |m: String| IdentifyError::Settings(m);
    if settings.keys.is_empty() {
        return Err(bad(format!(
            "--fit: no keys; fittable keys: {}",
            listed(fittable)
        )));
    }
    let mut keys = Keys {
        names: Vec::new(),
        bounds: Vec::new(),
        units: Vec::new(),
        nominal: Vec::new(),
    };
    for k in &settings.keys {
        let Some(fk) = fittable.iter().find(|f| f.key == k) else {
            return Err(bad(format!(
                "--fit: `{k}` is not a fittable key of {robot}; fittable keys: {}",
                listed(fittable)
            )));
        };
        if settings.against != Role::Physics && !fk.in_models {
            return Err(bad(format!(
                "--fit: `{k}` is a parameter of the physics only; {robot}'s `{}` plant has none to fit",
                settings.against.label()
            )));
        }
        if keys.names.contains(k) {
            return Err(bad(format!("--fit: `{k}` is given twice")));
        }
        let v = number_at(base, k)
            .ok_or_else(|| bad(format!("--fit: `{k}` is not a number in the scenario")))?;
        keys.names.push(k.clone());
        keys.bounds.push([fk.lower, fk.upper]);
        keys.units.push(fk.unit.to_string());
        keys.nominal.push(v.clamp(fk.lower, fk.upper));
    }
    if !(0.0..1.0).contains(&settings.holdout) {
        return Err(bad(format!(
            "--holdout {}: expected 0 ≤ fraction < 1",
            settings.holdout
        )));
    }
    if !(settings.segment > 0.0 && settings.segment.is_finite()) {
        return Err(bad(format!(
            "--segment {}: expected a positive duration",
            settings.segment
        )));
    }
    Ok(keys)
}

/// The fittable keys with their bounds, for messages.
pub fn listed(fittable: &[FitKey]) -> String {
    if fittable.is_empty() {
        return "none (this robot declares no fittable keys)".into();
    }
    fittable
        .iter()
        .map(|k| format!("{} [{}, {}]", k.key, k.lower, k.upper))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The value at dotted `key` of a scenario tree (`a.b`, `a.b[2]`), if it is a number.
pub fn number_at(tree: &toml::Value, key: &str) -> Option<f64> {
    let (path, index) = match key.strip_suffix(']').and_then(|k| k.split_once('[')) {
        Some((base, i)) => (base, Some(i.trim().parse::<usize>().ok()?)),
        None => (key, None),
    };
    let mut v = tree;
    for part in path.split('.') {
        v = v.get(part)?;
    }
    if let Some(i) = index {
        v = v.get(i)?;
    }
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

/// The tree with `keys` set to `values`.
pub fn with_values(
    tree: &toml::Value,
    keys: &[String],
    values: &[f64],
) -> Result<toml::Value, IdentifyError> {
    let mut t = tree.clone();
    for (k, v) in keys.iter().zip(values) {
        t = crate::scenario::apply_override_value(&t, &format!("{k}={v:?}"))
            .map_err(|e| IdentifyError::Settings(e.to_string()))?;
    }
    Ok(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    const KEYS: [FitKey; 2] = [
        FitKey::scale("physics.mass_scale", 0.5, 2.0, &["x"], true),
        FitKey {
            key: "damping",
            lower: 0.0,
            upper: 10.0,
            unit: "N·s/m",
            explains: &["v"],
            in_models: false,
        },
    ];

    fn tree() -> toml::Value {
        toml::from_str("damping = 3\n[physics]\nmass_scale = 4.0\nlist = [1.0, 2.5]\n").unwrap()
    }

    fn settings(keys: &[&str]) -> Settings {
        Settings {
            keys: keys.iter().map(|k| k.to_string()).collect(),
            ..Default::default()
        }
    }

    #[test]
    fn keys_are_read_from_the_scenario_and_clamped_into_their_bounds() {
        let keys = resolve(
            "r",
            &KEYS,
            &tree(),
            &settings(&["damping", "physics.mass_scale"]),
        );
        let keys = keys.unwrap();
        assert_eq!(keys.names, ["damping", "physics.mass_scale"]);
        assert_eq!(keys.nominal, [3.0, 2.0], "4 is beyond the upper bound 2");
        assert_eq!(keys.widths(), [10.0, 1.5]);
        assert_eq!(number_at(&tree(), "physics.list[1]"), Some(2.5));
        assert_eq!(number_at(&tree(), "physics.list[7]"), None);
    }

    #[test]
    fn a_bad_key_or_setting_is_named() {
        let fails = |s: &Settings| resolve("r", &KEYS, &tree(), s).unwrap_err().to_string();
        assert!(
            fails(&settings(&[])).contains("no keys; fittable keys: physics.mass_scale [0.5, 2]")
        );
        assert!(fails(&settings(&["mass"])).contains("`mass` is not a fittable key of r"));
        assert!(fails(&settings(&["damping", "damping"])).contains("given twice"));
        let model = Settings {
            against: Role::Model("model"),
            ..settings(&["damping"])
        };
        assert!(fails(&model).contains("a parameter of the physics only"));
        let holdout = Settings {
            holdout: 1.0,
            ..settings(&["damping"])
        };
        assert!(fails(&holdout).contains("--holdout 1"));
        let segment = Settings {
            segment: f64::NAN,
            ..settings(&["damping"])
        };
        assert!(fails(&segment).contains("--segment NaN"));
    }

    #[test]
    fn values_are_written_back_at_their_keys() {
        let t = with_values(&tree(), &["physics.mass_scale".into()], &[1.25]).unwrap();
        assert_eq!(number_at(&t, "physics.mass_scale"), Some(1.25));
        assert!(with_values(&tree(), &["nope.x".into()], &[1.0]).is_err());
    }
}
