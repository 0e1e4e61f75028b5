//! Determinism: the same scenario (and seed) gives bit-identical state trajectories and the
//! same recording, run after run (sweeps on 1 and 2 threads: tests/lab.rs).

use twinlab::lab::scenario::apply_override_value;
use twinlab::robots::registry::robot;

fn twice(name: &str, overrides: &[&str]) {
    let r = robot(name).unwrap();
    let mut sc = r.default_scenario();
    for o in overrides {
        sc = apply_override_value(&sc, o).unwrap();
    }
    let dir = tempfile::tempdir().unwrap();
    let (a_path, b_path) = (dir.path().join("a.rrd"), dir.path().join("b.rrd"));
    let a = r.run(&sc, Some(&a_path)).unwrap();
    let b = r.run(&sc, Some(&b_path)).unwrap();
    assert_eq!(a.series.len(), b.series.len());
    let mut samples = 0;
    for (x, y) in a.series.iter().zip(&b.series) {
        assert_eq!(x.name, y.name);
        assert_eq!(x.values.len(), y.values.len());
        for (u, v) in x.values.iter().zip(&y.values) {
            // Bit for bit (NaN included).
            assert_eq!(u.to_bits(), v.to_bits(), "{name}: {} differs", x.name);
        }
        samples += x.values.len();
    }
    assert_eq!(a.json["metrics"], b.json["metrics"]);
    // The recordings hold the same entities with the same numbers of rows (their ids and
    // wall-clock timestamps differ by design).
    let (ra, rb) = (
        twinlab::record::read_back(&a_path).unwrap(),
        twinlab::record::read_back(&b_path).unwrap(),
    );
    assert_eq!(ra.rows, rb.rows);
    println!(
        "{name}: {} series, {samples} samples bit-identical; recordings: {} entities, same rows",
        a.series.len(),
        ra.rows.len()
    );
}

#[test]
fn the_cartpole_repeats_bit_for_bit() {
    twice("cartpole", &[]);
}

#[test]
fn the_quadrotor_with_seeded_sensor_noise_repeats_bit_for_bit() {
    twice("quadrotor", &["mission=\"hover\"", "duration=4"]);
}

#[test]
fn the_ballbot_repeats_bit_for_bit() {
    twice("ballbot", &["duration=3"]);
}
