//! The cart-pole run's summary: each plant's figures of merit, the model-vs-physics gaps,
//! the parameters and the LQR design, as JSON and as Markdown.

use super::experiment::{CartPoleExperiment, STATE_NAMES};
use super::scenario::{CartPoleScenario, ControllerKind};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use twinlab_control::LqrKind;
use twinlab_lab::metrics::{max_abs_difference, peak_abs, rms_difference, settling_time};
use twinlab_lab::outputs::rows;
use twinlab_lab::Trajectory;

/// Figures of merit of one plant's run.
#[derive(Clone, Debug, Serialize)]
pub struct PlantMetrics {
    /// Largest |F| applied (N).
    pub peak_force: f64,
    /// Fraction of control ticks at the force limit.
    pub saturated_fraction: f64,
    /// Time after which |θ| ≤ 0.01 rad and |p| ≤ 0.01 m for the rest of the run (s);
    /// `null` if never.
    pub settling_time: Option<f64>,
    /// Final state `[p, θ, ṗ, θ̇]`.
    pub final_state: Vec<f64>,
    /// Largest |θ| (rad).
    pub peak_angle: f64,
}

/// The machine-readable summary written next to the recording.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// Always `cartpole`.
    pub robot: &'static str,
    /// The scenario that made it.
    pub scenario: CartPoleScenario,
    /// Model parameters read from the URDF.
    pub parameters: ParamsJson,
    /// Upright linearisation `A` (rows).
    pub a: Vec<Vec<f64>>,
    /// Upright linearisation `B` (rows).
    pub b: Vec<Vec<f64>>,
    /// The controller that ran.
    pub controller: ControllerKind,
    /// LQR weights and gain (present when the controller is LQR).
    pub lqr: Option<LqrJson>,
    /// Metrics of the physics plant.
    pub physics: PlantMetrics,
    /// Metrics of the analytic nonlinear model under the same controller.
    pub model: PlantMetrics,
    /// RMS over the run of model − physics, per state component.
    pub rms_model_vs_physics: Vec<f64>,
    /// Largest |model − physics| over the run, per state component.
    pub max_model_vs_physics: Vec<f64>,
    /// Names of the state components.
    pub state_names: Vec<&'static str>,
}

/// Parameters as JSON.
#[derive(Clone, Debug, Serialize)]
pub struct ParamsJson {
    /// Cart mass (kg).
    pub cart_mass: f64,
    /// Pole mass (kg).
    pub pole_mass: f64,
    /// Hinge to pole COM (m).
    pub pivot_to_com: f64,
    /// Pole inertia about its COM around the hinge axis (kg·m²).
    pub pole_inertia: f64,
    /// Gravity (m/s²).
    pub gravity: f64,
}

/// An LQR design as JSON.
#[derive(Clone, Debug, Serialize)]
pub struct LqrJson {
    /// Continuous or discrete (with period).
    pub kind: LqrKind,
    /// Q (rows).
    pub q: Vec<Vec<f64>>,
    /// R (rows).
    pub r: Vec<Vec<f64>>,
    /// K (rows), `u = −K x`.
    pub k: Vec<Vec<f64>>,
    /// Riccati solution P (rows).
    pub p: Vec<Vec<f64>>,
    /// Closed-loop eigenvalues `[re, im]` (z-plane for discrete designs).
    pub closed_loop_eigenvalues: Vec<[f64; 2]>,
    /// The closed-loop eigenvalues mapped to the s-plane, `ln(z) / T` for a discrete design
    /// (the poles of the sampled loop, as continuous-time rates); equal to the eigenvalues
    /// for a continuous one.
    pub equivalent_continuous_poles: Vec<[f64; 2]>,
    /// `eig(A − B K)` of the continuous model with this gain applied continuously (for a
    /// discrete design this differs from the sampled loop's poles by the hold's effect).
    pub continuous_feedback_poles: Vec<[f64; 2]>,
}

fn complex_pairs(v: &[nalgebra::Complex<f64>]) -> Vec<[f64; 2]> {
    v.iter().map(|c| [c.re, c.im]).collect()
}

fn plant_metrics(exp: &CartPoleExperiment, t: &Trajectory) -> PlantMetrics {
    let force = t.input(0);
    let limit = exp.scenario.force_limit;
    let saturated = force
        .iter()
        .filter(|f| f.abs() >= limit * (1.0 - 1e-12))
        .count();
    PlantMetrics {
        peak_force: peak_abs(&force),
        saturated_fraction: saturated as f64 / force.len().max(1) as f64,
        settling_time: settling_time(&t.t, &[(&t.component(1), 0.01), (&t.component(0), 0.01)]),
        final_state: t
            .x
            .last()
            .map(|x| x.iter().copied().collect())
            .unwrap_or_default(),
        peak_angle: peak_abs(&t.component(1)),
    }
}

/// The summary of a finished run.
pub fn summarise(exp: &CartPoleExperiment, physics: &Trajectory, model: &Trajectory) -> Summary {
    let lqr = (exp.scenario.controller == ControllerKind::Lqr).then(|| LqrJson {
        kind: exp.lqr.kind,
        q: rows(&DMatrix::from_diagonal(&DVector::from_row_slice(
            &exp.scenario.lqr.q,
        ))),
        r: vec![vec![exp.scenario.lqr.r]],
        k: rows(&exp.lqr.k),
        p: rows(&exp.lqr.p),
        closed_loop_eigenvalues: complex_pairs(&exp.lqr.closed_loop_eigenvalues),
        equivalent_continuous_poles: complex_pairs(&exp.lqr.continuous_poles()),
        continuous_feedback_poles: complex_pairs(
            &(&exp.linear.a - &exp.linear.b * &exp.lqr.k)
                .complex_eigenvalues()
                .iter()
                .copied()
                .collect::<Vec<_>>(),
        ),
    });
    let p = &exp.params;
    Summary {
        robot: "cartpole",
        scenario: exp.scenario.clone(),
        parameters: ParamsJson {
            cart_mass: p.cart_mass,
            pole_mass: p.pole_mass,
            pivot_to_com: p.pivot_to_com,
            pole_inertia: p.pole_inertia,
            gravity: p.gravity,
        },
        a: rows(&exp.linear.a),
        b: rows(&exp.linear.b),
        controller: exp.scenario.controller,
        lqr,
        physics: plant_metrics(exp, physics),
        model: plant_metrics(exp, model),
        rms_model_vs_physics: (0..4)
            .map(|i| rms_difference(&model.component(i), &physics.component(i)))
            .collect(),
        max_model_vs_physics: (0..4)
            .map(|i| max_abs_difference(&model.component(i), &physics.component(i)))
            .collect(),
        state_names: STATE_NAMES.to_vec(),
    }
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map(|v| format!("{v:.3} s"))
        .unwrap_or_else(|| "not settled".into())
}

/// The summary as Markdown (printed by the example and stored in the recording).
pub fn summary_markdown(s: &Summary) -> String {
    let mut out = String::new();
    out.push_str(&format!(
        "# cart-pole: {} from θ0 = {:.3} rad\n\nParameters (from {}): m_cart = {} kg, m_pole = {} kg, l = {} m, I_c = {:.4e} kg·m², g = {} m/s².\n\n",
        match s.controller {
            ControllerKind::Lqr => "LQR",
            ControllerKind::Pid => "cascaded PID",
            ControllerKind::None => "no controller (passive)",
        },
        s.scenario.initial.theta,
        s.scenario.urdf.display(),
        s.parameters.cart_mass,
        s.parameters.pole_mass,
        s.parameters.pivot_to_com,
        s.parameters.pole_inertia,
        s.parameters.gravity
    ));
    if let Some(l) = &s.lqr {
        let k: Vec<String> = l.k[0].iter().map(|v| format!("{v:.3}")).collect();
        let kind = match l.kind {
            LqrKind::Continuous => "continuous, CARE".to_string(),
            LqrKind::Discrete { dt } => format!("discrete at {dt} s, DARE on the ZOH model"),
        };
        out.push_str(&format!(
            "LQR ({kind}): u = −K x, K = [{}]\n\nclosed-loop poles (s-plane, ln z / T of the sampled loop): ",
            k.join(", ")
        ));
        let poles: Vec<String> = l
            .equivalent_continuous_poles
            .iter()
            .map(|[re, im]| format!("{re:.3}{im:+.3}i"))
            .collect();
        out.push_str(&poles.join(", "));
        out.push_str("\n\n");
    }
    out.push_str("| | physics | model |\n|---|---|---|\n");
    out.push_str(&format!(
        "| peak force (N) | {:.3} | {:.3} |\n",
        s.physics.peak_force, s.model.peak_force
    ));
    out.push_str(&format!(
        "| time at force limit | {:.1}% | {:.1}% |\n",
        100.0 * s.physics.saturated_fraction,
        100.0 * s.model.saturated_fraction
    ));
    out.push_str(&format!(
        "| settling time (θ, p within ±0.01) | {} | {} |\n",
        fmt_opt(s.physics.settling_time),
        fmt_opt(s.model.settling_time)
    ));
    out.push_str(&format!(
        "| peak tilt (rad) | {:.4} | {:.4} |\n",
        s.physics.peak_angle, s.model.peak_angle
    ));
    out.push_str("\nmodel − physics over the run:\n\n| state | RMS | max |\n|---|---|---|\n");
    for (i, name) in s.state_names.iter().enumerate() {
        out.push_str(&format!(
            "| {name} | {:.3e} | {:.3e} |\n",
            s.rms_model_vs_physics[i], s.max_model_vs_physics[i]
        ));
    }
    out
}
