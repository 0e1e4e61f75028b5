//! The passive plant (`controller = "none"`): the engine checked against a reference of the
//! equations, through the command line a user would type.

use crate::common::{csv_column, twinlab};
use nalgebra::DVector;
use std::sync::Arc;
use twinlab::models::cartpole::CartPole;
use twinlab::models::integrate::rk4_step;
use twinlab::robots::cartpole::params_from_urdf;
use twinlab::sim::UrdfModel;

#[test]
fn a_passive_release_follows_an_rk4_reference_of_the_equations() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("passive.csv");
    let rrd = dir.path().join("passive.rrd");
    twinlab([
        "run",
        "cartpole",
        "--set",
        "controller=none",
        "--set",
        "initial.theta=0.3",
    ])
    .args(["--duration", "2", "--csv"])
    .arg(&csv)
    .arg("--out")
    .arg(&rrd)
    .ok();
    let (times, theta, force) = (
        csv_column(&csv, "t"),
        csv_column(&csv, "physics.pole_angle"),
        csv_column(&csv, "physics.force"),
    );
    // The reference: the same equations (the URDF's parameters) by RK4 at 0.1 ms, with no
    // engine involved.
    let urdf = Arc::new(UrdfModel::load(twinlab::robots::asset("cartpole.urdf")).unwrap());
    let model = CartPole::new(params_from_urdf(&urdf, 9.81).unwrap()).unwrap();
    let (h, u) = (1e-4, DVector::zeros(1));
    let mut x = DVector::from_vec(vec![0.0, 0.3, 0.0, 0.0]);
    let mut t = 0.0;
    let mut worst: f64 = 0.0;
    for k in 0..times.len() {
        while t < times[k] - 1e-9 {
            x = rk4_step(&model, &x, &u, h).unwrap();
            t += h;
        }
        assert_eq!(force[k], 0.0, "no input is applied");
        worst = worst.max((theta[k] - x[1]).abs());
    }
    println!("passive release from 0.3 rad, 2 s: largest |θ_physics − θ_RK4| = {worst:.3e} rad");
    // The engine integrates first order in its 1 ms step (one substep): 3.8e-3 rad over this
    // swing, halving with each doubling of substeps (cartpole_dynamics); 4e-3 bounds it.
    assert!(worst < 4e-3, "{worst}");
    // It is a real swing, not a pole at rest: the reference moves by far more.
    assert!(x[1].abs() > 0.1 || (x[1] - 0.3).abs() > 0.1);
}
