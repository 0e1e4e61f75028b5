//! A discrete PID with filtered derivative, anti-windup and output limits.
//!
//! Continuous form (the thesis's eq. 4.18 in its usual writing):
//! `C(s) = P + I/s + D·N·s/(s + N)`. Discretised at period `dt` with backward Euler for
//! both the integrator and the derivative filter:
//!
//! - integral: `i_k = i_{k−1} + I·dt·e_k`
//! - derivative: `d_k = (d_{k−1} + D·N·(e_k − e_{k−1})) / (1 + N·dt)`
//! - output: `u_k = clamp(P·e_k + i_k + d_k, u_min, u_max)`
//!
//! so that without saturation `C(z) = P + I·dt·z/(z − 1) + D·N·(z − 1)/((1 + N·dt) z − 1)`.
//! Anti-windup is conditional integration: while the output is saturated, the integrator
//! only accepts error that drives the output back out of saturation.

use serde::Serialize;

/// Gains and limits of a [`Pid`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PidGains {
    /// Proportional gain `P`.
    pub kp: f64,
    /// Integral gain `I` (per second).
    pub ki: f64,
    /// Derivative gain `D` (seconds).
    pub kd: f64,
    /// Derivative filter bandwidth `N` (rad/s); `f64::INFINITY` for an unfiltered difference.
    pub n: f64,
    /// Lower output limit.
    pub out_min: f64,
    /// Upper output limit.
    pub out_max: f64,
}

impl PidGains {
    /// Checks that gains are finite, `N > 0` and the limits ordered.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [("kp", self.kp), ("ki", self.ki), ("kd", self.kd)] {
            if !v.is_finite() {
                return Err(format!("PID gain `{name}` = {v} must be finite"));
            }
        }
        if self.n.is_nan() || self.n <= 0.0 {
            return Err(format!(
                "PID derivative filter `n` = {} must be > 0",
                self.n
            ));
        }
        if self.out_min.is_nan() || self.out_max.is_nan() || self.out_min >= self.out_max {
            return Err(format!(
                "PID output limits [{}, {}] must satisfy out_min < out_max",
                self.out_min, self.out_max
            ));
        }
        Ok(())
    }
}

/// The PID's state.
#[derive(Clone, Debug)]
pub struct Pid {
    gains: PidGains,
    dt: f64,
    integral: f64,
    derivative: f64,
    prev_error: Option<f64>,
    saturated: bool,
}

impl Pid {
    /// A PID at period `dt` with zero initial state.
    pub fn new(gains: PidGains, dt: f64) -> Self {
        Self {
            gains,
            dt,
            integral: 0.0,
            derivative: 0.0,
            prev_error: None,
            saturated: false,
        }
    }

    /// The gains.
    pub fn gains(&self) -> &PidGains {
        &self.gains
    }

    /// Whether the last output was clipped.
    pub fn saturated(&self) -> bool {
        self.saturated
    }

    /// The integrator's value.
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// Clears the integrator, the filter and the error memory.
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.derivative = 0.0;
        self.prev_error = None;
        self.saturated = false;
    }

    /// One update with error `e = reference − measurement`; returns the limited output.
    pub fn update(&mut self, e: f64) -> f64 {
        let g = self.gains;
        let de = e - self.prev_error.unwrap_or(e);
        self.prev_error = Some(e);
        self.derivative = if g.n.is_infinite() {
            g.kd * de / self.dt
        } else {
            (self.derivative + g.kd * g.n * de) / (1.0 + g.n * self.dt)
        };
        let candidate_integral = self.integral + g.ki * self.dt * e;
        let unsat = g.kp * e + candidate_integral + self.derivative;
        let out = unsat.clamp(g.out_min, g.out_max);
        self.saturated = out != unsat;
        // Conditional integration: refuse integration that pushes further into the limit.
        let pushes_out =
            (unsat > g.out_max && g.ki * e > 0.0) || (unsat < g.out_min && g.ki * e < 0.0);
        if !pushes_out {
            self.integral = candidate_integral;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn poly_mul(a: &[f64], b: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; a.len() + b.len() - 1];
        for (i, x) in a.iter().enumerate() {
            for (j, y) in b.iter().enumerate() {
                out[i + j] += x * y;
            }
        }
        out
    }

    fn poly_add(a: &[f64], b: &[f64]) -> Vec<f64> {
        let n = a.len().max(b.len());
        (0..n)
            .map(|i| a.get(i).unwrap_or(&0.0) + b.get(i).unwrap_or(&0.0))
            .collect()
    }

    /// Output of the transfer function num(z⁻¹)/den(z⁻¹) (coefficients in powers of z⁻¹)
    /// for an input sequence, by the direct-form difference equation.
    fn filter(num: &[f64], den: &[f64], input: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; input.len()];
        for k in 0..input.len() {
            let mut acc = 0.0;
            for (i, b) in num.iter().enumerate() {
                if k >= i {
                    acc += b * input[k - i];
                }
            }
            for (i, a) in den.iter().enumerate().skip(1) {
                if k >= i {
                    acc -= a * y[k - i];
                }
            }
            y[k] = acc / den[0];
        }
        y
    }

    #[test]
    fn unsaturated_output_matches_the_discrete_transfer_function() {
        // The thesis's wheel-speed gains (eq. 4.18) at 1 kHz.
        let g = PidGains {
            kp: 4.0,
            ki: 0.5,
            kd: 0.02,
            n: 4000.0,
            out_min: -1e9,
            out_max: 1e9,
        };
        let dt = 1e-3;
        // In z⁻¹: P + I·dt/(1 − z⁻¹) + D·N(1 − z⁻¹)/((1 + N dt) − z⁻¹), over a common
        // denominator (1 − z⁻¹)((1 + N dt) − z⁻¹).
        let d1 = [1.0, -1.0];
        let d2 = [1.0 + g.n * dt, -1.0];
        let den = poly_mul(&d1, &d2);
        let num = poly_add(
            &poly_add(&poly_mul(&[g.kp], &den), &poly_mul(&[g.ki * dt], &d2)),
            &poly_mul(&[g.kd * g.n], &poly_mul(&d1, &d1)),
        );
        // A deterministic, rich input: sum of sines plus steps.
        let input: Vec<f64> = (0..500)
            .map(|k| {
                let t = k as f64 * dt;
                (17.0 * t).sin() + 0.3 * (131.0 * t).cos() + if k > 200 { 0.5 } else { 0.0 }
            })
            .collect();
        // The PID's first derivative sample uses e_{-1} = e_0 (no kick); the transfer
        // function assumes e_{-1} = 0. Prepend one zero sample to make both agree.
        let mut padded = vec![0.0];
        padded.extend(&input);
        let expected = filter(&num, &den, &padded);
        let mut pid = Pid::new(g, dt);
        let mut got = vec![pid.update(0.0)];
        got.extend(input.iter().map(|&e| pid.update(e)));
        for (k, (a, b)) in got.iter().zip(&expected).enumerate() {
            assert!(
                (a - b).abs() < 1e-9 * (1.0 + b.abs()),
                "sample {k}: {a} vs {b}"
            );
        }
    }

    #[test]
    fn output_is_limited_and_anti_windup_recovers_fast() {
        let mut with = saturating();
        // Two seconds of a large error saturate the output.
        for _ in 0..200 {
            assert!(with.update(5.0) <= 1.0);
        }
        assert!(with.saturated());
        // Without anti-windup the integrator would hold I·dt·Σe = 10·0.01·5·200 = 100.
        assert!(
            with.integral() <= 1.0 + 1e-12,
            "integral wound up to {}",
            with.integral()
        );
        // When the error reverses the output leaves the upper limit at once.
        let out = with.update(-0.5);
        assert!(out < 1.0, "output {out} stuck at the limit");
    }

    #[test]
    fn invalid_gains_are_rejected() {
        let mut g = PidGains {
            kp: 1.0,
            ki: 0.0,
            kd: 0.0,
            n: 10.0,
            out_min: -1.0,
            out_max: 1.0,
        };
        assert!(g.validate().is_ok());
        g.kp = f64::NAN;
        assert!(g.validate().unwrap_err().contains("kp"));
        g.kp = 1.0;
        g.out_min = 2.0;
        assert!(g.validate().is_err());
    }

    fn gains(n: f64) -> PidGains {
        PidGains {
            kp: 2.0,
            ki: 3.0,
            kd: 0.5,
            n,
            out_min: -100.0,
            out_max: 100.0,
        }
    }

    #[test]
    fn each_invalid_filter_or_limit_is_rejected_on_its_own() {
        let valid = gains(10.0);
        assert!(valid.validate().is_ok());
        for (what, g) in [
            ("n = 0", PidGains { n: 0.0, ..valid }),
            ("n < 0", PidGains { n: -1.0, ..valid }),
            (
                "n = NaN",
                PidGains {
                    n: f64::NAN,
                    ..valid
                },
            ),
            (
                "out_min NaN",
                PidGains {
                    out_min: f64::NAN,
                    ..valid
                },
            ),
            (
                "out_max NaN",
                PidGains {
                    out_max: f64::NAN,
                    ..valid
                },
            ),
            (
                "out_min = out_max",
                PidGains {
                    out_min: 100.0,
                    ..valid
                },
            ),
        ] {
            assert!(g.validate().is_err(), "{what} accepted");
        }
        assert!(
            PidGains {
                n: f64::INFINITY,
                ..valid
            }
            .validate()
            .is_ok(),
            "unfiltered is valid"
        );
    }

    #[test]
    fn an_unfiltered_derivative_is_the_backward_difference() {
        let dt = 0.01;
        let mut pid = Pid::new(gains(f64::INFINITY), dt);
        let errors = [0.0, 0.2, 0.5, 0.4, -0.1];
        let mut integral = 0.0;
        for (k, &e) in errors.iter().enumerate() {
            let previous = if k == 0 { e } else { errors[k - 1] };
            integral += 3.0 * dt * e;
            let expected = 2.0 * e + integral + 0.5 * (e - previous) / dt;
            let got = pid.update(e);
            assert!(
                (got - expected).abs() < 1e-12,
                "sample {k}: {got} vs {expected}"
            );
            assert!(
                (pid.integral() - integral).abs() < 1e-12,
                "integral after {k}"
            );
            assert!(!pid.saturated(), "within the limits at sample {k}");
        }
    }

    #[test]
    fn reset_returns_the_pid_to_a_fresh_one() {
        let dt = 0.01;
        let mut used = Pid::new(gains(50.0), dt);
        for e in [1.0, 3.0, -2.0, 8.0] {
            used.update(e);
        }
        assert!(used.integral() != 0.0);
        used.reset();
        assert_eq!(used.integral(), 0.0);
        let mut fresh = Pid::new(gains(50.0), dt);
        for e in [0.3, -0.7, 0.1] {
            assert_eq!(used.update(e), fresh.update(e), "after reset");
        }
    }

    /// A PI with a large integral gain and ±1 output limits.
    fn saturating() -> Pid {
        Pid::new(
            PidGains {
                kp: 1.0,
                ki: 10.0,
                kd: 0.0,
                n: 100.0,
                out_min: -1.0,
                out_max: 1.0,
            },
            0.01,
        )
    }

    #[test]
    fn while_saturated_the_integrator_accepts_only_error_that_leads_out() {
        for sign in [1.0, -1.0] {
            let mut pid = saturating();
            // Saturate: P e = ±3 alone exceeds the limit, so nothing may be integrated.
            for _ in 0..10 {
                assert_eq!(pid.update(3.0 * sign), sign);
            }
            assert!(pid.saturated());
            assert_eq!(
                pid.integral(),
                0.0,
                "integrated into the limit (sign {sign})"
            );
            // An error of the other sign is integrated at once: I·dt·e = 10·0.01·(∓0.2).
            let out = pid.update(-0.2 * sign);
            assert!(!pid.saturated(), "{out}");
            assert!(
                (pid.integral() + 0.02 * sign).abs() < 1e-15,
                "{}",
                pid.integral()
            );
            // Same-sign error beyond the limit is refused again.
            let before = pid.integral();
            pid.update(5.0 * sign);
            assert!(pid.saturated());
            assert_eq!(pid.integral(), before, "sign {sign}");
        }
    }

    #[test]
    fn a_derivative_kick_past_the_upper_limit_does_not_block_a_negative_error() {
        // The error jumps from −5 to −0.1: the filtered derivative throws the output far
        // above the upper limit although the error is negative. Integrating that negative
        // error leads out of saturation, so conditional integration must accept it.
        let mut pid = Pid::new(
            PidGains {
                kp: 1.0,
                ki: 10.0,
                kd: 1.0,
                n: 100.0,
                out_min: -1.0,
                out_max: 1.0,
            },
            0.01,
        );
        assert_eq!(pid.update(-5.0), -1.0);
        assert_eq!(pid.integral(), 0.0, "refused at the lower limit");
        assert_eq!(pid.update(-0.1), 1.0, "the kick saturates the other way");
        assert!(
            (pid.integral() + 10.0 * 0.01 * 0.1).abs() < 1e-15,
            "{}",
            pid.integral()
        );
    }
}
