//! The built-in robots, registered for the lab. This is the one file that names them all;
//! the lab's interface ([`crate::lab`]) and the generic [`crate::robot::Lab`] know none.

use crate::lab::Registry;
use crate::robot::Lab;

/// The five built-in robots: cart-pole, particle, vehicle, quadrotor, ballbot.
pub fn builtin() -> Registry {
    Registry::new()
        .with(Box::new(Lab(crate::cartpole::lab::CartPole)))
        .with(Box::new(Lab(crate::particle::lab::Particle)))
        .with(Box::new(Lab(crate::vehicle::lab::Vehicle)))
        .with(Box::new(Lab(crate::quadrotor::lab::Quadrotor)))
        .with(Box::new(Lab(crate::ballbot::lab::Ballbot)))
}

/// The built-in robot called `name`, or an error listing the known ones.
pub fn robot(name: &str) -> Result<Box<dyn crate::lab::LabRobot>, String> {
    builtin().take(name)
}
