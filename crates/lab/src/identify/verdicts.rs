//! The verdict on each fitted key: its interval from the covariance at the optimum (the
//! noise's share and the engine floor's, each with its degrees of freedom), and whether
//! the log identifies it, with the reason when it does not.

use super::covariance::{effective_dof, key_statistics, t_quantile};
use super::floor::AtOptimum;
use super::jacobian::KeyStep;
use super::lm::Ended;
use super::report::Parameter;
use super::settings::Keys;

/// What a key's fit says of it, for [`verdict`].
#[derive(Clone, Copy, Debug)]
pub struct KeyEvidence {
    /// The finite-difference step its Jacobian column took.
    pub step: KeyStep,
    /// Its range-scaled information ([`super::covariance::KeyStatistics::information`]).
    pub information: f64,
    /// The largest key's.
    pub largest: f64,
    /// Its fitted value.
    pub value: f64,
    /// Its bounds.
    pub bounds: [f64; 2],
    /// Half its 95% interval.
    pub half_interval: f64,
}

/// Why a key is not identifiable from the log, or none: its effect does not stand above the
/// engine floor; the log does not excite it (its information below 1e-6 of the largest
/// key's); the fit stops at a bound; or its interval is wider than half its range.
pub fn verdict(e: &KeyEvidence) -> Option<String> {
    let [lo, hi] = e.bounds;
    let width = hi - lo;
    if !e.step.above_floor() {
        return Some(format!(
            "not identifiable from this log: at a step of ±{:.3e}, its effect on the replay ({:.3e}) does not stand above the engine floor ({:.3e}, {})",
            e.step.step, e.step.effect, e.step.floor,
            "a replay's departure from one that starts a thousandth of the noise away"
        ));
    }
    if e.information <= 1e-6 * e.largest.max(1e-300) || e.information == 0.0 {
        return Some(format!(
            "not identifiable from this log: the log does not excite it (its information is {:.1e} of the largest key's)",
            e.information / e.largest.max(1e-300)
        ));
    }
    if let Some((bound, side)) = [(lo, "lower"), (hi, "upper")]
        .into_iter()
        .find(|(b, _)| (e.value - b).abs() <= 1e-6 * width)
    {
        return Some(format!(
            "not identified: the fit stops at its {side} bound {bound}; {}",
            "the log asks for a value outside the key's range, so this plant cannot match it through this key"
        ));
    }
    let half = e.half_interval;
    if half.is_nan() || half > 0.5 * width {
        return Some(format!(
            "not identifiable from this log: its 95% interval, ±{half:.3e}, is wider than half its range {lo}–{hi}"
        ));
    }
    None
}

/// The fitted keys with their verdicts, their correlation, and the range-scaled singular
/// values of their information.
pub struct Fitted {
    /// Each key.
    pub parameters: Vec<Parameter>,
    /// Their correlation matrix.
    pub correlation: Vec<Vec<f64>>,
    /// The singular values, largest first.
    pub singular: Vec<f64>,
}

/// Each key's interval and verdict at the optimum `values` of a fit that `ended` so, whose
/// statistics pass is `at`, residual variance `s2` and degrees of freedom `dof`: the noise's
/// share of the covariance `s² (JᵀJ)⁻¹` (the start states eliminated) and the engine
/// floor's, the t quantile of their Welch–Satterthwaite degrees of freedom. A fit that did
/// not converge identifies no key. None when the normal equations cannot be inverted.
pub fn parameters(
    keys: &Keys,
    first_guess: &[Option<f64>],
    values: &[f64],
    at: &AtOptimum,
    s2: f64,
    dof: usize,
    ended: Ended,
) -> Option<Fitted> {
    let key_block = at.normal.key_covariance_per_unit_variance();
    let floor = &at.floor_covariance;
    let stats = key_statistics(&key_block, s2, Some(floor), &keys.widths())?;
    let largest = stats.information.iter().copied().fold(0.0, f64::max);
    let parameters: Vec<Parameter> = (0..keys.len())
        .map(|c| {
            let se = stats.covariance[(c, c)].max(0.0).sqrt();
            let shares = [
                (s2 * key_block[(c, c)], dof as f64),
                (floor[(c, c)], at.floor.replays as f64),
            ];
            let half = t_quantile(0.975, effective_dof(&shares)) * se;
            let reason = if !ended.converged() {
                Some(format!(
                    "not identified: the fit {}, so its values are not an optimum",
                    ended.describe_briefly()
                ))
            } else {
                verdict(&KeyEvidence {
                    step: at.steps[c],
                    information: stats.information[c],
                    largest,
                    value: values[c],
                    bounds: keys.bounds[c],
                    half_interval: half,
                })
            };
            Parameter {
                key: keys.names[c].clone(),
                unit: keys.units[c].clone(),
                nominal: keys.nominal[c],
                first_guess: first_guess[c],
                fitted: values[c],
                std_error: se,
                interval: [values[c] - half, values[c] + half],
                bounds: keys.bounds[c],
                identifiable: reason.is_none(),
                reason,
            }
        })
        .collect();
    let parameters = with_partners(parameters, &stats.correlation);
    Some(Fitted {
        parameters,
        correlation: stats.correlation,
        singular: stats.singular,
    })
}

/// The correlation above which two keys are reported as telling only their combination.
const PARTNERS: f64 = 0.999;

/// The verdicts of keys too uncertain to identify, each with the key it moves with where
/// their correlation is beyond [`PARTNERS`]: the log fixes a combination of the two, not
/// each (a ballbot's body mass and centre-of-mass height, which a pivot model sees only
/// through one length).
fn with_partners(mut parameters: Vec<Parameter>, correlation: &[Vec<f64>]) -> Vec<Parameter> {
    let names: Vec<String> = parameters.iter().map(|p| p.key.clone()).collect();
    for (c, p) in parameters.iter_mut().enumerate() {
        let Some(reason) = &mut p.reason else {
            continue;
        };
        if !reason.contains("wider than half its range") {
            continue;
        }
        let partner = (0..names.len())
            .filter(|o| *o != c)
            .map(|o| (o, correlation[c][o]))
            .filter(|(_, r)| r.abs() > PARTNERS)
            .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()));
        if let Some((o, r)) = partner {
            reason.push_str(&format!(
                "; it moves with `{}` (correlation {r:.3}): the log fixes a combination of the two, not each",
                names[o]
            ));
        }
    }
    parameters
}

#[cfg(test)]
mod tests {
    use super::super::lm::cost_of;
    use super::super::optimizer::{search, Plan};
    use super::super::segments::segments;
    use super::super::settings::Keys;
    use super::super::test_robot::{log_of, problem, SAMPLES};
    use super::*;
    use crate::fit_key::ReplayStart;

    /// Coverage when the noise is twice what the residuals' weights assume (1 mm of weight,
    /// 2 mm of noise: s² near 4). The covariance is `s² (JᵀJ)⁻¹`, so the intervals widen with
    /// s² and still hold the truth in at least 34 of 40 seeds (for a correct method
    /// P(X ≤ 33) = 4.8%); intervals that left s² out would be half as wide and hold it in
    /// about two thirds.
    #[test]
    fn intervals_widen_with_the_residual_variance_when_the_noise_is_twice_the_weights() {
        let keys = Keys {
            names: vec!["mass".into()],
            bounds: vec![[0.1, 10.0]],
            units: vec!["kg".into()],
            nominal: vec![1.0],
        };
        let train = segments(0..SAMPLES, 50);
        let mut covered = 0;
        let mut variances = Vec::new();
        for seed in 1..=40 {
            let p = problem(log_of(2.0, 2e-3, seed), 1);
            let dof = p.block_rows(&train).iter().sum::<usize>() - 1 - 2 * train.len();
            let plan = Plan {
                train: &train,
                bounds: &keys.bounds,
                start: ReplayStart::AnyLoggedState,
                seg_len: 50,
                n_train: SAMPLES,
                dof,
                max_iterations: 50,
            };
            let mut start = vec![1.0];
            start.extend(p.start_states(&train));
            let found = search(&p, &plan, &start, &mut |_| {}).unwrap();
            let r = p.residuals(&found.values, &train).unwrap();
            let s2 = cost_of(&r) / dof as f64;
            let at = p
                .at_optimum(&found.values, &train, &keys.bounds, &r)
                .unwrap();
            let fitted = parameters(&keys, &[None], &found.values, &at, s2, dof, found.ended);
            let mass = &fitted.unwrap().parameters[0];
            variances.push(s2);
            covered += usize::from(mass.interval[0] <= 2.0 && 2.0 <= mass.interval[1]);
        }
        let mean = variances.iter().sum::<f64>() / variances.len() as f64;
        assert!(
            (3.0..5.0).contains(&mean),
            "s² {mean}: the weights are half the noise"
        );
        assert!(covered >= 34, "{covered} of 40");
    }

    #[test]
    fn each_verdict_names_its_reason() {
        let step = KeyStep {
            step: 1e-3,
            effect: 1.0,
            floor: 0.0,
        };
        let good = KeyEvidence {
            step,
            information: 1.0,
            largest: 1.0,
            value: 1.0,
            bounds: [0.0, 4.0],
            half_interval: 0.1,
        };
        assert_eq!(verdict(&good), None);
        let floored = KeyEvidence {
            step: KeyStep { floor: 0.2, ..step },
            ..good
        };
        assert!(verdict(&floored).unwrap().contains("engine floor"));
        let dark = KeyEvidence {
            information: 1e-7,
            ..good
        };
        assert!(verdict(&dark).unwrap().contains("does not excite it"));
        let bound = KeyEvidence { value: 4.0, ..good };
        assert!(verdict(&bound).unwrap().contains("upper bound 4"));
        let wide = KeyEvidence {
            half_interval: 2.5,
            ..good
        };
        assert!(verdict(&wide)
            .unwrap()
            .contains("wider than half its range 0–4"));
    }
}
