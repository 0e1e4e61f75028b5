//! The shared twin loop.

use crate::actuator::{Actuator, Direct};
use crate::history::{History, Keep, Thinning};
use crate::timing::Timing;
use nalgebra::{DVector, Isometry3};
use twinlab_control::Controller;
use twinlab_models::{integrate::rk4_step, Dynamics, ModelError};
use twinlab_sim::MultibodyWorld;

/// World poses of a robot's links, by URDF link name.
pub type LinkPoses = Vec<(String, Isometry3<f64>)>;

/// Maps a model state to link poses (for drawing an analytic model's robot).
pub type PoseFn = Box<dyn Fn(&DVector<f64>) -> LinkPoses + Send>;

/// A simulated plant stepped at a fixed physics rate: the Rapier physics and every analytic
/// model are plants, so one loop ([`Twin::run`]) drives them all.
///
/// ```
/// use nalgebra::{DMatrix, DVector};
/// use twinlab_control::StateFeedback;
/// use twinlab_models::particle::Particle;
/// use twinlab_lab::timing::Timing;
/// use twinlab_lab::twin::{Member, ModelPlant, Role, Saturation, Twin};
///
/// // A 1 kg double integrator integrated by RK4 at 1 ms, under PD control to x = 0.
/// let plant = ModelPlant::new(Particle::new(1.0).unwrap(), DVector::from_vec(vec![1.0, 0.0]),
///     1e-3, Box::new(|_| Vec::new()));
/// let pd = StateFeedback::regulator(DMatrix::from_row_slice(1, 2, &[10.0, 5.0]), "PD");
/// let mut twin = Twin::new(vec![Member::new(Role::Model("model"), Box::new(plant), Box::new(pd))],
///     &["position", "velocity"], 1e6);
/// let timing = Timing::new(1e-3, 1, 0.01, 0.01, 10.0);
/// twin.run(&timing, &Saturation(DVector::from_element(1, 100.0)), |_| Ok(())).unwrap();
/// let end = twin.members[0].trajectory.x.last().unwrap()[0];
/// assert!(end.abs() < 1e-3, "settled at {end}");
/// ```
pub trait Plant: Send {
    /// The state the controller sees.
    fn state(&self) -> DVector<f64>;
    /// Sets the input, held until the next call.
    fn set_input(&mut self, u: &DVector<f64>);
    /// Advances one physics step.
    fn step(&mut self);
    /// The Rapier world the plant steps, if it steps one: its clock and link poses are the
    /// plant's (the three methods below default to the world's). A plant without a world
    /// (an analytic model) implements those three instead.
    fn world(&self) -> Option<&MultibodyWorld> {
        None
    }
    /// The physics step it advances by (s): the twin checks it against the robot's timing
    /// (NaN, refused by the twin, where the plant says neither its step nor its world).
    fn step_size(&self) -> f64 {
        self.world().map_or(f64::NAN, |w| w.options().dt)
    }
    /// Simulated time (s).
    fn time(&self) -> f64 {
        self.world().map_or(f64::NAN, |w| w.time())
    }
    /// World poses of the robot's links (for drawing).
    fn link_poses(&self) -> Vec<(String, Isometry3<f64>)> {
        self.world().map(|w| w.link_poses()).unwrap_or_default()
    }
    /// Internal signals worth plotting (motor voltages, currents), name and value.
    fn telemetry(&self) -> Vec<(&'static str, f64)> {
        Vec::new()
    }
    /// A fault the plant cannot go on from (an empty battery), checked every control tick.
    fn fault(&self) -> Option<String> {
        None
    }
}

/// A plant behind the interface, as a twin's members and environments hold it.
pub type BoxedPlant = Box<dyn Plant>;

/// Turns a new input into the inner plant's, given the inner plant's state then.
pub type InputMap = Box<dyn FnMut(&DVector<f64>, &DVector<f64>) -> DVector<f64> + Send>;

/// A plant driven through inner loops: each new input is turned into the inner plant's by
/// `map` (with the inner plant's state then), and everything else is the inner plant's.
/// An environment's action level is one (the quadrotor's body-rate loop).
pub struct InputMapped {
    inner: BoxedPlant,
    map: InputMap,
}

impl InputMapped {
    /// `inner` driven through `map`.
    pub fn new(inner: BoxedPlant, map: InputMap) -> Self {
        Self { inner, map }
    }
}

impl Plant for InputMapped {
    fn state(&self) -> DVector<f64> {
        self.inner.state()
    }
    fn set_input(&mut self, u: &DVector<f64>) {
        let inner = (self.map)(&self.inner.state(), u);
        self.inner.set_input(&inner);
    }
    fn step(&mut self) {
        self.inner.step();
    }
    fn step_size(&self) -> f64 {
        self.inner.step_size()
    }
    fn time(&self) -> f64 {
        self.inner.time()
    }
    fn link_poses(&self) -> LinkPoses {
        self.inner.link_poses()
    }
    fn telemetry(&self) -> Vec<(&'static str, f64)> {
        self.inner.telemetry()
    }
    fn fault(&self) -> Option<String> {
        self.inner.fault()
    }
}

/// How a model plant advances its state over one step: `(model, x, u, dt) → x(t + dt)`.
pub type StepRule<M> =
    fn(&M, &DVector<f64>, &DVector<f64>, f64) -> Result<DVector<f64>, ModelError>;

/// An analytic model integrated at the physics step (RK4 unless a [`StepRule`] says
/// otherwise), its input from an [`Actuator`] stage ([`Direct`]: the command held per step).
/// Its state is the model's, then the actuator's own.
pub struct ModelPlant<M: Dynamics, A: Actuator = Direct> {
    /// The model.
    pub model: M,
    actuator: A,
    step_rule: StepRule<M>,
    x: DVector<f64>,
    dt: f64,
    steps: u64,
    poses: PoseFn,
    state_telemetry: Option<StateTelemetry>,
    integration_fault: Option<String>,
}

/// Telemetry read off a model's state (e.g. a quaternion's Euler angles).
pub type StateTelemetry = fn(&DVector<f64>) -> Vec<(&'static str, f64)>;

impl<M: Dynamics> ModelPlant<M> {
    /// A model plant from `x0` fed the command directly; `poses` maps a state to link
    /// poses for drawing.
    pub fn new(model: M, x0: DVector<f64>, dt: f64, poses: PoseFn) -> Self {
        let direct = Direct::new(model.input_dim());
        Self::driven(model, direct, x0, dt, poses)
    }
}

impl<M: Dynamics, A: Actuator> ModelPlant<M, A> {
    /// A model plant from `x0` (the model's state) driven through `actuator`.
    pub fn driven(model: M, actuator: A, x0: DVector<f64>, dt: f64, poses: PoseFn) -> Self {
        Self {
            model,
            actuator,
            step_rule: rk4_step::<M>,
            x: x0,
            dt,
            steps: 0,
            poses,
            state_telemetry: None,
            integration_fault: None,
        }
    }

    /// The same plant advanced by `rule` instead of RK4.
    pub fn with_step_rule(mut self, rule: StepRule<M>) -> Self {
        self.step_rule = rule;
        self
    }

    /// The same plant reporting `telemetry` of its model state too (after the actuator's).
    pub fn with_state_telemetry(mut self, telemetry: StateTelemetry) -> Self {
        self.state_telemetry = Some(telemetry);
        self
    }

    /// The model's state (without the actuator's).
    pub fn model_state(&self) -> &DVector<f64> {
        &self.x
    }

    /// The actuator stage.
    pub fn actuator(&self) -> &A {
        &self.actuator
    }

    /// The actuator stage, to change its state (e.g. to match another plant's motors).
    pub fn actuator_mut(&mut self) -> &mut A {
        &mut self.actuator
    }
}

impl<M: Dynamics + Send, A: Actuator> Plant for ModelPlant<M, A> {
    fn state(&self) -> DVector<f64> {
        let own = self.actuator.states();
        if own.is_empty() {
            return self.x.clone();
        }
        let mut x = DVector::zeros(self.x.len() + own.len());
        x.rows_mut(0, self.x.len()).copy_from(&self.x);
        x.rows_mut(self.x.len(), own.len()).copy_from_slice(own);
        x
    }
    fn set_input(&mut self, u: &DVector<f64>) {
        self.actuator.command(u);
    }
    fn step(&mut self) {
        let u = self.actuator.step(&self.x);
        // The clock advances whatever happens; a failed step is a fault, not a freeze.
        match (self.step_rule)(&self.model, &self.x, u, self.dt) {
            Ok(next) => self.x = next,
            Err(e) => self.integration_fault = Some(format!("model integration failed: {e}")),
        }
        self.steps += 1;
    }
    fn fault(&self) -> Option<String> {
        self.integration_fault
            .clone()
            .or_else(|| self.actuator.fault())
    }
    fn time(&self) -> f64 {
        self.steps as f64 * self.dt
    }
    fn step_size(&self) -> f64 {
        self.dt
    }
    fn link_poses(&self) -> Vec<(String, Isometry3<f64>)> {
        (self.poses)(&self.x)
    }
    fn telemetry(&self) -> Vec<(&'static str, f64)> {
        let mut out = self.actuator.telemetry();
        if let Some(f) = self.state_telemetry {
            out.extend(f(&self.x));
        }
        out
    }
}

/// What a run produced for one plant, sampled at every control tick.
#[derive(Clone, Debug, Default)]
pub struct Trajectory {
    /// Sample times (s).
    pub t: Vec<f64>,
    /// States at those times.
    pub x: Vec<DVector<f64>>,
    /// Inputs applied from those times on (after saturation).
    pub u: Vec<DVector<f64>>,
}

impl Trajectory {
    /// State component `i` over time.
    pub fn component(&self, i: usize) -> Vec<f64> {
        self.x.iter().map(|x| x[i]).collect()
    }
    /// Input component `i` over time.
    pub fn input(&self, i: usize) -> Vec<f64> {
        self.u.iter().map(|u| u[i]).collect()
    }
}

/// Why a run stopped early.
#[derive(Debug, thiserror::Error)]
pub enum TwinError {
    /// A plant's state left the valid range.
    #[error("{plant}: diverged at step {step} (t = {time:.4} s): {quantity} = {value}")]
    Diverged {
        /// Which plant.
        plant: String,
        /// Control tick.
        step: usize,
        /// Its time.
        time: f64,
        /// State component name.
        quantity: String,
        /// Its value.
        value: f64,
    },
    /// A plant reported a fault it cannot go on from (e.g. an empty battery).
    #[error("{plant}: {message} at step {step} (t = {time:.4} s)")]
    Fault {
        /// Which plant.
        plant: String,
        /// Control tick.
        step: usize,
        /// Its time.
        time: f64,
        /// What happened.
        message: String,
    },
    /// An observer (e.g. the recorder) failed.
    #[error("{0}")]
    Observer(String),
    /// A plant steps at another rate than the robot's timing says.
    #[error("{plant}: steps by {plant_dt} s, but the timing's physics step is {timing_dt} s")]
    Timing {
        /// Which plant.
        plant: String,
        /// Its step (s).
        plant_dt: f64,
        /// The timing's step (s).
        timing_dt: f64,
    },
}

/// What a plant stands for in a twin: the engine, an analytic model, or a linearisation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Role {
    /// The Rapier multibody: the reference every model is compared with.
    Physics,
    /// An analytic (nonlinear) model, by name (`model` for a robot's main one).
    Model(&'static str),
    /// The linearisation of the main model at its operating point.
    Linear,
    /// A reference solution the others are compared with, by name (a closed form): run,
    /// recorded and tabulated like a plant, but not an environment's plant (it ignores its
    /// input).
    Reference(&'static str),
}

impl Role {
    /// The label in plots, CSV columns and reports: `physics`, the model's name, `linear`.
    pub fn label(&self) -> &'static str {
        match self {
            Role::Physics => "physics",
            Role::Model(name) | Role::Reference(name) => name,
            Role::Linear => "linear",
        }
    }
}

impl std::fmt::Display for Role {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.label())
    }
}

/// One plant of a twin run with its own controller instance.
pub struct Member {
    /// What the plant stands for.
    pub role: Role,
    /// Label in plots and reports (the role's label).
    pub label: String,
    /// The plant.
    pub plant: Box<dyn Plant>,
    /// Its controller.
    pub controller: Box<dyn Controller>,
    /// What it did.
    pub trajectory: Trajectory,
}

impl Member {
    /// A member with an empty trajectory, labelled by its role.
    pub fn new(role: Role, plant: Box<dyn Plant>, controller: Box<dyn Controller>) -> Self {
        Self {
            role,
            label: role.label().to_string(),
            plant,
            controller,
            trajectory: Trajectory::default(),
        }
    }
}

/// Symmetric saturation of each input: `|u_i| ≤ limit_i`.
#[derive(Clone, Debug)]
pub struct Saturation(pub DVector<f64>);

impl Saturation {
    /// Clamps `u` in place; returns whether any entry was clipped.
    pub fn apply(&self, u: &mut DVector<f64>) -> bool {
        let mut clipped = false;
        for (v, lim) in u.iter_mut().zip(self.0.iter()) {
            let c = v.clamp(-lim, *lim);
            clipped |= c != *v;
            *v = c;
        }
        clipped
    }
}

static INTERRUPT: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

static SIMULATING: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// Marks a stretch of work during which an interruption is graceful (see [`on_signal`]);
/// dropping it ends the stretch. [`Twin::run`] holds one, and so does a command line around
/// its simulations and the writing of their results.
pub struct SimulationScope(());

impl Drop for SimulationScope {
    fn drop(&mut self) {
        SIMULATING.fetch_sub(1, std::sync::atomic::Ordering::SeqCst);
    }
}

/// Starts a [`SimulationScope`].
pub fn simulating() -> SimulationScope {
    SIMULATING.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    SimulationScope(())
}

/// The signal handler's policy (Ctrl-C, SIGTERM), the usual convention: during a
/// simulation the first signal asks every running twin to stop at its next control tick
/// (what was computed is written); a second signal, or one outside any simulation (e.g.
/// while blocked opening a FIFO), ends the process at once with exit code 130.
pub fn on_signal() {
    INTERRUPTS.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    let second = INTERRUPT.swap(true, std::sync::atomic::Ordering::SeqCst);
    if second || SIMULATING.load(std::sync::atomic::Ordering::SeqCst) == 0 {
        std::process::exit(130);
    }
}

/// Asks every running twin to stop at its next control tick (e.g. from a SIGINT handler):
/// the run returns what it has so far as a normal, shorter run, so recordings, CSV and
/// reports are written as usual. Stays set until [`clear_interrupt`].
pub fn request_interrupt() {
    INTERRUPTS.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    INTERRUPT.store(true, std::sync::atomic::Ordering::SeqCst);
}

/// How many interruptions have been requested so far: a call that reads it before and after
/// its job knows whether a signal (anyone's) may have cut the job short.
pub fn interrupts() -> usize {
    INTERRUPTS.load(std::sync::atomic::Ordering::SeqCst)
}

static INTERRUPTS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// Whether an interruption was requested.
pub fn interrupt_requested() -> bool {
    INTERRUPT.load(std::sync::atomic::Ordering::SeqCst)
}

/// Clears a requested interruption.
pub fn clear_interrupt() {
    INTERRUPT.store(false, std::sync::atomic::Ordering::SeqCst);
}

/// Wall-clock time spent in each part of a run (s), for benchmarks.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TwinTimings {
    /// Stepping the member labelled `physics`.
    pub physics: f64,
    /// Stepping every other member (analytic models).
    pub models: f64,
    /// Controllers, saturation and state reads.
    pub controller: f64,
    /// The observer (recording).
    pub observer: f64,
    /// Physics steps taken by the `physics` member.
    pub physics_steps: u64,
    /// The run stopped early because an interruption was requested, at this time (s).
    pub interrupted_at: Option<f64>,
    /// The run was longer than its history's bound: its trajectories keep every this many
    /// control ticks, plus the last ([`crate::history`]).
    pub thinned_to: Option<usize>,
}

/// Plants run in lockstep.
pub struct Twin {
    /// The plants.
    pub members: Vec<Member>,
    /// Names of the state components (for divergence messages).
    pub state_names: Vec<String>,
    /// A state component beyond this magnitude counts as divergence.
    pub divergence_bound: f64,
    /// Which ticks' states and inputs the members' trajectories keep: by default every
    /// tick up to [`crate::history::DEFAULT_KEPT_TICKS`], thinned past that so that memory
    /// stays flat however long the run ([`crate::history`]).
    pub history: History,
}

/// What an observer sees at each control tick.
pub struct Tick<'a> {
    /// Control tick index.
    pub step: usize,
    /// Time (s).
    pub time: f64,
    /// The members, after their inputs for this tick were set.
    pub members: &'a [Member],
    /// What the members' trajectories did with this tick's sample; an observer that keeps
    /// series of its own applies the same, so that they stay aligned with the trajectories.
    pub keep: Keep,
}

impl Twin {
    /// The first `N` members' trajectories, in order (an empty trajectory for a member the
    /// twin does not have).
    pub fn into_trajectories<const N: usize>(self) -> [Trajectory; N] {
        let mut members = self.members.into_iter();
        std::array::from_fn(|_| members.next().map(|m| m.trajectory).unwrap_or_default())
    }
    /// A twin of `members` (in order; the first is the one benchmarks time) that keeps
    /// every tick's samples; `state_names` name the state in divergence messages, and any
    /// state component beyond `divergence_bound` in magnitude stops the run.
    pub fn new(members: Vec<Member>, state_names: &[&str], divergence_bound: f64) -> Self {
        Self {
            members,
            state_names: state_names.iter().map(|s| s.to_string()).collect(),
            divergence_bound,
            history: History::default(),
        }
    }

    /// A twin of the physics plant and, with `with_model`, the robot's one model
    /// (`Role::Model("model")`), each under a controller of its own from `controller`.
    pub fn physics_and_model<E>(
        physics: Box<dyn Plant>,
        model: impl FnOnce() -> Result<Box<dyn Plant>, E>,
        controller: impl Fn() -> Result<Box<dyn Controller>, E>,
        with_model: bool,
        state_names: &[&str],
        divergence_bound: f64,
    ) -> Result<Self, E> {
        let mut members = vec![Member::new(Role::Physics, physics, controller()?)];
        if with_model {
            members.push(Member::new(Role::Model("model"), model()?, controller()?));
        }
        Ok(Self::new(members, state_names, divergence_bound))
    }

    /// A twin of the members `member` builds for `roles`, the physics first: all of them
    /// with `models`, the first alone otherwise.
    pub fn of_roles<E>(
        roles: &[Role],
        models: bool,
        member: impl Fn(Role) -> Result<Member, E>,
        state_names: &[&str],
        divergence_bound: f64,
    ) -> Result<Self, E> {
        let roles = if models {
            roles
        } else {
            &roles[..1.min(roles.len())]
        };
        let members = roles.iter().map(|r| member(*r)).collect::<Result<_, _>>()?;
        Ok(Self::new(members, state_names, divergence_bound))
    }

    /// Runs every member over `timing`: at each control tick (every
    /// `timing.physics_steps_per_control()` physics steps) each controller reads its plant's
    /// state, the input is saturated, applied, and the plants step, for `timing.duration`.
    /// `observe` is called at every tick (recording, live metrics); its error stops the
    /// run. A plant whose own step differs from `timing.dt` is refused before the start.
    pub fn run(
        &mut self,
        timing: &Timing,
        saturation: &Saturation,
        mut observe: impl FnMut(&Tick) -> Result<(), String>,
    ) -> Result<TwinTimings, TwinError> {
        use std::time::Instant;
        for m in &self.members {
            let plant_dt = m.plant.step_size();
            // The plants and the timing read the same scenario key: any difference beyond
            // rounding is two sources of the step.
            if (plant_dt - timing.dt).abs() > 1e-12 * timing.dt {
                return Err(TwinError::Timing {
                    plant: m.label.clone(),
                    plant_dt,
                    timing_dt: timing.dt,
                });
            }
        }
        let _scope = simulating();
        let mut timings = TwinTimings::default();
        let physics_steps_per_control = timing.physics_steps_per_control();
        let control_dt = timing.control_dt();
        let ticks = timing.control_ticks();
        let mut thinning = Thinning::new(self.history);
        for step in 0..=ticks {
            let time = step as f64 * control_dt;
            // The first tick is always taken, so an interrupted run holds at least the
            // initial state (an interruption during set-up stops it right after).
            if step > 0 && interrupt_requested() {
                timings.interrupted_at = Some(time);
                break;
            }
            let started = Instant::now();
            let keep = thinning.admit(step, step == ticks);
            for m in self.members.iter_mut() {
                if let Some(message) = m.plant.fault() {
                    return Err(TwinError::Fault {
                        plant: m.label.clone(),
                        step,
                        time,
                        message,
                    });
                }
                let x = m.plant.state();
                if let Some((i, v)) = x
                    .iter()
                    .enumerate()
                    .find(|(_, v)| !v.is_finite() || v.abs() > self.divergence_bound)
                {
                    return Err(TwinError::Diverged {
                        plant: m.label.clone(),
                        step,
                        time,
                        quantity: self
                            .state_names
                            .get(i)
                            .cloned()
                            .unwrap_or_else(|| format!("x[{i}]")),
                        value: *v,
                    });
                }
                let mut u = m.controller.control(time, &x);
                saturation.apply(&mut u);
                m.controller.applied(&u);
                m.plant.set_input(&u);
                keep.apply(&mut m.trajectory.t, time);
                keep.apply(&mut m.trajectory.x, x);
                keep.apply(&mut m.trajectory.u, u);
            }
            let controlled = Instant::now();
            timings.controller += (controlled - started).as_secs_f64();
            observe(&Tick {
                step,
                time,
                members: &self.members,
                keep,
            })
            .map_err(TwinError::Observer)?;
            timings.observer += controlled.elapsed().as_secs_f64();
            if step == ticks {
                break;
            }
            for m in self.members.iter_mut() {
                let t0 = Instant::now();
                for k in 0..physics_steps_per_control {
                    // A control period can be up to 10⁶ steps: a signal is seen within
                    // one block of 4096 (the loop's next tick then stops before recording
                    // the partly stepped state).
                    if k % 4096 == 4095 && interrupt_requested() {
                        break;
                    }
                    m.plant.step();
                }
                let spent = t0.elapsed().as_secs_f64();
                if m.role == Role::Physics {
                    timings.physics += spent;
                    timings.physics_steps += physics_steps_per_control as u64;
                } else {
                    timings.models += spent;
                }
            }
        }
        if thinning.stride() > 1 {
            timings.thinned_to = Some(thinning.stride());
        }
        Ok(timings)
    }
}
