//! The Rapier ballbot: the body a free rigid body, each wheel on an impulse revolute joint
//! (its axle) and the root of its own small multibody of rollers on continuous joints, the
//! ball a free body under the wheels on the floor. Only contacts connect the ball to the
//! rollers and the floor. The three DC motors turn the wheels against the body.
//!
//! Why this split: one multibody of body, wheels and rollers has 6 + 3 + 3·(rollers) DOFs,
//! and Rapier's cost per multibody grows steeply with its DOF count (dense mass matrix
//! rebuilt every substep); one multibody per wheel keeps each small, and the axle joint,
//! which only carries the wheel, is cheap as an impulse joint. Rollers stay multibody
//! links: a 5 g roller between a 4 kg body and the ball would let an impulse joint yield.
//!
//! Input: the three wheel-speed references (rad/s). Each motor driver runs the speed PID
//! (eq. 4.18) on its wheel at the speed loop's period (a whole number of physics steps)
//! and holds the voltage on its motor in between.
//!
//! Measured state (see [`STATES`]): the body's leans towards +x and +y (angles of its z
//! axis in the XZ and YZ planes) and their rates, the ball's position and velocity, the
//! heading, the wheel speeds (through the encoder when it has counts) and the body rates.

use super::generator::{
    roller_bound_radius, roller_link, roller_surface, wheel_joint, wheel_link, RollerShape,
    WheelKind, BALL, BODY, WHEEL_JOINT_PREFIX,
};
use super::kinematics::OmniKinematics;
use super::motor::DcMotor;
use super::params::BallbotParams;
use nalgebra::{DVector, Isometry3, Rotation3, Translation3, UnitQuaternion, Vector3};
use std::sync::Arc;
use twinlab_control::{Pid, PidGains};
use twinlab_lab::twin::Plant;
use twinlab_sim::{JointDof, MultibodyWorld, SimError, UrdfModel, WorldOptions};

/// Names of the measured state's components.
pub const STATES: [&str; 16] = [
    "lean_x",
    "lean_x_rate",
    "ball_x",
    "ball_vx",
    "lean_y",
    "lean_y_rate",
    "ball_y",
    "ball_vy",
    "yaw",
    "yaw_rate",
    "wheel_1_speed",
    "wheel_2_speed",
    "wheel_3_speed",
    "body_rate_x",
    "body_rate_y",
    "body_rate_z",
];

/// The ballbot's contact softness (natural frequency Hz, damping ratio): 100 Hz instead of
/// Rapier's 30, at which the ball sinks 5–8 mm into the rollers, meets them at a 48° zenith
/// instead of the design's 45° and turns 10–12% slower in spin than the wheels command
/// (kinematics table, README); at 100 Hz it sits 0.7 mm deep. Damping ratio Rapier's 10.
pub const CONTACT_SOFTNESS: [f64; 2] = [100.0, 10.0];

/// Radius (m) of the ball's contact patch on the floor, for its torsional friction: an
/// inflated ball flattens to the area load / gauge pressure, ~46 N / 1 bar ≈ 4.6 cm², a
/// 1.2 cm radius; 1 cm is taken (2 cm gives the same figures: the patch sticks).
pub const FLOOR_PATCH_RADIUS: f64 = 0.01;

/// The ballbot's physics step (s): 1.25 ms, the step the contacts and the speed loop need.
/// Against 0.5 ms every figure holds within 1.5% at 1.25 ms (kinematics, ripple, the
/// identified linearisation, the example's settle time, path and push) and within 2.6% at
/// 1/600 s; at 2 ms the speed loop, run every step, chatters (wheel-speed ripple 70–100%).
/// README, "The ballbot"; `twinlab run ballbot --set dt=…`.
pub const PHYSICS_STEP: f64 = 0.00125;

/// How the physics is set up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BallbotPhysics {
    /// Step (s).
    pub dt: f64,
    /// Rapier substeps per step.
    pub substeps: usize,
    /// Armature on every roller joint (kg·m²), a stabiliser for the light rollers.
    pub roller_armature: f64,
    /// Gravity (m/s²).
    pub gravity: f64,
    /// Contact softness: natural frequency (Hz) and damping ratio (see
    /// [`WorldOptions::contact_softness`]).
    pub contact_softness: [f64; 2],
    /// Contact recycling (see [`WorldOptions::contact_recycling`]).
    pub contact_recycling: bool,
    /// Jointed rollers, or the ideal-omniwheel constraint (then the URDF must be the
    /// variant without rollers, `generator::ideal_urdf`).
    pub wheels: WheelKind,
    /// The rollers' contact surface.
    pub roller_shape: RollerShape,
    /// Radius (m) of the ball's contact patch on the floor, for torsional friction
    /// (`MultibodyWorld::set_torsional_friction`); 0: a point contact, none.
    pub floor_patch_radius: f64,
    /// The ball held up into the wheels with this force (N; `Preload`); 0: none.
    pub preload: f64,
}

impl Default for BallbotPhysics {
    fn default() -> Self {
        Self {
            dt: PHYSICS_STEP,
            substeps: 1,
            roller_armature: 1e-5,
            gravity: 9.81,
            contact_softness: CONTACT_SOFTNESS,
            contact_recycling: true,
            wheels: WheelKind::Rollers,
            roller_shape: RollerShape::Barrel,
            floor_patch_radius: FLOOR_PATCH_RADIUS,
            preload: 0.0,
        }
    }
}

/// Solver substeps the ideal-omniwheel plant uses at least.
pub const IDEAL_SUBSTEPS: usize = 8;

/// The physics ballbot.
pub struct PhysicsBallbot {
    /// The Rapier world.
    pub world: MultibodyWorld,
    /// The parameters the URDF was generated from (motors, encoder).
    pub params: BallbotParams,
    /// The kinematics.
    pub kinematics: OmniKinematics,
    wheels: Vec<JointDof>,
    drives: Vec<Drive>,
    encoder: Option<Encoder>,
    dt: f64,
    /// A scheduled push: start (s), force (N), duration (s).
    push: Option<(f64, [f64; 2], f64)>,
    /// Physics steps per speed-loop update, and steps taken.
    loop_every: u64,
    steps: u64,
    /// Wheel torques applied directly, bypassing the drives (for identification).
    direct: Option<[f64; 3]>,
    /// Inputs are the motors' terminal voltages, bypassing the speed loops.
    open_loop: bool,
}

/// The names of the drives' telemetry: the three motors' voltages (V), then their
/// currents (A).
pub const MOTOR_TELEMETRY: [&str; 6] = [
    "voltage_1",
    "voltage_2",
    "voltage_3",
    "current_1",
    "current_2",
    "current_3",
];

/// The telemetry of three drives, named as in [`MOTOR_TELEMETRY`] (NaN for a drive that is
/// not there).
pub fn motor_telemetry(drives: &[Drive]) -> Vec<(&'static str, f64)> {
    MOTOR_TELEMETRY
        .iter()
        .enumerate()
        .map(|(k, &name)| (name, drives.get(k % 3).map_or(f64::NAN, |d| d.last[k / 3])))
        .collect()
}

/// One motor driver: its speed PID, the motor, what it did last step.
#[derive(Clone, Debug)]
pub struct Drive {
    /// The speed reference (rad/s).
    pub reference: f64,
    pid: Pid,
    motor: DcMotor,
    /// Mean voltage, current and torque over the last physics step.
    pub last: [f64; 3],
    /// An open-loop terminal voltage (V) in place of the speed PID's output (`None`: the
    /// PID drives the motor).
    pub voltage: Option<f64>,
}

impl Drive {
    /// A driver at rest whose PID runs every `loop_period` seconds.
    pub fn new(params: &BallbotParams, loop_period: f64) -> Self {
        Self {
            reference: 0.0,
            pid: speed_pid(params, loop_period),
            motor: DcMotor::new(params.motor.clone()),
            last: [0.0; 3],
            voltage: None,
        }
    }

    /// Puts the motor in its electrical steady state at wheel speed `wheel_speed` (rad/s)
    /// and its open-loop voltage, if it has one (else at its last voltage).
    pub fn settle(&mut self, wheel_speed: f64) {
        if let Some(v) = self.voltage {
            self.motor.set_voltage(v);
        }
        self.motor.settle(wheel_speed);
    }

    /// One physics step of `dt`: when `update`, the PID reads `measured` (rad/s) and sets
    /// the voltage; the motor then runs at the wheel's `true_speed`. Returns the torque.
    pub fn step(&mut self, measured: f64, true_speed: f64, update: bool, dt: f64) -> f64 {
        if let Some(v) = self.voltage {
            self.motor.set_voltage(v);
        } else if update {
            let volts = self.pid.update(self.reference - measured);
            self.motor.set_voltage(volts);
        }
        let m = self.motor.step(true_speed, dt);
        self.last = [self.motor.voltage(), m.current, m.torque];
        m.torque
    }
}

/// The PID of the speed loop from the parameter file, limited to the supply.
pub fn speed_pid(params: &BallbotParams, dt: f64) -> Pid {
    let s = &params.speed_loop;
    let v = params.motor.supply_voltage;
    Pid::new(
        PidGains {
            kp: s.p,
            ki: s.i,
            kd: s.d,
            n: s.n,
            out_min: -v,
            out_max: v,
        },
        dt,
    )
}

/// Physics steps per speed-loop update: the loop's period rounded to whole steps, at
/// least one.
pub fn speed_loop_steps(params: &BallbotParams, dt: f64) -> u64 {
    ((params.speed_loop.period / dt).round() as u64).max(1)
}

/// Quantised wheel angles and the speeds they give over one step.
#[derive(Clone, Debug)]
struct Encoder {
    resolution: f64,
    /// Last raw joint angle (rad, in (−π, π]) and the unwrapped angle.
    raw: [f64; 3],
    angle: [f64; 3],
    counts: [f64; 3],
    speeds: [f64; 3],
}

/// What the motors are doing: per wheel, voltage (V), mean current (A), torque (N·m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorReadout {
    /// Terminal voltages.
    pub voltage: [f64; 3],
    /// Mean currents over the last step.
    pub current: [f64; 3],
    /// Wheel torques over the last step.
    pub torque: [f64; 3],
}

/// Quantities of the body and ball read from a world.
pub fn measure(world: &MultibodyWorld, wheels: &[f64; 3]) -> DVector<f64> {
    let body = world.link_pose(BODY).unwrap_or_else(Isometry3::identity);
    let (_, wb) = world.link_velocity(BODY).unwrap_or(([0.0; 3], [0.0; 3]));
    let ball = world.link_pose(BALL).unwrap_or_else(Isometry3::identity);
    let (vball, _) = world.link_velocity(BALL).unwrap_or(([0.0; 3], [0.0; 3]));
    measured_state(
        &body,
        &Vector3::from(wb),
        &ball,
        &Vector3::from(vball),
        wheels,
    )
}

/// The measured state ([`STATES`]) of a body at `body` turning at `w` (world), a ball at
/// `ball` moving at `vball` (world) and wheels turning at `wheels` (rad/s).
pub fn measured_state(
    body: &Isometry3<f64>,
    w: &Vector3<f64>,
    ball: &Isometry3<f64>,
    vball: &Vector3<f64>,
    wheels: &[f64; 3],
) -> DVector<f64> {
    let r = body.rotation;
    let zb = r * Vector3::z();
    let zdot = w.cross(&zb);
    let lean = |c: f64, cdot: f64| {
        (
            c.atan2(zb.z),
            (cdot * zb.z - c * zdot.z) / (c * c + zb.z * zb.z),
        )
    };
    let (lx, lx_rate) = lean(zb.x, zdot.x);
    let (ly, ly_rate) = lean(zb.y, zdot.y);
    let (yaw, _) = heading(&r.to_rotation_matrix());
    let body_rates = r.inverse() * w;
    DVector::from_vec(vec![
        lx,
        lx_rate,
        ball.translation.x,
        vball[0],
        ly,
        ly_rate,
        ball.translation.y,
        vball[1],
        yaw,
        w.z,
        wheels[0],
        wheels[1],
        wheels[2],
        body_rates.x,
        body_rates.y,
        body_rates.z,
    ])
}

/// The heading ψ of an attitude `R = R_tilt R_z(ψ)` (the tilt about a horizontal axis,
/// as in 3.36), and the tilt.
pub fn heading(r: &Rotation3<f64>) -> (f64, Rotation3<f64>) {
    let zb = r * Vector3::z();
    let tilt = Rotation3::rotation_between(&Vector3::z(), &zb).unwrap_or_else(Rotation3::identity);
    let yaw = tilt.inverse() * r;
    let x = yaw * Vector3::x();
    (x.y.atan2(x.x), tilt)
}

impl PhysicsBallbot {
    /// Builds the world from the generated URDF and its parameters, the ball resting on the
    /// floor, the body upright above it.
    pub fn new(
        urdf: Arc<UrdfModel>,
        params: BallbotParams,
        physics: BallbotPhysics,
    ) -> Result<Self, SimError> {
        let options = WorldOptions {
            dt: physics.dt,
            // The ideal omniwheels are impulse joints solved together with the axles and
            // the floor contact: one solver pass leaves them slipping (measured in the
            // kinematics validation: 19% at 1 substep, 0.9% at 4, 0.2% at 8).
            substeps: match physics.wheels {
                WheelKind::Rollers => physics.substeps,
                WheelKind::Ideal => physics.substeps.max(IDEAL_SUBSTEPS),
            },
            gravity: [0.0, 0.0, -physics.gravity],
            fixed_root: false,
            self_contacts: false,
            root_position: [0.0, 0.0, params.ball.radius],
            friction: params.friction,
            ground: true,
            // The rollers next to the touching one are millimetres from the ball: with the
            // engine's 2 cm most of the 18 rollers carry a speculative contact. 2 mm (the
            // ball moves < 2 mm per step below 2 m/s) cuts 6% of the instructions per step;
            // kinematic errors and ripple stay within 0.1%, while figures dominated by the
            // rollers' ~0.01 rad lean jitter (the last 0.01 rad crossing, the edge point of
            // the yaw sweep) move with it (README, "The ballbot").
            prediction_distance: 2e-3,
            contact_softness: physics.contact_softness,
            contact_recycling: physics.contact_recycling,
        };
        let assembly = twinlab_sim::Assembly {
            joint_armature: physics.roller_armature,
            impulse_joint_prefix: Some(WHEEL_JOINT_PREFIX),
            // Rollers touch only the ball (and the floor when the robot lies on it): the
            // six rollers of a wheel overlap each other, 45 pairs the engine would filter
            // out every step (3% of the instructions).
            exclusive_contacts: Some(("roller_", BALL)),
        };
        let has_rollers = urdf
            .robot
            .links
            .iter()
            .any(|l| l.name.starts_with("roller_"));
        let mut world = MultibodyWorld::assembled(urdf, options, assembly)?;
        if has_rollers && physics.roller_shape == RollerShape::Barrel {
            let bound = roller_bound_radius(&params);
            for i in 0..3 {
                for r in 0..params.wheel.rows {
                    for k in 0..params.wheel.rollers_per_row {
                        let surface = roller_surface(&params, r, k, RollerShape::Barrel);
                        world.set_roller_surface(&roller_link(i, r, k), surface, bound)?;
                    }
                }
            }
        }
        world.set_torsional_friction(BALL, physics.floor_patch_radius)?;
        world.set_preload(BODY, BALL, physics.preload)?;
        if physics.wheels == WheelKind::Ideal {
            if has_rollers {
                return Err(SimError::Engine {
                    path: world.urdf().path.clone(),
                    message: "wheels = ideal needs the URDF without rollers (`twinlab generate-urdf --ideal`, assets/ballbot_ideal.urdf)".into(),
                });
            }
            for i in 0..3 {
                world.add_omniwheel(
                    BALL,
                    params.ball.radius,
                    &wheel_link(i),
                    params.wheel.radius,
                    [0.0; 3],
                    [1.0, 0.0, 0.0],
                )?;
            }
        }
        let wheels = (0..3)
            .map(|i| world.joint(&wheel_joint(i)))
            .collect::<Result<Vec<_>, _>>()?;
        let loop_every = speed_loop_steps(&params, physics.dt);
        let drives = (0..3)
            .map(|_| Drive::new(&params, physics.dt * loop_every as f64))
            .collect();
        let encoder = (params.motor.encoder_cpr > 0.0).then(|| Encoder {
            resolution: std::f64::consts::TAU
                / (params.motor.encoder_cpr * params.motor.gear_ratio),
            raw: [0.0; 3],
            angle: [0.0; 3],
            counts: [0.0; 3],
            speeds: [0.0; 3],
        });
        Ok(Self {
            kinematics: OmniKinematics::new(&params),
            world,
            params,
            wheels,
            drives,
            encoder,
            dt: physics.dt,
            push: None,
            loop_every,
            steps: 0,
            direct: None,
            open_loop: false,
        })
    }

    /// Tilts the robot (body, wheels, rollers — not the ball) about the ball's centre by
    /// `lean_x` towards +x and `lean_y` towards +y, and turns it to heading `yaw`.
    pub fn tilt(&mut self, lean_x: f64, lean_y: f64, yaw: f64) {
        let centre = self
            .world
            .link_pose(BALL)
            .map(|p| p.translation.vector)
            .unwrap_or_else(Vector3::zeros);
        let r = OmniKinematics::tilt_rotation(lean_x, lean_y)
            * Rotation3::from_axis_angle(&Vector3::z_axis(), yaw);
        let about = Translation3::from(centre)
            * Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from(r))
            * Translation3::from(-centre);
        self.world.move_links(|name| name != BALL, &about);
    }

    /// Wheel speeds relative to the body (rad/s), true values.
    pub fn wheel_speeds(&self) -> [f64; 3] {
        std::array::from_fn(|i| self.world.velocity(&self.wheels[i]))
    }

    /// The motors' mean voltages, currents and torques over the last step.
    pub fn motors(&self) -> MotorReadout {
        MotorReadout {
            voltage: std::array::from_fn(|i| self.drives[i].last[0]),
            current: std::array::from_fn(|i| self.drives[i].last[1]),
            torque: std::array::from_fn(|i| self.drives[i].last[2]),
        }
    }

    /// The wheel-speed references in force (rad/s).
    pub fn references(&self) -> [f64; 3] {
        std::array::from_fn(|i| self.drives[i].reference)
    }

    /// The speeds the drives' PIDs read (rad/s): the encoder's when it has counts.
    fn measured_speeds(&self) -> [f64; 3] {
        match &self.encoder {
            Some(e) => e.speeds,
            None => self.wheel_speeds(),
        }
    }

    /// The ball's angular velocity (world).
    pub fn ball_rate(&self) -> Vector3<f64> {
        Vector3::from(
            self.world
                .link_velocity(BALL)
                .map(|v| v.1)
                .unwrap_or([0.0; 3]),
        )
    }

    /// The body's attitude.
    pub fn body_attitude(&self) -> Rotation3<f64> {
        self.world
            .link_pose(BODY)
            .map(|p| p.rotation.to_rotation_matrix())
            .unwrap_or_else(Rotation3::identity)
    }

    /// Applies wheel torques (N·m) directly instead of the motor drives (`None`: drives).
    pub fn set_direct_torques(&mut self, torques: Option<[f64; 3]>) {
        self.direct = torques;
    }

    /// Wheel torques that put the torque `t` (body frame, N·m) on the ball and `−t` on the
    /// body: `τ_w = M⁻ᵀ t` (power balance with ω_w = M ω_rel).
    pub fn wheel_torques_for(&self, t: &Vector3<f64>) -> [f64; 3] {
        let m = self.kinematics.matrix();
        let w = m
            .transpose()
            .try_inverse()
            .map(|inv| inv * t)
            .unwrap_or_else(Vector3::zeros);
        [w.x, w.y, w.z]
    }

    /// An independent copy (world, drives, encoder), for finite differences.
    pub fn duplicate(&self) -> Self {
        Self {
            world: self.world.duplicate(),
            params: self.params.clone(),
            kinematics: self.kinematics.clone(),
            wheels: self.wheels.clone(),
            drives: self.drives.clone(),
            encoder: self.encoder.clone(),
            dt: self.dt,
            push: self.push,
            loop_every: self.loop_every,
            steps: self.steps,
            direct: self.direct,
            open_loop: self.open_loop,
        }
    }

    /// Takes the motors' terminal voltages (V, clamped to the supply) as its input instead
    /// of the wheel-speed references: the speed loops are bypassed.
    pub fn set_open_loop_voltages(&mut self, on: bool) {
        self.open_loop = on;
        if !on {
            for d in &mut self.drives {
                d.voltage = None;
            }
        }
    }

    /// Pushes the body horizontally at its centre of mass with `force` (N) from `start`
    /// for `duration` seconds of simulated time.
    pub fn schedule_push(&mut self, start: f64, force: [f64; 2], duration: f64) {
        self.push = Some((start, force, duration));
    }

    /// The links drawn for wheel `i` (hub) — for callers that colour them.
    pub fn wheel_link(i: usize) -> String {
        wheel_link(i)
    }
}

impl Plant for PhysicsBallbot {
    fn state(&self) -> DVector<f64> {
        measure(&self.world, &self.measured_speeds())
    }
    /// Input: the three wheel-speed references (rad/s), or with
    /// [`PhysicsBallbot::set_open_loop_voltages`] the three motor voltages (V); entries
    /// beyond are ignored.
    fn set_input(&mut self, u: &DVector<f64>) {
        for (d, r) in self.drives.iter_mut().zip(u.iter()) {
            let r = if r.is_finite() { *r } else { 0.0 };
            if self.open_loop {
                d.voltage = Some(r);
            } else {
                d.reference = r;
            }
        }
    }
    fn step(&mut self) {
        if let Some(push) = self.push {
            let f = push_force(push, self.world.time());
            self.world
                .set_link_wrench(BODY, [f[0], f[1], 0.0], [0.0; 3]);
        }
        let true_speeds = self.wheel_speeds();
        let measured = self.measured_speeds();
        let update = self.steps.is_multiple_of(self.loop_every);
        self.steps += 1;
        if let Some(t) = self.direct {
            for (i, w) in self.wheels.iter().enumerate() {
                self.world.set_effort(w, t[i]);
                self.drives[i].last = [0.0, 0.0, t[i]];
            }
            self.world.step();
            return;
        }
        for i in 0..3 {
            let torque = self.drives[i].step(measured[i], true_speeds[i], update, self.dt);
            self.world.set_effort(&self.wheels[i], torque);
        }
        self.world.step();
        if let Some(e) = &mut self.encoder {
            for i in 0..3 {
                let raw = self.world.position(&self.wheels[i]);
                let turn = (raw - e.raw[i] + std::f64::consts::PI)
                    .rem_euclid(std::f64::consts::TAU)
                    - std::f64::consts::PI;
                e.raw[i] = raw;
                e.angle[i] += turn;
                let counts = (e.angle[i] / e.resolution).floor();
                e.speeds[i] = (counts - e.counts[i]) * e.resolution / self.dt;
                e.counts[i] = counts;
            }
        }
    }
    fn world(&self) -> Option<&MultibodyWorld> {
        Some(&self.world)
    }
    fn telemetry(&self) -> Vec<(&'static str, f64)> {
        motor_telemetry(&self.drives)
    }
}

/// The horizontal push (N) at time `t` of a push `(start, force, duration)`: `force` from
/// `start` for `duration` seconds, zero otherwise.
pub fn push_force((start, force, duration): (f64, [f64; 2], f64), t: f64) -> [f64; 2] {
    if t >= start && t < start + duration {
        force
    } else {
        [0.0; 2]
    }
}
