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
    /// A back-EMF constant k_e (V·s/rad) that differs from `motor_constant` (which is then
    /// the torque constant k_t alone); none, the default: k_e = k_t.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub back_emf_constant: Option<f64>,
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
    /// These parameters with the motors' torque constant scaled by `torque` and their
    /// back-EMF constant by `back_emf` (both 1: unchanged; otherwise the back-EMF constant
    /// is written out, since it no longer equals the torque constant).
    pub fn with_motor_scales(&self, torque: f64, back_emf: f64) -> Self {
        let mut p = self.clone();
        let m = &mut p.motor;
        let k_e = m.back_emf_constant.unwrap_or(m.motor_constant);
        if back_emf != 1.0 || torque != 1.0 {
            m.back_emf_constant = Some(k_e * back_emf);
        }
        m.motor_constant *= torque;
        p
    }

    /// Reads and checks the file; errors name the file, and the key with its valid range.
    pub fn load(path: &Path) -> Result<Self, String> {
        let text = twinlab_lab::scenario::read_toml_text(path)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        let p: Self = toml::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        p.validate()
            .map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(p)
    }

    /// Checks every value; the error names the key and the expected range.
    pub fn validate(&self) -> Result<(), String> {
        // Ranges wide enough for any table-top ballbot and narrow enough that the generated
        // robot stays a valid rigid-body model (no inertia that underflows, no roller
        // thrown metres off its wheel).
        let range = |name: &str, v: f64, lo: f64, hi: f64, unit: &str| {
            if v.is_finite() && (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(
                    format!("{name} = {v}: expected {lo} <= {name} <= {hi} {unit}")
                        .trim_end()
                        .to_string(),
                )
            }
        };
        let b = &self.ball;
        range("ball.radius", b.radius, 0.01, 2.0, "m")?;
        range("ball.mass", b.mass, 1e-3, 100.0, "kg")?;
        range("ball.inertia_factor", b.inertia_factor, 0.1, 1.0, "")?;
        let w = &self.wheel;
        range("wheel.radius", w.radius, 5e-3, 0.5, "m")?;
        if !(w.contact_zenith_deg > 5.0 && w.contact_zenith_deg < 85.0) {
            return Err(format!(
                "wheel.contact_zenith_deg = {}: expected 5 < zenith < 85",
                w.contact_zenith_deg
            ));
        }
        range(
            "wheel.first_azimuth_deg",
            w.first_azimuth_deg,
            -360.0,
            360.0,
            "deg",
        )?;
        range("wheel.roller_visual[0]", w.roller_visual[0], 1e-4, 0.5, "m")?;
        range("wheel.roller_visual[1]", w.roller_visual[1], 1e-4, 0.5, "m")?;
        range("wheel.hub_mass", w.hub_mass, 1e-4, 10.0, "kg")?;
        range("wheel.hub_inertia", w.hub_inertia, 1e-9, 1.0, "kg m^2")?;
        if !(1..=4).contains(&w.rows) {
            return Err(format!("wheel.rows = {}: expected 1..=4", w.rows));
        }
        if !(2..=32).contains(&w.rollers_per_row) {
            return Err(format!(
                "wheel.rollers_per_row = {}: expected 2..=32",
                w.rollers_per_row
            ));
        }
        range("wheel.roller_mass", w.roller_mass, 1e-5, 1.0, "kg")?;
        range(
            "wheel.roller_inertia",
            w.roller_inertia,
            1e-12,
            1e-2,
            "kg m^2",
        )?;
        range(
            "wheel.roller_sphere_radius",
            w.roller_sphere_radius,
            1e-4,
            w.radius,
            "m (at most wheel.radius)",
        )?;
        range(
            "wheel.row_spacing",
            w.row_spacing,
            0.0,
            w.radius,
            "m (at most wheel.radius)",
        )?;
        let body = &self.body;
        range("body.plate_radius", body.plate_radius, 0.01, 2.0, "m")?;
        range("body.plate_thickness", body.plate_thickness, 1e-3, 0.2, "m")?;
        range(
            "body.plate_density",
            body.plate_density,
            10.0,
            2e4,
            "kg/m^3",
        )?;
        range("body.rod_diameter", body.rod_diameter, 1e-3, 0.2, "m")?;
        range("body.rod_density", body.rod_density, 10.0, 2e4, "kg/m^3")?;
        let [lower, upper] = body.plate_heights;
        if !(lower > 0.0 && upper > lower && upper <= 10.0) {
            return Err(format!(
                "body.plate_heights = {:?}: expected 0 < lower < upper <= 10 m",
                body.plate_heights
            ));
        }
        range("body.motor_mass", body.motor_mass, 0.0, 10.0, "kg")?;
        range(
            "body.electronics_mass",
            body.electronics_mass,
            0.0,
            100.0,
            "kg",
        )?;
        let m = &self.motor;
        range("motor.resistance", m.resistance, 1e-3, 1e3, "ohm")?;
        range("motor.inductance", m.inductance, 1e-7, 1.0, "H")?;
        range(
            "motor.motor_constant",
            m.motor_constant,
            1e-4,
            10.0,
            "V s/rad",
        )?;
        if let Some(k_e) = m.back_emf_constant {
            range("motor.back_emf_constant", k_e, 1e-4, 10.0, "V s/rad")?;
        }
        range("motor.gear_ratio", m.gear_ratio, 0.1, 1e4, "")?;
        range(
            "motor.rotor_inertia",
            m.rotor_inertia,
            1e-10,
            1e-2,
            "kg m^2",
        )?;
        range("motor.supply_voltage", m.supply_voltage, 0.1, 1e3, "V")?;
        if !(m.gear_efficiency > 0.0 && m.gear_efficiency <= 1.0) {
            return Err(format!(
                "motor.gear_efficiency = {}: expected 0 < efficiency <= 1",
                m.gear_efficiency
            ));
        }
        range(
            "motor.encoder_cpr",
            m.encoder_cpr,
            0.0,
            1e6,
            "counts per turn",
        )?;
        let s = &self.speed_loop;
        range("speed_loop.p", s.p, 0.0, 1e4, "V per rad/s")?;
        range("speed_loop.i", s.i, 0.0, 1e4, "V per rad")?;
        range("speed_loop.d", s.d, 0.0, 1e4, "V s per rad/s")?;
        range("speed_loop.n", s.n, 1.0, 1e7, "rad/s")?;
        range("speed_loop.period", s.period, 1e-5, 1.0, "s")?;
        if !(self.friction.is_finite() && self.friction > 0.0 && self.friction <= 10.0) {
            return Err(format!(
                "friction = {}: expected 0 < friction <= 10",
                self.friction
            ));
        }
        Ok(())
    }
}
