//! The quadrotor for MuJoCo: what `twinlab export mjcf quadrotor` adds to the URDF, and the
//! stage a second engine runs.

use super::experiment::QuadrotorExperiment;
use twinlab_lab::engine::EngineStage;
use twinlab_lab::prelude::{Export, RobotResult};
use twinlab_sim::mjcf::{MjcfActuator, MjcfOptions, MjcfSite};
use twinlab_sim::UrdfModel;

impl Export for QuadrotorExperiment {
    fn physics_urdf(&self) -> &UrdfModel {
        &self.physics_urdf
    }
    /// What the MJCF export adds to the URDF: a free root, and at each rotor a site with
    /// its thrust along the rotor axis and its drag torque `±g f`, within the rotor thrust
    /// limits. MuJoCo's gear `g` is one constant where twinlab's physics applies the curve
    /// τ(f) = κ(f) f; the export takes its slope dτ/df at the hover thrust `m g / 4`,
    /// since at hover the four torques cancel and a yaw torque is made of thrust
    /// differences. (`bench/peers/yaw_gear.py` replays the cascade's commands in MuJoCo:
    /// the slope follows twinlab's yaw rate about 30 times closer than κ at hover does.)
    fn mjcf_options(&self) -> RobotResult<MjcfOptions> {
        let kappa = self.yaw_gear();
        let sites = (1..=4)
            .map(|i| MjcfSite {
                name: format!("thrust_{i}"),
                link: format!("rotor_{i}"),
                pos: [0.0; 3],
            })
            .collect();
        let actuators = super::plants::SPIN
            .iter()
            .enumerate()
            .map(|(i, spin)| MjcfActuator::SiteForce {
                site: format!("thrust_{}", i + 1),
                gear: [0.0, 0.0, 1.0, 0.0, 0.0, spin * kappa],
                range: self.config.rotor.thrust_limits,
            })
            .collect();
        Ok(MjcfOptions {
            gravity: [0.0, 0.0, -self.scenario.gravity],
            floating_root: true,
            sites,
            actuators,
            ..Default::default()
        })
    }
    /// The rotors' drive, rotor drag and the yaw torque beyond the export's gear
    /// ([`super::engine`]).
    fn engine_stage(&self) -> RobotResult<Box<dyn EngineStage>> {
        Ok(Box::new(super::engine::QuadrotorStage::new(self)?))
    }
}
