//! Bad input to the cart-pole gets an error naming what is wrong and where, never a panic.

use std::path::PathBuf;
use twinlab::robots::cartpole::{CartPoleScenario, Experiment};
use twinlab::robots::scenario::{apply_override, ScenarioError};

fn mutated_urdf(dir: &tempfile::TempDir, name: &str, from: &str, to: &str) -> PathBuf {
    let text = std::fs::read_to_string(twinlab::robots::asset("cartpole.urdf")).unwrap();
    assert!(
        text.contains(from),
        "mutation anchor `{from}` not in the asset"
    );
    let path = dir.path().join(name);
    std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
    path
}

fn error_for(urdf: PathBuf) -> String {
    let sc = CartPoleScenario {
        urdf,
        ..Default::default()
    };
    match Experiment::new(sc) {
        Ok(_) => panic!("a broken URDF was accepted"),
        Err(e) => format!("{e:#}"),
    }
}

#[test]
fn broken_urdf_files_are_rejected_with_file_line_and_field() {
    let dir = tempfile::tempdir().unwrap();
    // (file name, text to replace, replacement, substrings the message must contain)
    let cases: &[(&str, &str, &str, &[&str])] = &[
        (
            "neg_mass.urdf",
            r#"<mass value="0.1"/>"#,
            r#"<mass value="-0.1"/>"#,
            &["neg_mass.urdf:", "pole", "inertial/mass/value"],
        ),
        (
            "nan_mass.urdf",
            r#"<mass value="0.1"/>"#,
            r#"<mass value="NaN"/>"#,
            &["pole", "inertial/mass/value"],
        ),
        (
            "not_pd.urdf",
            r#"ixx="0.0083433""#,
            r#"ixx="-0.0083433""#,
            &["pole", "positive-definite"],
        ),
        (
            "no_inertial.urdf",
            r#"<mass value="1.0"/>"#,
            r#"<mass value="0"/>"#,
            &["cart", "mass > 0"],
        ),
        (
            "bad_type.urdf",
            r#"type="continuous""#,
            r#"type="hinge""#,
            &["pole_hinge", "unknown type `hinge`"],
        ),
        (
            "wrong_type.urdf",
            r#"type="prismatic""#,
            r#"type="continuous""#,
            &["cart_slider", "expected prismatic"],
        ),
        (
            "missing_joint.urdf",
            r#"name="pole_hinge""#,
            r#"name="hinge""#,
            &["missing joint `pole_hinge`"],
        ),
        (
            "missing_link.urdf",
            r#"<child link="pole"/>"#,
            r#"<child link="stick"/>"#,
            &["child/link", "stick"],
        ),
        (
            "bad_axis.urdf",
            r#"<axis xyz="0 1 0"/>"#,
            r#"<axis xyz="1 0 0"/>"#,
            &["pole_hinge", "axis/xyz"],
        ),
        (
            "malformed.urdf",
            "</robot>",
            "</robt>",
            &["malformed XML", "malformed.urdf:"],
        ),
        (
            "inf_origin.urdf",
            r#"<origin xyz="0 0 0.1" rpy="0 0 0"/>"#,
            r#"<origin xyz="0 0 inf" rpy="0 0 0"/>"#,
            &["pole_hinge", "origin"],
        ),
    ];
    for (name, from, to, must) in cases {
        let msg = error_for(mutated_urdf(&dir, name, from, to));
        for m in *must {
            assert!(msg.contains(m), "{name}: message `{msg}` lacks `{m}`");
        }
    }
    let missing = error_for(dir.path().join("does_not_exist.urdf"));
    assert!(
        missing.contains("does_not_exist.urdf") && missing.contains("cannot read"),
        "{missing}"
    );
}

#[test]
fn bad_scenario_values_are_rejected_with_the_key_and_range() {
    let base = CartPoleScenario::default();
    let cases: &[(&str, &str)] = &[
        ("dt=0", "`dt`"),
        ("dt=-0.001", "`dt`"),
        ("duration=1e9", "`duration`"),
        ("force_limit=nan", "`force_limit`"),
        ("lqr.r=0", "`lqr.r`"),
        ("lqr.q=[1,-1,1,1]", "lqr.q[1]"),
        ("initial.theta=4", "`initial.theta`"),
        ("control_period=0.0015", "`control_period`"),
        ("substeps=0", "`substeps`"),
    ];
    for (assignment, key) in cases {
        let sc = apply_override(&base, assignment).unwrap_or_else(|e| panic!("{assignment}: {e}"));
        let msg = match Experiment::new(sc) {
            Ok(_) => panic!("{assignment} was accepted"),
            Err(e) => e.to_string(),
        };
        assert!(
            msg.contains(key) && msg.contains("expected"),
            "{assignment}: `{msg}`"
        );
    }
    let unknown = apply_override(&base, "lqr.w=1").unwrap_err();
    assert!(matches!(unknown, ScenarioError::UnknownKey { .. }));
    assert!(
        unknown.to_string().contains("lqr.r"),
        "lists the valid keys: {unknown}"
    );
    let wrong_type = apply_override(&base, "duration=[1,2]").unwrap_err();
    assert!(wrong_type.to_string().contains("duration"), "{wrong_type}");
}

#[test]
fn a_scenario_file_with_an_unknown_key_names_the_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, "duration = 3.0\nforce_limt = 5.0\n").unwrap();
    let e = twinlab::robots::scenario::load::<CartPoleScenario>(&path)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("bad.toml") && e.contains("force_limt") && e.contains("line 2"),
        "{e}"
    );
}

#[test]
fn bad_ballbot_parameter_files_name_the_file_and_key() {
    use twinlab::robots::ballbot::params::BallbotParams;
    let good = std::fs::read_to_string(twinlab::robots::asset("ballbot.toml")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let cases: &[(&str, &str, &str)] = &[
        ("mass = 0.2", "mass = -0.2", "ball.mass = -0.2"),
        ("radius = 0.11", "radius = nan", "ball.radius = NaN"),
        (
            "contact_zenith_deg = 45.0",
            "contact_zenith_deg = 95.0",
            "wheel.contact_zenith_deg",
        ),
        ("rows = 2", "rows = 0", "wheel.rows = 0"),
        (
            "gear_efficiency = 0.6",
            "gear_efficiency = 1.5",
            "motor.gear_efficiency",
        ),
        (
            "plate_heights = [0.2, 0.9]",
            "plate_heights = [0.9, 0.2]",
            "body.plate_heights",
        ),
        (
            "roller_sphere_radius = 0.03",
            "roller_sphere_radius = 0.3",
            "wheel.roller_sphere_radius",
        ),
        (
            "friction = 1.0",
            "friction = 1.0\nspeed = 3",
            "unknown field `speed`",
        ),
        ("p = 4.0", "p = \"four\"", "expected f64"),
    ];
    for (i, (from, to, expect)) in cases.iter().enumerate() {
        assert!(good.contains(from), "{from}");
        let path = dir.path().join(format!("b{i}.toml"));
        std::fs::write(&path, good.replacen(from, to, 1)).unwrap();
        let err = BallbotParams::load(&path).unwrap_err();
        assert!(
            err.contains(expect) && err.contains(&path.display().to_string()),
            "{to}: `{err}`"
        );
    }
}

#[test]
fn bad_ballbot_scenarios_name_the_key_and_range() {
    use twinlab::robots::ballbot::experiment::{BallbotExperiment, BallbotScenario};
    let base = BallbotScenario::default();
    for (assignment, key) in [
        ("dt=0", "`dt`"),
        ("duration=1e9", "`duration`"),
        ("balance_period=0.0015", "`control_period`"),
        ("r=0", "`q / r`"),
        ("initial.lean_x=2", "initial.lean_x"),
        ("max_speed=nan", "`max_speed`"),
    ] {
        let sc = apply_override(&base, assignment).unwrap_or_else(|e| panic!("{assignment}: {e}"));
        let msg = match BallbotExperiment::new(sc) {
            Ok(_) => panic!("{assignment} was accepted"),
            Err(e) => e.to_string(),
        };
        assert!(
            msg.contains(key) && msg.contains("expected"),
            "{assignment}: `{msg}`"
        );
    }
}
