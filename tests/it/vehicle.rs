//! The kinematic vehicle (the course notes §5.3) against the Rapier car.

use twinlab::lab::Robot as _;
use twinlab::robots::vehicle::{VehicleExperiment, VehicleScenario};

fn run(speed: f64, steer: f64) -> twinlab::robots::vehicle::VehicleMetrics {
    let sc = VehicleScenario {
        speed,
        steer,
        ..Default::default()
    };
    VehicleExperiment::build(sc).unwrap().run_metrics().unwrap()
}

#[test]
fn below_the_friction_limit_the_car_follows_the_kinematic_circle() {
    // a = v² tan φ / L = 1 · tan 0.2 / 0.4 ≈ 0.51 m/s², 6% of μg: the tyres stick.
    let m = run(1.0, 0.2);
    println!(
        "v = 1, φ = 0.2: κ physics {:.4}, model {:.4}, error {:.2}%",
        m.physics_curvature,
        m.model_curvature,
        100.0 * m.curvature_error
    );
    // No-slip kinematics are exact for sticking tyres; what the engine adds is contact
    // creep, measured at ≈ 0.5% here. 2% leaves room for platform differences while still
    // failing for any real geometric error (a 1 cm wheelbase error alone gives 2.5%).
    assert!(m.curvature_error < 0.02, "{}", m.curvature_error);
    assert!(
        (m.physics_speed - 1.0).abs() < 0.03,
        "speed {}",
        m.physics_speed
    );
}

#[test]
fn straight_ahead_the_car_drives_straight_at_the_commanded_speed() {
    let m = run(3.0, 0.0);
    println!(
        "straight: κ {:.2e} 1/m, speed {:.3} m/s",
        m.physics_curvature, m.physics_speed
    );
    assert!(
        m.physics_curvature.abs() < 1e-3,
        "curvature {}",
        m.physics_curvature
    );
    assert!(
        (m.physics_speed - 3.0).abs() < 0.05,
        "speed {}",
        m.physics_speed
    );
}

#[test]
fn past_the_friction_limit_the_kinematic_model_fails() {
    // a = 4² tan 0.35 / 0.4 ≈ 14.6 m/s² > μg = 8.8 m/s²: the tyres must slide.
    let m = run(4.0, 0.35);
    let mu_g = VehicleScenario::default().friction * 9.81;
    println!(
        "v = 4, φ = 0.35: predicted a {:.2}, reached a {:.2} (μg {mu_g:.2}), curvature error {:.1}%",
        m.predicted_lateral_acceleration, m.lateral_acceleration, 100.0 * m.curvature_error
    );
    assert!(m.curvature_error > 0.10, "{}", m.curvature_error);
    // Friction cannot hold more than μ·m·g sideways (10% margin for load transfer and the
    // steady-state estimate over a finite window).
    assert!(
        m.lateral_acceleration < 1.1 * mu_g,
        "{}",
        m.lateral_acceleration
    );
}

#[test]
fn steering_beyond_the_urdf_limit_is_rejected() {
    let sc = VehicleScenario {
        steer: 0.7,
        ..Default::default()
    };
    let e = VehicleExperiment::build(sc)
        .err()
        .expect("0.7 rad exceeds the 0.6 rad joint limit")
        .to_string();
    assert!(e.contains("steer"), "{e}");
}
