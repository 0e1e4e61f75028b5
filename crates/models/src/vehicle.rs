//! The kinematic vehicle of the course notes §5.3 (eq. 5.9): a bicycle model of the rear-axle
//! centre `(px, py)` and heading `θ`, input `u = (v, φ)` (speed, front steering angle):
//! `ṗx = v cos θ`, `ṗy = v sin θ`, `θ̇ = (v / L) tan φ`. No lateral slip: the wheels roll
//! exactly where they point.

use crate::dynamics::{Dynamics, ModelError, Scalar};

/// The kinematic bicycle with its input limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KinematicBicycle {
    /// Wheelbase L (m).
    pub wheelbase: f64,
    /// Largest steering angle |φ| (rad).
    pub max_steer: f64,
}

impl KinematicBicycle {
    /// A bicycle with a positive wheelbase and 0 < φmax < π/2.
    pub fn new(wheelbase: f64, max_steer: f64) -> Result<Self, ModelError> {
        if !(wheelbase.is_finite() && wheelbase > 0.0) {
            return Err(ModelError::Parameter {
                name: "wheelbase",
                value: wheelbase,
                expected: "a finite number > 0",
            });
        }
        if !(max_steer > 0.0 && max_steer < std::f64::consts::FRAC_PI_2) {
            return Err(ModelError::Parameter {
                name: "max_steer",
                value: max_steer,
                expected: "0 < max_steer < pi/2",
            });
        }
        Ok(Self {
            wheelbase,
            max_steer,
        })
    }

    /// Minimum turning radius `L / tan φmax` (the seed prints its inverse).
    pub fn min_turning_radius(&self) -> f64 {
        self.wheelbase / self.max_steer.tan()
    }

    /// Path curvature `tan φ / L` for steering angle φ.
    pub fn curvature(&self, steer: f64) -> f64 {
        steer.tan() / self.wheelbase
    }
}

impl Dynamics for KinematicBicycle {
    fn state_dim(&self) -> usize {
        3
    }
    fn input_dim(&self) -> usize {
        2
    }
    fn eval<T: Scalar>(&self, x: &[T], u: &[T], dx: &mut [T]) {
        let (theta, v, phi) = (x[2], u[0], u[1]);
        dx[0] = v * theta.cos();
        dx[1] = v * theta.sin();
        dx[2] = v * phi.tan() / self.wheelbase;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::rk4_step;
    use nalgebra::DVector;

    #[test]
    fn constant_inputs_drive_a_circle_of_radius_l_over_tan_phi() {
        let m = KinematicBicycle::new(0.4, 0.6).unwrap();
        let (v, phi) = (2.0, 0.3);
        let r = 1.0 / m.curvature(phi);
        let mut x = DVector::zeros(3);
        let u = DVector::from_vec(vec![v, phi]);
        // One full lap: T = 2πR / v.
        let steps = 20_000;
        let dt = 2.0 * std::f64::consts::PI * r / v / steps as f64;
        for _ in 0..steps {
            x = rk4_step(&m, &x, &u, dt).unwrap();
        }
        assert!(
            x[0].abs() < 1e-9 && x[1].abs() < 1e-9,
            "back at the start: {x}"
        );
        assert!((x[2] - 2.0 * std::f64::consts::PI).abs() < 1e-9);
        assert!((m.min_turning_radius() - 0.4 / 0.6f64.tan()).abs() < 1e-15);
    }
}
