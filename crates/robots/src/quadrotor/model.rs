//! The analytic quadrotor (the RPG document §7.3.3) as a plant beside the Rapier one: the same
//! motor dynamics (eq. 6) and allocation with κ(f) (eqs. 1, 2, 5), the rigid-body model
//! (188–194, with rotor drag 8) integrated by RK4 for position, velocity and rates and by
//! the exact zero-order quaternion update (204) with the step's mid-point rates.

use super::powertrain::Powertrain;
use super::state::quat;
use nalgebra::DVector;
use twinlab_control::rpg::mixer::MixerConfig;
use twinlab_lab::actuator::Actuator;
use twinlab_lab::twin::{ModelPlant, PoseFn};
use twinlab_models::integrate::rk4_step;
use twinlab_models::quadrotor::{integrate_quaternion, QuadrotorBody};
use twinlab_models::ModelError;

/// The model plant: the rigid body (13 states `[p, v, q, ω]`) driven by [`RotorDrive`],
/// advanced by [`rk4_exact_attitude`]; its state ends with the battery voltage like the
/// physics'.
pub type ModelQuadrotor = ModelPlant<QuadrotorBody, RotorDrive>;

/// The rotors as the model feels them: the [`Powertrain`] the physics has (latency,
/// first-order motors, battery), then the allocation (eqs. 1, 2, 5 with κ(f)) from the
/// four produced thrusts to the collective thrust and body torques `[c, η]`.
pub struct RotorDrive {
    power: Powertrain,
    mixer: MixerConfig,
    /// The voltage an attached battery starts at (V); ≤ 0 for a full charge.
    start_voltage: f64,
    out: DVector<f64>,
    voltage: [f64; 1],
}

impl Actuator for RotorDrive {
    fn command(&mut self, u: &DVector<f64>) {
        self.power.send([u[0], u[1], u[2], u[3]]);
    }
    fn step(&mut self, _x: &DVector<f64>) -> &DVector<f64> {
        let produced = self.power.step();
        let (eta, c) = self.mixer.forward(&produced);
        self.out.copy_from_slice(&[c, eta[0], eta[1], eta[2]]);
        self.voltage = [self.power.voltage()];
        &self.out
    }
    fn states(&self) -> &[f64] {
        &self.voltage
    }
    fn fault(&self) -> Option<String> {
        self.power.fault()
    }
}

impl RotorDrive {
    /// The motor thrusts now (N).
    pub fn thrusts(&self) -> [f64; 4] {
        self.power.thrusts()
    }

    /// Sets the motors' current thrusts (N), e.g. to match another plant's motor state.
    pub fn set_thrusts(&mut self, thrusts: [f64; 4]) {
        self.power.set_thrusts(thrusts);
    }
}

/// RK4 (the RPG document's eqs. 188–194 with rotor drag, eq. 8) for position, velocity
/// and rates, then the exact zero-order quaternion update (eq. 204) with the step's
/// mid-point rates.
pub fn rk4_exact_attitude(
    body: &QuadrotorBody,
    x: &DVector<f64>,
    u: &DVector<f64>,
    dt: f64,
) -> Result<DVector<f64>, ModelError> {
    let mut next = rk4_step(body, x, u, dt)?;
    let mid = [
        0.5 * (x[10] + next[10]),
        0.5 * (x[11] + next[11]),
        0.5 * (x[12] + next[12]),
    ];
    let q = integrate_quaternion([x[6], x[7], x[8], x[9]], mid, dt);
    for (slot, v) in next.iter_mut().skip(6).zip(q) {
        *slot = v;
    }
    Ok(next)
}

/// A model from state `x0 = [p, v, q, ω]` (and optionally the voltage a battery attached
/// later starts at) with rotors at hover thrust.
pub fn hovering(
    body: QuadrotorBody,
    mixer: MixerConfig,
    alpha: f64,
    x0: DVector<f64>,
    dt: f64,
    poses: PoseFn,
) -> ModelQuadrotor {
    let hover = body.mass * body.gravity / 4.0;
    let drive = RotorDrive {
        power: Powertrain::new(alpha, dt, [hover; 4]).with_thrust_limits(mixer.thrust_limits),
        mixer,
        start_voltage: x0.get(13).copied().unwrap_or(0.0),
        out: DVector::zeros(4),
        voltage: [0.0],
    };
    let x = x0.rows(0, 13).into_owned();
    ModelPlant::driven(body, drive, x, dt, poses)
        .with_step_rule(rk4_exact_attitude)
        .with_state_telemetry(super::state::attitude)
}

/// What the model plant adds to [`ModelPlant`] for the quadrotor: its battery and latency,
/// and access to its motors (a trait, since the plant type is the lab core's).
pub trait QuadrotorModel: Sized {
    /// Gives the model the same battery as the physics. The voltage starts at full charge
    /// unless the initial state gave one.
    fn with_battery(self, battery: super::params::BatterySection) -> Self;
    /// Delays every command by `latency` seconds (0 for none), as the physics does.
    fn with_latency(self, latency: f64) -> Self;
    /// The motor thrusts now (N).
    fn thrusts(&self) -> [f64; 4];
    /// Sets the motors' current thrusts (N), e.g. to match another plant's motor state.
    fn set_thrusts(&mut self, thrusts: [f64; 4]);
}

impl QuadrotorModel for ModelQuadrotor {
    fn with_battery(mut self, battery: super::params::BatterySection) -> Self {
        let drive = self.actuator_mut();
        let v = if drive.start_voltage <= 0.0 {
            battery.full_voltage
        } else {
            drive.start_voltage
        };
        drive.power = drive.power.clone().with_battery(battery, v);
        drive.voltage = [v];
        self
    }
    fn with_latency(mut self, latency: f64) -> Self {
        let drive = self.actuator_mut();
        drive.power = drive.power.clone().with_latency(latency);
        self
    }
    fn thrusts(&self) -> [f64; 4] {
        self.actuator().thrusts()
    }
    fn set_thrusts(&mut self, thrusts: [f64; 4]) {
        self.actuator_mut().set_thrusts(thrusts);
    }
}

/// The attitude of a state vector.
pub fn attitude(x: &DVector<f64>) -> nalgebra::UnitQuaternion<f64> {
    quat(x, 6)
}
