//! Thrust mixing (the RPG document §4.2.3, eqs. 1, 2, 64) and saturation with input priorities
//! (§4.2.4, Algorithm 1).
//!
//! Rotor layout in the `x` configuration: by eq. 1, with
//! `s = √2/2 · l`, rotor 1 sits at `(+s, +s)`, 2 at `(+s, −s)`, 3 at `(−s, −s)`, 4 at
//! `(−s, +s)` in body x–y; rotors 1 and 3 give positive yaw torque `+κ f`, 2 and 4 negative.

use super::rotor::RotorModel;
use nalgebra::{Matrix3, Matrix4, Vector3, Vector4};
use serde::Serialize;

/// What the mixer needs to know about the vehicle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MixerConfig {
    /// Vehicle mass (kg).
    pub mass: f64,
    /// Arm length l (m): rotor centre to body centre.
    pub arm: f64,
    /// The rotor model (κ(f) and thrust limits).
    pub rotor: RotorModel,
    /// Rotor thrust limits `[f_min, f_max]` (N).
    pub thrust_limits: [f64; 2],
    /// Assured yaw torque |η_z| (N·m) kept under saturation when possible; 0 for none.
    pub assured_yaw_torque: f64,
    /// Iterations of the κ(f) fixed point (eq. 64 starts it).
    pub iterations: usize,
}

/// The result of one mixing: rotor thrusts and what they actually achieve.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MixerOutput {
    /// Rotor thrusts `f_1…f_4` (N), within the limits.
    pub thrusts: [f64; 4],
    /// Body torques they produce (N·m).
    pub torque: [f64; 3],
    /// Mass-normalised collective thrust they produce (m/s²).
    pub collective: f64,
    /// The desired yaw torque had to be given up (Algorithm 1, first stage).
    pub yaw_saturated: bool,
    /// The collective thrust had to be shifted (second stage).
    pub thrust_saturated: bool,
    /// Rotor thrusts had to be clipped (last stage): no desired input is met exactly.
    pub clipped: bool,
}

impl MixerConfig {
    fn s(&self) -> f64 {
        std::f64::consts::FRAC_1_SQRT_2 * self.arm
    }

    /// The allocation matrix of eqs. 1–2 for coefficients κ: `[η; m c] = M f`.
    pub fn allocation(&self, kappa: &[f64; 4]) -> Matrix4<f64> {
        let s = self.s();
        Matrix4::new(
            s, -s, -s, s, //
            -s, -s, s, s, //
            kappa[0], -kappa[1], kappa[2], -kappa[3], //
            1.0, 1.0, 1.0, 1.0,
        )
    }

    /// Torques and collective thrust produced by rotor thrusts `f` (eqs. 1–2, κ(f_i)).
    pub fn forward(&self, f: &[f64; 4]) -> ([f64; 3], f64) {
        let kappa = f.map(|fi| self.rotor.kappa(fi));
        let out = self.allocation(&kappa) * Vector4::from(*f);
        ([out[0], out[1], out[2]], out[3] / self.mass)
    }

    fn solve(&self, kappa: &[f64; 4], torque: &[f64; 3], collective: f64) -> [f64; 4] {
        let rhs = Vector4::new(torque[0], torque[1], torque[2], self.mass * collective);
        let f = self
            .allocation(kappa)
            .lu()
            .solve(&rhs)
            .unwrap_or_else(|| Vector4::repeat(self.mass * collective / 4.0));
        [f[0], f[1], f[2], f[3]]
    }

    /// The iterative mixer (§4.2.3): equal thrusts `m c / 4` (eq. 64) seed κ_i, then
    /// alternate κ_i = κ(f_i) and solving eqs. 1–2 for f_i. Returns thrusts and the κ used.
    pub fn iterate(&self, torque: &[f64; 3], collective: f64) -> ([f64; 4], [f64; 4]) {
        let mut f = [self.mass * collective / 4.0; 4];
        let mut kappa = f.map(|fi| self.rotor.kappa(fi));
        for _ in 0..self.iterations.max(1) {
            kappa = f.map(|fi| self.rotor.kappa(fi.max(0.0)));
            f = self.solve(&kappa, torque, collective);
        }
        (f, kappa)
    }

    fn violation(&self, f: f64) -> f64 {
        let [lo, hi] = self.thrust_limits;
        if f > hi {
            f - hi
        } else if f < lo {
            lo - f
        } else {
            0.0
        }
    }

    fn most_violating(&self, f: &[f64; 4]) -> Option<usize> {
        (0..4)
            .filter(|&i| self.violation(f[i]) > 1e-12)
            .max_by(|&a, &b| self.violation(f[a]).total_cmp(&self.violation(f[b])))
    }

    fn limit_of(&self, f: f64) -> f64 {
        f.clamp(self.thrust_limits[0], self.thrust_limits[1])
    }

    /// Rotor thrusts for desired torques and collective thrust with Algorithm 1: roll and
    /// pitch torques first, collective thrust second, yaw torque last (but at least the
    /// assured yaw torque when that is feasible), then clipping.
    pub fn mix(&self, torque: &[f64; 3], collective: f64) -> MixerOutput {
        let (mut f, kappa) = self.iterate(torque, collective);
        let saturated = |f: &[f64; 4]| self.most_violating(f).is_some();
        let mut yaw_saturated = false;
        let mut thrust_saturated = false;
        // Yaw-torque saturation.
        if saturated(&f) && torque[2].abs() > self.assured_yaw_torque {
            yaw_saturated = true;
            let j = self.most_violating(&f).unwrap_or(0);
            let fj = self.limit_of(f[j]);
            // Rows ηx, ηy, m c with f_j fixed: three equations in the other three thrusts.
            let a = self.allocation(&kappa);
            let others: Vec<usize> = (0..4).filter(|&i| i != j).collect();
            let rows = [0usize, 1, 3];
            let targets = [torque[0], torque[1], self.mass * collective];
            let m = Matrix3::from_fn(|r, c| a[(rows[r], others[c])]);
            let rhs = Vector3::from_fn(|r, _| targets[r] - a[(rows[r], j)] * fj);
            if let Some(x) = m.lu().solve(&rhs) {
                let mut g = f;
                g[j] = fj;
                for (c, &i) in others.iter().enumerate() {
                    g[i] = x[c];
                }
                let eta_z: f64 = (0..4).map(|i| a[(2, i)] * g[i]).sum();
                f = g;
                let sign = torque[2].signum();
                if sign * eta_z < self.assured_yaw_torque {
                    f = self.solve(
                        &kappa,
                        &[torque[0], torque[1], sign * self.assured_yaw_torque],
                        collective,
                    );
                }
            }
        }
        // Collective-thrust saturation.
        if saturated(&f) {
            let [lo, hi] = self.thrust_limits;
            let upper = f.iter().any(|&x| x > hi + 1e-12);
            let lower = f.iter().any(|&x| x < lo - 1e-12);
            if !(upper && lower) {
                if let Some(j) = self.most_violating(&f) {
                    thrust_saturated = true;
                    let shift = self.limit_of(f[j]) - f[j];
                    f = f.map(|x| x + shift);
                }
            }
        }
        // Thrust clipping.
        let clipped = saturated(&f);
        let f = f.map(|x| self.limit_of(x));
        let (achieved, c) = self.forward(&f);
        MixerOutput {
            thrusts: f,
            torque: achieved,
            collective: c,
            yaw_saturated,
            thrust_saturated,
            clipped,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The rpg_quadrotor_control defaults: 0.73 kg, arm 0.17 m, κ ≈ 0.016; a rotor model
    /// with a slightly thrust-dependent κ, and limits 0.1–8 N.
    fn config(assured: f64) -> MixerConfig {
        MixerConfig {
            mass: 0.73,
            arm: 0.17,
            rotor: RotorModel {
                thrust: [7.0, 1.2, -0.2],
                torque: [0.115, 0.019, -0.0032],
            },
            thrust_limits: [0.1, 8.0],
            assured_yaw_torque: assured,
            iterations: 8,
        }
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * (1.0 + b.abs())
    }

    #[test]
    fn unsaturated_inputs_are_met_exactly_with_thrust_dependent_kappa() {
        let m = config(0.0);
        let (torque, c) = ([0.05, -0.03, 0.02], 9.81);
        let out = m.mix(&torque, c);
        assert!(!out.yaw_saturated && !out.thrust_saturated && !out.clipped);
        // The κ fixed point converged: the forward model with κ(f_i) reproduces the inputs.
        for (k, (got, asked)) in out.torque.iter().zip(torque).enumerate() {
            assert!(close(*got, asked, 1e-9), "η{k}: {got} vs {asked}");
        }
        assert!(close(out.collective, c, 1e-12));
        // A constant-κ mixer would miss the yaw torque: κ varies with thrust here.
        let kappa_hover = m.rotor.kappa(m.mass * c / 4.0);
        let naive = m.solve(&[kappa_hover; 4], &torque, c);
        let (naive_eta, _) = m.forward(&naive);
        assert!(
            (naive_eta[2] - torque[2]).abs() > 1e-6,
            "κ(f) must matter for this test to mean anything"
        );
    }

    #[test]
    fn under_saturation_yaw_is_given_up_first() {
        let m = config(0.0);
        // Hover thrust with a yaw torque far beyond what the rotors can give.
        let (torque, c) = ([0.02, 0.01, 0.5], 12.0);
        let out = m.mix(&torque, c);
        assert!(
            out.yaw_saturated && !out.thrust_saturated && !out.clipped,
            "{out:?}"
        );
        assert!(
            close(out.torque[0], torque[0], 1e-9) && close(out.torque[1], torque[1], 1e-9),
            "roll/pitch met: {out:?}"
        );
        assert!(close(out.collective, c, 1e-9), "collective met: {out:?}");
        assert!(
            out.torque[2] > 0.0 && out.torque[2] < torque[2],
            "yaw reduced but kept in sign"
        );
        assert!(out
            .thrusts
            .iter()
            .all(|&f| (0.1 - 1e-9..=8.0 + 1e-9).contains(&f)));
    }

    #[test]
    fn then_collective_thrust_is_shifted_keeping_roll_and_pitch() {
        let m = config(0.0);
        // Near-maximum collective thrust plus a roll torque: one rotor pair would exceed f_max
        // even with zero yaw torque.
        let (torque, c) = ([0.6, 0.0, 0.05], 41.0);
        let out = m.mix(&torque, c);
        assert!(out.thrust_saturated && !out.clipped, "{out:?}");
        assert!(
            close(out.torque[0], torque[0], 1e-6) && out.torque[1].abs() < 1e-6,
            "roll/pitch met: {out:?}"
        );
        assert!(out.collective < c, "collective given up: {out:?}");
        assert!(
            out.thrusts.iter().any(|&f| (f - 8.0).abs() < 1e-9),
            "one rotor at f_max"
        );
    }

    #[test]
    fn infeasible_roll_is_clipped_and_flagged() {
        let m = config(0.0);
        // A roll torque no thrust shift can produce: s·(f_max − f_min)·2 ≈ 1.9 N·m is the most.
        let out = m.mix(&[5.0, 0.0, 0.0], 9.81);
        // Rotors 1 and 4 above f_max, 2 and 3 below f_min: no shift of the collective can
        // help, so that stage is skipped and the thrusts are clipped.
        assert!(out.clipped && !out.thrust_saturated, "{out:?}");
        assert!(out.thrusts.iter().all(|&f| (0.1..=8.0).contains(&f)));
    }

    #[test]
    fn assured_yaw_torque_is_kept_when_stage_one_would_drop_it() {
        // Low collective thrust (m c = 1.46 N) with a roll torque: a rotor hits f_min, and
        // stage one alone keeps only 0.0037 N·m of the 0.1 N·m yaw asked for. With 0.02 N·m
        // assured, the branch re-solves for exactly that yaw and the collective stage then
        // lifts the thrust to keep every rotor above f_min.
        let assured = 0.02;
        let (torque, c) = ([0.1, 0.0, 0.1], 2.0);
        let free = config(0.0).mix(&torque, c);
        assert!(
            free.yaw_saturated && free.torque[2] < 0.25 * assured,
            "{free:?}"
        );
        let out = config(assured).mix(&torque, c);
        assert!(out.yaw_saturated && !out.clipped, "{out:?}");
        // κ is taken at the stage-one thrusts, the achieved torque at the final ones: over
        // these thrusts (0.1–1.2 N) κ(f) moves the yaw by 0.12%; 1% is the bound.
        assert!(
            (out.torque[2] - assured).abs() < 0.01 * assured,
            "assured yaw kept: {out:?}"
        );
        assert!(close(out.torque[0], torque[0], 1e-9) && out.torque[1].abs() < 1e-9);
        assert!(
            out.thrust_saturated && out.collective > c,
            "collective lifted: {out:?}"
        );
        assert!(out
            .thrusts
            .iter()
            .all(|&f| (0.1 - 1e-9..=8.0 + 1e-9).contains(&f)));
    }

    /// Torques and collective thrust of rotor thrusts, from the X layout written out:
    /// rotor i at body (x_i, y_i) pushes along +z_B, so its torque is (y_i f_i, −x_i f_i),
    /// and its drag torque is +κ(f_i) f_i for the rotors spinning clockwise seen from above
    /// (1 and 3) and −κ(f_i) f_i for the others (2 and 4).
    fn forward_by_hand(m: &MixerConfig, f: &[f64; 4]) -> ([f64; 3], f64) {
        let s = m.arm / 2f64.sqrt();
        let position = [(s, s), (s, -s), (-s, -s), (-s, s)];
        let spin = [1.0, -1.0, 1.0, -1.0];
        let mut eta = [0.0; 3];
        for i in 0..4 {
            let (x, y) = position[i];
            eta[0] += y * f[i];
            eta[1] -= x * f[i];
            eta[2] += spin[i] * m.rotor.kappa(f[i]) * f[i];
        }
        (eta, f.iter().sum::<f64>() / m.mass)
    }

    #[test]
    fn mixed_thrusts_produce_the_asked_torques_on_the_x_layout_written_out() {
        let m = config(0.0);
        for (torque, c) in [
            ([0.05, -0.03, 0.02], 9.81),
            ([-0.08, 0.02, -0.015], 11.0),
            ([0.0, 0.0, 0.03], 9.81),
            ([0.0, 0.1, 0.0], 8.0),
        ] {
            let out = m.mix(&torque, c);
            assert!(!out.yaw_saturated && !out.clipped, "{out:?}");
            let (eta, collective) = forward_by_hand(&m, &out.thrusts);
            for (k, (by_hand, asked)) in eta.iter().zip(torque).enumerate() {
                assert!(
                    (by_hand - asked).abs() < 1e-9,
                    "η{k} by hand {by_hand} vs asked {asked}"
                );
            }
            assert!((collective - c).abs() < 1e-9);
        }
    }

    #[test]
    fn a_single_iteration_solves_with_kappa_at_the_equal_hover_thrusts() {
        // §4.2.3: the iteration is seeded with f_i = m c / 4 (eq. 64); one iteration is one
        // solve of eqs. 1–2 with κ_i = κ(m c / 4).
        let m = MixerConfig {
            iterations: 1,
            ..config(0.0)
        };
        let (torque, c) = ([0.05, -0.03, 0.02], 9.81);
        let (f, kappa) = m.iterate(&torque, c);
        let seed = m.rotor.kappa(m.mass * c / 4.0);
        assert!(kappa.iter().all(|k| (k - seed).abs() < 1e-15), "{kappa:?}");
        let a = m.allocation(&[seed; 4]);
        let achieved = a * Vector4::from(f);
        let wanted = Vector4::new(torque[0], torque[1], torque[2], m.mass * c);
        assert!((achieved - wanted).norm() < 1e-12, "{achieved}");
    }

    #[test]
    fn a_degenerate_allocation_falls_back_to_equal_thrusts() {
        // κ ≡ 0 leaves the yaw row empty: the allocation is singular and the mixer shares
        // the collective thrust equally instead of returning NaN.
        let m = MixerConfig {
            rotor: RotorModel {
                thrust: [7.0, 1.2, -0.2],
                torque: [0.0; 3],
            },
            ..config(0.0)
        };
        let out = m.mix(&[0.05, 0.0, 0.0], 9.81);
        let equal = m.mass * 9.81 / 4.0;
        assert!(
            out.thrusts.iter().all(|f| (f - equal).abs() < 1e-12),
            "{out:?}"
        );
    }

    #[test]
    fn the_most_violating_rotor_is_measured_in_newtons_beyond_its_limit() {
        // Limits 0.1–8 N: 8.5 N is 0.5 N over, −0.7 N is 0.8 N under, so rotor 3 is the
        // worst; rotors within the limits do not count.
        let m = config(0.0);
        assert!((m.violation(8.5) - 0.5).abs() < 1e-12);
        assert!((m.violation(-0.7) - 0.8).abs() < 1e-12);
        assert_eq!(m.violation(4.0), 0.0);
        assert_eq!(m.most_violating(&[8.5, 2.0, -0.7, 3.0]), Some(2));
        assert_eq!(m.most_violating(&[8.9, 2.0, -0.7, 3.0]), Some(0));
        assert_eq!(m.most_violating(&[0.1, 2.0, 8.0, 3.0]), None);
    }
}
