//! The built-in robots, registered for the lab. This is the one file that names them all;
//! the lab core (`twinlab-lab`) knows none.
//!
//! ```
//! use twinlab_robots::registry::robot;
//!
//! let cartpole = robot("cartpole").unwrap();
//! let mut env = cartpole.make_env(&cartpole.default_scenario(), "physics", "plant").unwrap();
//! env.reset(Some(7), true).unwrap();
//! let start = env.observation().to_vec();
//! let out = env.step(&[0.0]).unwrap();
//! assert!(!out.terminated && !out.truncated);
//! assert_ne!(env.observation(), &start[..], "the pole moved in one control period");
//! assert!(env.step(&[f64::NAN]).is_err(), "a NaN action is refused");
//! ```

use crate::{ballbot, cartpole, particle, quadrotor, vehicle};
use twinlab_lab::{Lab, LabRobot, Registry};

/// The five built-in robots: cart-pole, particle, vehicle, quadrotor, ballbot.
pub fn builtin() -> Registry {
    Registry::new()
        .with(Lab::<cartpole::CartPoleExperiment>::boxed())
        .with(Lab::<particle::ParticleExperiment>::boxed())
        .with(Lab::<vehicle::VehicleExperiment>::boxed())
        .with(Lab::<quadrotor::QuadrotorExperiment>::boxed())
        .with(Lab::<ballbot::BallbotExperiment>::boxed())
}

/// The built-in robot called `name`, or an error listing the known ones.
pub fn robot(name: &str) -> Result<Box<dyn LabRobot>, String> {
    builtin().take(name)
}
