//! Validation 5: a run writes a Rerun recording that decodes back with the expected
//! entities and row counts.

use twinlab::lab::Robot as _;
use twinlab::lab::Runs as _;
use twinlab::record::{read_back, Recorder};
use twinlab::robots::cartpole::{CartPoleExperiment, CartPoleScenario};

#[test]
fn a_short_run_records_every_tick_and_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("short.rrd");
    let sc = CartPoleScenario {
        duration: 0.5,
        control_period: 0.01,
        record_period: 0.02,
        ..Default::default()
    };
    let exp = CartPoleExperiment::build(sc).unwrap();
    let rec = Recorder::create("twinlab_test", &path).unwrap();
    let result = exp.run(Some(&rec)).unwrap();
    rec.finish().unwrap();
    // 0.5 s at 100 Hz control = 51 ticks (t = 0 included); recorded every 2nd → 26 rows.
    assert_eq!(result.physics().t.len(), 51);
    let expected_rows = 26;
    let contents = read_back(&path).unwrap();
    assert!(
        contents.has_blueprint,
        "the blueprint is stored in the file"
    );
    assert_eq!(contents.application_id.as_deref(), Some("twinlab_test"));
    for series in ["physics", "model", "linear"] {
        for q in [
            "cart_position",
            "pole_angle",
            "cart_velocity",
            "pole_rate",
            "force",
        ] {
            let entity = format!("/plots/{q}/{series}");
            let rows = contents.rows.get(&entity).copied().unwrap_or(0);
            // One static style row (SeriesLines) plus one row per recorded sample.
            assert_eq!(
                rows,
                expected_rows + 1,
                "{entity}: {rows} rows; all: {:?}",
                contents.rows.keys()
            );
        }
    }
    for link in ["cart", "pole"] {
        for root in ["physics", "model"] {
            let entity = format!("/world/{root}/{link}");
            assert_eq!(
                contents.rows.get(&entity).copied(),
                Some(expected_rows),
                "{entity}"
            );
            let visual = format!("/world/{root}/{link}/visual_0");
            assert!(
                contents.rows.get(&visual).copied().unwrap_or(0) >= 1,
                "{visual} has its shape"
            );
        }
    }
    // The summary document is the lab's (tests/lab.rs): an experiment's run logs none.
    assert_eq!(contents.rows.get("/summary").copied(), None);
}

#[test]
fn a_recording_cut_short_is_still_readable() {
    // The recording is streamed to disk as it is logged: dropping the recorder without
    // `finish` (as a crash or an early error would) still leaves a decodable file.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cut.rrd");
    let sc = CartPoleScenario {
        duration: 0.2,
        ..Default::default()
    };
    let exp = CartPoleExperiment::build(sc).unwrap();
    {
        let rec = Recorder::create("twinlab_test", &path).unwrap();
        exp.run(Some(&rec)).unwrap();
    }
    let contents = read_back(&path).unwrap();
    assert_eq!(
        contents.rows.get("/plots/pole_angle/physics").copied(),
        Some(21 + 1)
    );
}

/// A plant whose state doubles every step: it must diverge.
struct Exploding {
    x: f64,
    steps: u64,
}

impl twinlab::lab::Plant for Exploding {
    fn state(&self) -> nalgebra::DVector<f64> {
        nalgebra::DVector::from_element(1, self.x)
    }
    fn set_input(&mut self, _u: &nalgebra::DVector<f64>) {}
    fn step(&mut self) {
        self.x *= 2.0;
        self.steps += 1;
    }
    fn step_size(&self) -> f64 {
        1e-3
    }
    fn time(&self) -> f64 {
        self.steps as f64 * 1e-3
    }
    fn link_poses(&self) -> twinlab::lab::twin::LinkPoses {
        Vec::new()
    }
}

#[test]
fn a_diverging_run_names_the_step_and_quantity_and_keeps_its_recording() {
    use twinlab::lab::twin::{Member, Role, Saturation, Twin, TwinError};
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("diverged.rrd");
    let rec = Recorder::create("twinlab_test", &path).unwrap();
    let mut twin = Twin::new(
        vec![Member::new(
            Role::Model("toy"),
            Box::new(Exploding { x: 1.0, steps: 0 }),
            Box::new(twinlab::control::ConstantInput(nalgebra::DVector::zeros(1))),
        )],
        &["height"],
        1e6,
    );
    let err = twin
        .run(
            &twinlab::lab::Timing::new(1e-3, 1, 1e-3, 1e-3, 10.0),
            &Saturation(nalgebra::DVector::from_element(1, 1.0)),
            |tick| {
                rec.set_time(tick.time);
                rec.scalar(
                    "plots/height",
                    tick.members[0].trajectory.x.last().unwrap()[0],
                )
                .map_err(|e| e.to_string())
            },
        )
        .unwrap_err();
    // 2^20 > 1e6: the state read at tick 20 is out of bounds.
    match &err {
        TwinError::Diverged {
            plant,
            step,
            quantity,
            ..
        } => {
            assert_eq!(
                (plant.as_str(), *step, quantity.as_str()),
                ("toy", 20, "height"),
                "{err}"
            );
        }
        other => panic!("expected divergence, got {other}"),
    }
    assert!(
        err.to_string().contains("height") && err.to_string().contains("step 20"),
        "{err}"
    );
    drop(rec);
    // Everything logged before the divergence (ticks 0..=19) is in the file.
    let contents = read_back(&path).unwrap();
    assert_eq!(contents.rows.get("/plots/height").copied(), Some(20));
}
