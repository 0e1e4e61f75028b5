//! The ballbot's parameter file (`assets/ballbot.toml`): what the URDF generator builds the
//! robot from, and what URDF cannot say (the DC motors, the speed loop).

use serde::{Deserialize, Serialize};
use std::path::Path;

/// The ball: a hollow sphere, a separate free body.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BallSection {
    /// Radius r_b (m).
    pub radius: f64,
    /// Mass (kg).
    pub mass: f64,
    /// Inertia factor k in `I = k m r²` (2/3 for a thin shell, 2/5 for a solid ball).
    pub inertia_factor: f64,
}

/// The three omniwheels and their rollers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelSection {
    /// Rim radius r_w (m).
    pub radius: f64,
    /// Zenith angle of the wheel–ball contact from the ball's top (deg).
    pub contact_zenith_deg: f64,
    /// Azimuth of wheel 1's contact (deg); wheels 2 and 3 follow at +120°, +240°.
    pub first_azimuth_deg: f64,
    /// Hub mass (kg).
    pub hub_mass: f64,
    /// Hub inertia about the axle (kg·m²), without the motor.
    pub hub_inertia: f64,
    /// Rows of rollers, staggered by half a pitch.
    pub rows: usize,
    /// Rollers per row.
    pub rollers_per_row: usize,
    /// Axial distance between the rows (m).
    pub row_spacing: f64,
    /// Roller mass (kg).
    pub roller_mass: f64,
    /// Roller inertia about its own axis (kg·m²).
    pub roller_inertia: f64,
    /// Radius of each roller's spherical contact surface (m); its centre sits
    /// `radius − roller_sphere_radius` from the axle so the surface passes through the rim.
    pub roller_sphere_radius: f64,
    /// Radius and length of the roller as drawn (m).
    pub roller_visual: [f64; 2],
}

/// The body after the thesis: two acrylic plates joined by a steel rod, with motors and
/// electronics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodySection {
    /// Plate radius (m).
    pub plate_radius: f64,
    /// Plate thickness (m).
    pub plate_thickness: f64,
    /// Plate density (kg/m³).
    pub plate_density: f64,
    /// Heights of the lower and upper plates' centres above the ball centre (m).
    pub plate_heights: [f64; 2],
    /// Rod diameter (m).
    pub rod_diameter: f64,
    /// Rod density (kg/m³).
    pub rod_density: f64,
    /// Mass of each gearmotor (kg), held at its wheel's axle.
    pub motor_mass: f64,
    /// Electronics and battery on the lower plate (kg).
    pub electronics_mass: f64,
}

/// A DC gearmotor (one per wheel).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorSection {
    /// Armature resistance (Ω).
    pub resistance: f64,
    /// Armature inductance (H).
    pub inductance: f64,
    /// Motor constant at the motor shaft, k_t = k_e (N·m/A = V·s/rad).
    pub motor_constant: f64,
    /// Gear ratio N (motor turns per wheel turn).
    pub gear_ratio: f64,
    /// Gearbox efficiency on the torque.
    pub gear_efficiency: f64,
    /// Rotor inertia at the motor shaft (kg·m²); the wheel sees `J N²`.
    pub rotor_inertia: f64,
    /// Supply voltage: the PWM output is limited to ±this (V).
    pub supply_voltage: f64,
    /// Encoder counts per motor turn (0: the speed loop reads the true speed).
    pub encoder_cpr: f64,
}

/// The wheel-speed loop (thesis eq. 4.18).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpeedLoopSection {
    /// P (V per rad/s).
    pub p: f64,
    /// I (V per rad).
    pub i: f64,
    /// D (V·s per rad/s).
    pub d: f64,
    /// Derivative filter N (rad/s).
    pub n: f64,
    /// Loop period (s).
    pub period: f64,
}

/// The parameter file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BallbotParams {
    /// Ball.
    pub ball: BallSection,
    /// Wheels.
    pub wheel: WheelSection,
    /// Body.
    pub body: BodySection,
    /// Motors.
    pub motor: MotorSection,
    /// Speed loop.
    pub speed_loop: SpeedLoopSection,
    /// Coulomb friction coefficient of every contact (ball–floor, ball–roller).
    pub friction: f64,
}

impl BallbotParams {
    /// Reads and checks the file; errors name the file, and the key with its valid range.
    pub fn load(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let p: Self = toml::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        p.validate()
            .map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(p)
    }

    /// Checks every value; the error names the key and the expected range.
    pub fn validate(&self) -> Result<(), String> {
        let pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!("{name} = {v}: expected a finite number > 0"))
            }
        };
        let b = &self.ball;
        pos("ball.radius", b.radius)?;
        pos("ball.mass", b.mass)?;
        pos("ball.inertia_factor", b.inertia_factor)?;
        let w = &self.wheel;
        pos("wheel.radius", w.radius)?;
        if !(w.contact_zenith_deg > 5.0 && w.contact_zenith_deg < 85.0) {
            return Err(format!(
                "wheel.contact_zenith_deg = {}: expected 5 < zenith < 85",
                w.contact_zenith_deg
            ));
        }
        pos("wheel.hub_mass", w.hub_mass)?;
        pos("wheel.hub_inertia", w.hub_inertia)?;
        if !(1..=4).contains(&w.rows) {
            return Err(format!("wheel.rows = {}: expected 1..=4", w.rows));
        }
        if !(2..=32).contains(&w.rollers_per_row) {
            return Err(format!(
                "wheel.rollers_per_row = {}: expected 2..=32",
                w.rollers_per_row
            ));
        }
        pos("wheel.roller_mass", w.roller_mass)?;
        pos("wheel.roller_inertia", w.roller_inertia)?;
        pos("wheel.roller_sphere_radius", w.roller_sphere_radius)?;
        if w.roller_sphere_radius > w.radius {
            return Err(format!(
                "wheel.roller_sphere_radius = {}: expected at most wheel.radius = {}",
                w.roller_sphere_radius, w.radius
            ));
        }
        if !(w.row_spacing.is_finite() && w.row_spacing >= 0.0) {
            return Err(format!(
                "wheel.row_spacing = {}: expected a finite number >= 0",
                w.row_spacing
            ));
        }
        let body = &self.body;
        pos("body.plate_radius", body.plate_radius)?;
        pos("body.plate_thickness", body.plate_thickness)?;
        pos("body.plate_density", body.plate_density)?;
        pos("body.rod_diameter", body.rod_diameter)?;
        pos("body.rod_density", body.rod_density)?;
        if !(body.plate_heights[0] > 0.0 && body.plate_heights[1] > body.plate_heights[0]) {
            return Err(format!(
                "body.plate_heights = {:?}: expected 0 < lower < upper",
                body.plate_heights
            ));
        }
        for (name, v) in [
            ("body.motor_mass", body.motor_mass),
            ("body.electronics_mass", body.electronics_mass),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{name} = {v}: expected a finite number >= 0"));
            }
        }
        let m = &self.motor;
        pos("motor.resistance", m.resistance)?;
        pos("motor.inductance", m.inductance)?;
        pos("motor.motor_constant", m.motor_constant)?;
        pos("motor.gear_ratio", m.gear_ratio)?;
        pos("motor.rotor_inertia", m.rotor_inertia)?;
        pos("motor.supply_voltage", m.supply_voltage)?;
        if !(m.gear_efficiency > 0.0 && m.gear_efficiency <= 1.0) {
            return Err(format!(
                "motor.gear_efficiency = {}: expected 0 < efficiency <= 1",
                m.gear_efficiency
            ));
        }
        if !(m.encoder_cpr.is_finite() && m.encoder_cpr >= 0.0) {
            return Err(format!(
                "motor.encoder_cpr = {}: expected a finite number >= 0",
                m.encoder_cpr
            ));
        }
        let s = &self.speed_loop;
        for (name, v) in [
            ("speed_loop.p", s.p),
            ("speed_loop.i", s.i),
            ("speed_loop.d", s.d),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{name} = {v}: expected a finite number >= 0"));
            }
        }
        pos("speed_loop.n", s.n)?;
        pos("speed_loop.period", s.period)?;
        if !(self.friction.is_finite() && self.friction > 0.0) {
            return Err(format!(
                "friction = {}: expected a finite number > 0",
                self.friction
            ));
        }
        Ok(())
    }
}
