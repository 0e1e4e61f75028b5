//! The particle's input law: a constant force, none, or the PD move to the target (5.5).

use super::experiment::ParticleExperiment;
use super::scenario::ParticleMode;
use nalgebra::{DMatrix, DVector};
use twinlab_control::{ConstantInput, Controller, StateFeedback};

impl ParticleExperiment {
    /// A fresh instance of the scenario's input law.
    pub fn controller(&self) -> Box<dyn Controller> {
        let s = &self.scenario;
        match s.mode {
            ParticleMode::ConstantForce => {
                Box::new(ConstantInput(DVector::from_element(1, s.force)))
            }
            ParticleMode::None => Box::new(ConstantInput(DVector::zeros(1))),
            ParticleMode::Pd => Box::new(StateFeedback {
                k: DMatrix::from_row_slice(1, 2, &[s.kp, s.kd]),
                x_ref: DVector::from_vec(vec![s.target, 0.0]),
                u_ref: DVector::zeros(1),
                label: "PD".into(),
            }),
        }
    }
}
