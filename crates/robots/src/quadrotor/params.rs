//! The quadrotor's parameters: mass and inertia from the URDF (composited over fixed
//! links), the rest from the TOML sidecar.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use std::path::Path;
use twinlab_control::rpg::flatness::Drag;
use twinlab_control::rpg::rotor::RotorModel;
use twinlab_sim::{SimError, UrdfModel};

/// Rotor section of the sidecar.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotorSection {
    /// Thrust polynomial `[k2, k1, k0]` (eq. 3).
    pub thrust: [f64; 3],
    /// Drag-torque polynomial `[k2, k1, k0]` (eq. 4).
    pub torque: [f64; 3],
    /// `[f_min, f_max]` per rotor (N).
    pub thrust_limits: [f64; 2],
}

/// Motor section.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorSection {
    /// α_mot (s), eq. 6.
    pub time_constant: f64,
}

/// Drag section.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DragSection {
    /// `[dx, dy, dz]` (1/s).
    pub d: [f64; 3],
    /// k_h (1/m).
    pub kh: f64,
    /// `[A₀₁, A₁₀]` of the rotor-drag torque matrix A (N·s), eqs. 10, 12.
    #[serde(default)]
    pub torque_a: [f64; 2],
    /// The diagonal of B (N·m·s), eqs. 10, 12.
    #[serde(default)]
    pub torque_b: [f64; 3],
}

/// Battery section (eq. 65).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BatterySection {
    /// Whether the battery sags at all.
    pub enabled: bool,
    /// Voltage at full charge (V).
    pub full_voltage: f64,
    /// Voltage lost per N·s of total rotor thrust (V/(N·s)).
    pub drain: f64,
    /// `[k1, k0]` of the thrust ratio r(v) = k1 v + k0 (commanded / produced).
    pub ratio: [f64; 2],
    /// Below this voltage the battery is empty and the run stops with an error (V).
    #[serde(default = "default_cutoff")]
    pub cutoff_voltage: f64,
}

fn default_cutoff() -> f64 {
    // 3.0 V per cell of a 3S pack.
    9.0
}

impl BatterySection {
    /// The ratio of commanded to produced thrust at voltage `v` (eq. 65's factor).
    pub fn ratio_at(&self, v: f64) -> f64 {
        if self.enabled {
            (self.ratio[0] * v + self.ratio[1]).max(1e-3)
        } else {
            1.0
        }
    }
}

/// The sidecar file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuadrotorConfig {
    /// Rotors.
    pub rotor: RotorSection,
    /// Motors.
    pub motor: MotorSection,
    /// Rotor drag.
    pub drag: DragSection,
    /// Battery.
    pub battery: BatterySection,
    /// What the cascade measures (noise, delay); ideal when absent.
    #[serde(default)]
    pub sensor: super::sensor::SensorSection,
}

impl QuadrotorConfig {
    /// Reads the sidecar TOML (errors name the file, line and key).
    pub fn load(path: &Path) -> Result<Self, String> {
        let text = twinlab_lab::scenario::read_toml_text(path)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        let c: Self = toml::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        let [lo, hi] = c.rotor.thrust_limits;
        if !(lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo < hi) {
            return Err(format!(
                "{}: rotor.thrust_limits = [{lo}, {hi}]: expected 0 <= f_min < f_max",
                path.display()
            ));
        }
        if !(c.motor.time_constant.is_finite() && c.motor.time_constant > 0.0) {
            return Err(format!(
                "{}: motor.time_constant = {}: expected > 0 s",
                path.display(),
                c.motor.time_constant
            ));
        }
        let b = &c.battery;
        if !(b.full_voltage.is_finite() && b.full_voltage > 0.0) {
            return Err(format!(
                "{}: battery.full_voltage = {}: expected > 0 V",
                path.display(),
                b.full_voltage
            ));
        }
        if !(b.drain.is_finite() && b.drain >= 0.0) {
            return Err(format!(
                "{}: battery.drain = {}: expected >= 0 V/(N s)",
                path.display(),
                b.drain
            ));
        }
        if !(b.cutoff_voltage.is_finite()
            && 0.0 <= b.cutoff_voltage
            && b.cutoff_voltage < b.full_voltage)
        {
            return Err(format!(
                "{}: battery.cutoff_voltage = {}: expected 0 <= cutoff < full_voltage ({} V)",
                path.display(),
                b.cutoff_voltage,
                b.full_voltage
            ));
        }
        c.sensor
            .validate()
            .map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(c)
    }

    /// The rotor model.
    pub fn rotor_model(&self) -> RotorModel {
        RotorModel {
            thrust: self.rotor.thrust,
            torque: self.rotor.torque,
        }
    }

    /// The drag parameters.
    pub fn drag(&self) -> Drag {
        Drag {
            d: self.drag.d,
            kh: self.drag.kh,
        }
    }
}

/// Mass, centre of mass (in the root frame) and inertia about it of the quadrotor body: the
/// root link and every link rigidly attached to it (see [`UrdfModel::composite`]).
pub fn composite_body(
    urdf: &UrdfModel,
    root: &str,
) -> Result<(f64, Vector3<f64>, Matrix3<f64>), SimError> {
    urdf.composite(root)
}
