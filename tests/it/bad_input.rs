//! Bad input to the cart-pole gets an error naming what is wrong and where, never a panic.

use crate::common::twinlab;
use std::path::PathBuf;
use twinlab::lab::scenario::{apply_override, ScenarioError};
use twinlab::lab::Robot as _;
use twinlab::robots::cartpole::{CartPoleExperiment, CartPoleScenario};

fn mutated_urdf(dir: &tempfile::TempDir, name: &str, from: &str, to: &str) -> PathBuf {
    let text = twinlab::sim::assets::builtin_text("cartpole.urdf")
        .unwrap()
        .to_string();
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
    match CartPoleExperiment::build(sc) {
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
        // A second link named `pole` (urdf-rs kept both: the model read one, the engine
        // the other).
        (
            "duplicate_link.urdf",
            "</robot>",
            r#"<link name="pole"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link></robot>"#,
            &[
                "duplicate_link.urdf:",
                "link `pole` is defined twice, on lines",
            ],
        ),
        (
            "duplicate_joint.urdf",
            "</robot>",
            r#"<joint name="cart_slider" type="fixed"><parent link="cart"/><child link="pole"/></joint></robot>"#,
            &["joint `cart_slider` is defined twice"],
        ),
    ];
    for (name, from, to, must) in cases {
        let msg = error_for(mutated_urdf(&dir, name, from, to));
        for m in *must {
            assert!(msg.contains(m), "{name}: message `{msg}` lacks `{m}`");
        }
    }
    // Nesting 20,000 deep overflowed the XML parsers' stacks (an abort, or SIGSEGV in
    // Python): refused by depth, with the line.
    let deep = dir.path().join("deep.urdf");
    std::fs::write(
        &deep,
        format!(
            "<robot name=\"x\">\n{}{}</robot>",
            "<a>".repeat(20_000),
            "</a>".repeat(20_000)
        ),
    )
    .unwrap();
    let msg = error_for(deep);
    assert!(
        msg.contains("deep.urdf:2:") && msg.contains("nested 65 elements deep"),
        "{msg}"
    );
    // A 300-character file name is echoed cut, with its length.
    let long = error_for(dir.path().join("x".repeat(300)));
    assert!(long.contains("… (") && long.len() < 400, "{long}");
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
        // Steps so small that a run never ends (and ignored signals within one period).
        ("dt=1e-300", "`dt`"),
        ("dt=1e-7", "`dt`"),
        ("control_period=2", "`control_period`"),
        // 86,400 s at 10 µs: 8.6e9 steps, over the 1e9 per run.
        ("dt=1e-5", "`duration`"),
    ];
    for (assignment, key) in cases {
        let base = if *assignment == "dt=1e-5" {
            CartPoleScenario {
                duration: 86_400.0,
                control_period: 1e-2,
                record_period: 1e-2,
                ..base.clone()
            }
        } else {
            base.clone()
        };
        let sc = apply_override(&base, assignment).unwrap_or_else(|e| panic!("{assignment}: {e}"));
        let msg = match CartPoleExperiment::build(sc) {
            Ok(_) => panic!("{assignment} was accepted"),
            Err(e) => e.to_string(),
        };
        assert!(
            msg.contains(key) && msg.contains("expected"),
            "{assignment}: `{msg}`"
        );
    }
    // A control period changed alone leaves the record period a fraction of it: the message
    // names both keys and says which to change.
    let sc = apply_override(&base, "control_period=0.02").unwrap();
    let msg = CartPoleExperiment::build(sc).err().unwrap().to_string();
    assert!(
        msg.contains("`record_period` = 0.01") && msg.contains("control_period = 0.02"),
        "{msg}"
    );
    assert!(
        msg.contains("needs its record_period changed with it"),
        "{msg}"
    );
    // A huge value is echoed in scientific notation, not as its 301 digits.
    let sc = apply_override(&base, "initial.theta=1e300").unwrap();
    let msg = CartPoleExperiment::build(sc).err().unwrap().to_string();
    assert!(msg.contains("= 1e300: expected"), "{msg}");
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
    let e = twinlab::lab::scenario::load::<CartPoleScenario>(&path)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("bad.toml") && e.contains("force_limt") && e.contains("line 2"),
        "{e}"
    );
}

/// Each `(from, to, expect)`: the asset with `from` replaced by `to` is refused by `load`
/// with an error naming the mutated file and containing `expect`.
fn refuse_mutations<T>(
    asset: &str,
    cases: &[(&str, &str, &str)],
    load: impl Fn(&std::path::Path) -> Result<T, String>,
) {
    let good = twinlab::sim::assets::builtin_text(asset)
        .unwrap()
        .to_string();
    let dir = tempfile::tempdir().unwrap();
    for (i, (from, to, expect)) in cases.iter().enumerate() {
        assert!(good.contains(from), "{from}");
        let path = dir.path().join(format!("mutant{i}.toml"));
        std::fs::write(&path, good.replacen(from, to, 1)).unwrap();
        let err = match load(&path) {
            Ok(_) => panic!("{to}: accepted"),
            Err(e) => e,
        };
        assert!(
            err.contains(expect) && err.contains(&path.display().to_string()),
            "{to}: `{err}`"
        );
    }
}

#[test]
fn bad_ballbot_parameter_files_name_the_file_and_key() {
    use twinlab::robots::ballbot::params::BallbotParams;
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
        (
            "motor_constant = 0.011",
            "motor_constant = 0.011\nback_emf_constant = 50.0",
            "motor.back_emf_constant = 50",
        ),
    ];
    refuse_mutations("ballbot.toml", cases, BallbotParams::load);
}

#[test]
fn bad_ballbot_scenarios_name_the_key_and_range() {
    use twinlab::robots::ballbot::{BallbotExperiment, BallbotScenario};
    refuse_overrides(
        &BallbotScenario::default(),
        &[
            ("dt=0", "`dt`"),
            ("duration=1e9", "`duration`"),
            ("balance_period=0.0015", "`control_period`"),
            ("r=0", "`q / r`"),
            ("initial.lean_x=2", "initial.lean_x"),
            ("max_speed=nan", "`max_speed`"),
            ("contact_frequency=-1", "`contact_frequency`"),
            ("contact_damping=inf", "`contact_damping`"),
            ("floor_patch_radius=-0.01", "`floor_patch_radius`"),
            ("preload=-5", "`preload`"),
            ("preload=nan", "`preload`"),
            (
                "physics.torque_constant_scale=-1",
                "`physics.torque_constant_scale`",
            ),
            ("physics.back_emf_scale=nan", "`physics.back_emf_scale`"),
        ],
        BallbotExperiment::build,
    );
    // An unknown roller shape is refused while the override is read, naming the choices.
    let e = apply_override(&BallbotScenario::default(), "roller_shape=\"cube\"")
        .expect_err("roller_shape = cube refused")
        .to_string();
    assert!(
        e.contains("roller_shape") && e.contains("`barrel` or `sphere`"),
        "{e}"
    );
    // The ideal-omniwheel plant refuses a URDF that still has rollers, naming the file.
    let exp = BallbotExperiment::build(BallbotScenario {
        wheels: twinlab::robots::ballbot::generator::WheelKind::Ideal,
        ideal_urdf: twinlab::robots::asset("ballbot.urdf"),
        ..Default::default()
    })
    .unwrap();
    let e = exp
        .physics()
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(
        e.contains("ballbot.urdf") && e.contains("without rollers"),
        "{e}"
    );
}

#[test]
fn huge_files_are_refused_before_they_are_read() {
    // Sparse files: they take no disk space, and a loader that read them would need GiBs.
    let dir = tempfile::tempdir().unwrap();
    let urdf = dir.path().join("huge.urdf");
    std::fs::File::create(&urdf)
        .unwrap()
        .set_len(4 << 30)
        .unwrap();
    let e = error_for(urdf);
    assert!(
        e.contains("huge.urdf") && e.contains("larger than the") && e.contains("limit"),
        "{e}"
    );
    let toml = dir.path().join("huge.toml");
    std::fs::File::create(&toml)
        .unwrap()
        .set_len(1 << 30)
        .unwrap();
    let e = twinlab::lab::scenario::load::<CartPoleScenario>(&toml)
        .unwrap_err()
        .to_string();
    assert!(e.contains("huge.toml") && e.contains("limit"), "{e}");
    let e = twinlab::robots::ballbot::params::BallbotParams::load(&toml).unwrap_err();
    assert!(e.contains("huge.toml") && e.contains("limit"), "{e}");
    let e = twinlab::robots::quadrotor::params::QuadrotorConfig::load(&toml).unwrap_err();
    assert!(e.contains("huge.toml") && e.contains("limit"), "{e}");
}

#[test]
fn bad_quadrotor_sidecars_name_the_file_and_key() {
    use twinlab::robots::quadrotor::params::QuadrotorConfig;
    let cases: &[(&str, &str, &str)] = &[
        (
            "cutoff_voltage = 9.0",
            "cutoff_voltage = 13.0",
            "battery.cutoff_voltage = 13",
        ),
        (
            "full_voltage = 12.6",
            "full_voltage = nan",
            "battery.full_voltage = NaN",
        ),
        ("drain = 3.5e-3", "drain = -1", "battery.drain = -1"),
        (
            "[battery]",
            "[battery]\ncapacity = 3",
            "unknown field `capacity`",
        ),
        ("enabled = true", "enabled = 1", "expected a boolean"),
    ];
    refuse_mutations("quadrotor.toml", cases, QuadrotorConfig::load);
}

#[test]
fn bad_quadrotor_scenarios_name_the_key_and_range() {
    use twinlab::robots::quadrotor::experiment::QuadrotorExperiment;
    use twinlab::robots::quadrotor::scenario::{MissionKind, QuadrotorScenario};
    // A waypoint mission, so that an empty waypoint list is an error too.
    let base = QuadrotorScenario {
        mission: MissionKind::Waypoints,
        ..Default::default()
    };
    refuse_overrides(
        &base,
        &[
            ("dt=0", "`dt`"),
            ("duration=1e9", "`duration`"),
            ("gravity=nan", "`gravity`"),
            ("latency=-0.01", "`latency`"),
            ("eight_rate=0", "`eight_rate`"),
            ("eight_a=inf", "`eight_a`"),
            ("initial.rpy=[0,0,1e3]", "initial.*"),
            ("waypoints=[]", "`waypoints`"),
        ],
        QuadrotorExperiment::build,
    );
}

/// Each `(assignment, key)`: `base` with the override applied is refused by `build` with a
/// message naming `key` and what is expected.
fn refuse_overrides<S, T, E: std::fmt::Display>(
    base: &S,
    cases: &[(&str, &str)],
    build: impl Fn(S) -> Result<T, E>,
) where
    S: serde::Serialize + serde::de::DeserializeOwned,
{
    for (assignment, key) in cases {
        let sc = apply_override(base, assignment).unwrap_or_else(|e| panic!("{assignment}: {e}"));
        let msg = match build(sc) {
            Ok(_) => panic!("{assignment} was accepted"),
            Err(e) => e.to_string(),
        };
        assert!(
            msg.contains(key) && msg.contains("expected"),
            "{assignment}: `{msg}`"
        );
    }
}

/// Bad command lines: each gets a message naming the argument and what is expected, a
/// non-zero exit code (2 for what the argument parser rejects, 1 for the rest), no panic.
#[test]
fn bad_command_lines_exit_non_zero_with_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("missing.toml");
    let missing = missing.to_str().unwrap();
    let sweep_out = dir.path().join("sweep");
    let sweep_out = sweep_out.to_str().unwrap();
    let cases: &[(&[&str], i32, &str)] = &[
        (&[], 2, "Usage"),
        (&["fly", "cartpole"], 2, "unrecognized subcommand"),
        (&["run"], 2, "<ROBOT>"),
        (&["run", "nosuchrobot"], 2, "known robots: cartpole"),
        (&["validate", "nosuchrobot"], 2, "known robots: cartpole"),
        (&["bench", "cartpolee"], 2, "unknown robot `cartpolee`"),
        (&["bench", "cartpole", "--worlds", "0"], 1, "--worlds 0: expected 2..=4096"),
        (&["bench", "cartpole", "--worlds", "-3"], 2, "unexpected argument '-3'"),
        (&["export", "urdf", "cartpole"], 2, "invalid value 'urdf'"),
        (
            &["export", "mjcf", "cartpolee"],
            2,
            "unknown robot `cartpolee`",
        ),
        (
            &["export", "mjcf", "ballbot", "--set", "wheels=\"ideal\""],
            1,
            "ballbot: wheels = ideal: the ideal omniwheel is an engine-side constraint with no MJCF export",
        ),
        (
            &["export", "mjcf", "ballbot", "--set", "preload=60"],
            1,
            "ballbot: preload = 60: the ball clamp is an engine-side force with no MJCF export",
        ),
        (
            &[
                "export",
                "mjcf",
                "cartpole",
                "--out",
                "/nonexistent-dir/c.xml",
            ],
            1,
            "writing /nonexistent-dir/c.xml",
        ),
        // Inputs that never end: refused at the size limit by the bounded reader.
        (&["run", "cartpole", "--scenario", "/dev/zero"], 1, "limit"),
        (&["run", "cartpole", "--set", "urdf=/dev/zero"], 1, "limit"),
        (&["run", "cartpole", "--frobnicate"], 2, "--frobnicate"),
        (
            &["run", "cartpole", "--duration", "abc"],
            2,
            "invalid value 'abc'",
        ),
        (
            &["run", "cartpole", "--duration=-5"],
            1,
            "`duration` = -5: expected",
        ),
        (
            &["run", "cartpole", "--set", "duration"],
            1,
            "expected key=value",
        ),
        (
            &["run", "cartpole", "--set", "lqr.w=1"],
            1,
            "unknown scenario key `lqr.w`",
        ),
        (&["run", "cartpole", "--set", "dt=fast"], 1, "dt"),
        (
            &["run", "cartpole", "--scenario", missing],
            1,
            "missing.toml: cannot read scenario",
        ),
        (&["sweep", "cartpole"], 2, "--over"),
        (
            &["sweep", "cartpole", "--over", "initial.theta=1.."],
            1,
            "is not a number",
        ),
        (
            &[
                "sweep",
                "cartpole",
                "--over",
                "nokey=0..1",
                "--out",
                sweep_out,
            ],
            1,
            "unknown scenario key `nokey`",
        ),
        (
            &[
                "sweep",
                "cartpole",
                "--over",
                "initial.theta=0..0.1",
                "--steps",
                "0",
                "--out",
                sweep_out,
            ],
            1,
            "--steps 0: expected",
        ),
        (
            &[
                "sweep",
                "cartpole",
                "--over",
                "initial.theta=0..0.1",
                "--threads",
                "0",
                "--out",
                sweep_out,
            ],
            1,
            "--threads 0: expected",
        ),
        (
            &[
                "sweep",
                "cartpole",
                "--over",
                "initial.theta=0..0.1:3",
                "--over",
                "dt=0..1",
                "--out",
                sweep_out,
            ],
            1,
            "point 0: cartpole: scenario key `dt` = 0",
        ),
        (
            &["sweep", "cartpole", "--over", "initial.theta=[0.1, b]"],
            1,
            "--over initial.theta=[0.1, b]: list value `b` is not a number",
        ),
        (
            &["sweep", "cartpole", "--over", "initial.theta=0..1", "--sample", "0"],
            1,
            "--sample 0: expected 1..=",
        ),
        (
            &["sweep", "cartpole", "--over", "initial.theta=[0.1, 0.2]", "--sample", "4"],
            1,
            "a sampled design needs a range",
        ),
        (
            &["sweep", "cartpole", "--over", "initial.theta=0..1", "--design", "halton"],
            2,
            "possible values",
        ),
        (
            &["sweep", "cartpole", "--over", "initial.theta=0..1", "--shard", "4/3"],
            1,
            "--shard 4/3: expected K/N with 1 <= K <= N",
        ),
        (&["merge", "/nonexistent-dir"], 1, "reading /nonexistent-dir"),
        (&["merge", "/"], 1, "no manifest*.json"),
        (&["merge"], 2, "<PARTS>"),
        (
            &["linearize", "cartpole", "--source", "nope"],
            2,
            "possible values",
        ),
        (
            &["validate", "nosuchrobot", "--out", sweep_out],
            2,
            "unknown robot",
        ),
        (
            &["bench", "cartpole", "--duration", "0"],
            1,
            "`duration` = 0: expected",
        ),
        (
            &["generate-urdf", "--params", missing, "--out", "-"],
            1,
            "missing.toml",
        ),
    ];
    for (args, code, expect) in cases {
        twinlab(*args).exits_with(*code, expect);
    }
}

/// `merge` reads every cell of every part and refuses what no sweep wrote, naming the
/// file, the line and the column; a manifest cannot point it at a file elsewhere.
#[test]
fn merge_refuses_corrupt_tables_and_tables_outside_their_directory() {
    let twinlab = |args: &[&str]| twinlab(args).output();
    let dir = tempfile::tempdir().unwrap();
    let parts = dir.path().join("parts");
    for k in 1..=2 {
        let out = twinlab(&[
            "sweep",
            "cartpole",
            "--quiet",
            "--over",
            "initial.theta=0..0.3:4",
            "--duration",
            "0.5",
            "--shard",
            &format!("{k}/2"),
            "--out",
            parts.to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let table = "cartpole_sweep.shard-2-of-2.csv";
    let manifest = "manifest.shard-2-of-2.json";
    // (what, file to change, the change, what the error must say)
    type Change = fn(String) -> String;
    let cases: [(&str, &str, Change, &[&str]); 5] = [
        (
            "the last number cut in half",
            table,
            |t| t[..t.len() - 17].to_string(),
            &[table, "cut short"],
        ),
        (
            "`abc` in an axis column",
            table,
            |t| replace_cell(&t, 0, 1, "abc"),
            &[table, "line 2", "`initial.theta`", "`abc` is not a number"],
        ),
        (
            "`zz` in a metric",
            table,
            |t| replace_cell(&t, 0, 6, "zz"),
            &[table, "line 2", "`model_error`", "`zz` is not a number"],
        ),
        (
            "an axis value the design does not give",
            table,
            |t| replace_cell(&t, 1, 1, "0.25"),
            &[table, "line 3", "point 3 has initial.theta = 0.25 here"],
        ),
        (
            "a table outside the manifest's directory",
            manifest,
            |m| {
                m.replace(
                    r#""table": "cartpole_sweep.shard-2-of-2.csv""#,
                    r#""table": "../../etc/passwd""#,
                )
            },
            &[
                manifest,
                "`../../etc/passwd` is not a file name beside the manifest",
            ],
        ),
    ];
    for (k, (what, file, change, must)) in cases.iter().enumerate() {
        let copy = dir.path().join(format!("case{k}"));
        std::fs::create_dir_all(&copy).unwrap();
        for entry in std::fs::read_dir(&parts).unwrap() {
            let entry = entry.unwrap();
            std::fs::copy(entry.path(), copy.join(entry.file_name())).unwrap();
        }
        let path = copy.join(file);
        let text = std::fs::read_to_string(&path).unwrap();
        let changed = change(text.clone());
        assert_ne!(changed, text, "{what}: the change applies");
        std::fs::write(&path, changed).unwrap();
        let out = twinlab(&[
            "merge",
            copy.to_str().unwrap(),
            "--out",
            dir.path().join(format!("out{k}")).to_str().unwrap(),
        ]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{what}: {stderr}");
        for m in *must {
            assert!(stderr.contains(m), "{what}: `{stderr}` lacks `{m}`");
        }
        assert!(
            !stderr.contains("root:"),
            "{what}: echoed another file: {stderr}"
        );
    }
}

/// `text` with the cell at data row `row` (0 = the first after the header), column
/// `column`, replaced by `value`.
fn replace_cell(text: &str, row: usize, column: usize, value: &str) -> String {
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut cells: Vec<&str> = lines[row + 1].split(',').collect();
    cells[column] = value;
    lines[row + 1] = cells.join(",");
    lines.join("\n") + "\n"
}

/// A metric of something that did not happen is not a number: the ballbot's push metrics
/// of a run without a push are NaN (`null` in the summary), and the summary says why. They
/// read 0.0 rad, as if a push had been absorbed perfectly.
#[test]
fn a_run_without_a_push_reports_no_push_metrics_and_says_why() {
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("b.rrd");
    let out = twinlab([
        "run",
        "ballbot",
        "--set",
        "push.time=-1",
        "--duration",
        "0.3",
    ])
    .args(["--json", "--out"])
    .arg(&rrd)
    .ok();
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for metric in ["push_max_tilt", "push_excursion"] {
        assert!(
            summary["metrics"][metric].is_null(),
            "{metric}: {}",
            summary["metrics"]
        );
        let why = summary["undefined_metrics"][metric]
            .as_str()
            .unwrap_or_default();
        assert!(why.contains("no push happened"), "{metric}: {summary}");
    }
    // A metric the run does define has no note.
    assert!(summary["metrics"]["max_tilt"].is_f64());
    assert!(summary["undefined_metrics"].get("max_tilt").is_none());
}

/// An output that cannot be written fails before the run, naming the option and the file:
/// `--csv /dev/full` used to fail only after the whole simulation, without the file's name.
/// The run asked for is long (3000 s of simulated time, minutes of work): the check must
/// refuse it before it starts, and leave no recording behind.
#[test]
fn outputs_that_cannot_be_written_fail_before_the_run_and_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("c.rrd");
    let missing = dir.path().join("no/such/dir/c.csv");
    let cases: Vec<(Vec<std::ffi::OsString>, Vec<String>)> = vec![
        (
            vec!["--csv".into(), "/dev/full".into()],
            vec!["--csv /dev/full".into(), "No space left".into()],
        ),
        (
            vec!["--parquet".into(), missing.clone().into()],
            vec![format!("--parquet {}", missing.display())],
        ),
        (
            vec!["--csv".into(), dir.path().into()],
            vec![format!("--csv {}: is a directory", dir.path().display())],
        ),
    ];
    for (args, expected) in cases {
        let started = std::time::Instant::now();
        let run = twinlab(["run", "cartpole", "--duration", "3000", "--out"]).arg(&rrd);
        let err = run.args(&args).fails_with(&expected[0]);
        for e in &expected {
            assert!(err.contains(e.as_str()), "{args:?}: `{e}` not in {err}");
        }
        assert!(
            !err.contains("run: cartpole"),
            "{args:?}: the run started: {err}"
        );
        assert!(!rrd.exists(), "{args:?}: a recording was left");
        println!(
            "{args:?}: {:.3} s: {}",
            started.elapsed().as_secs_f64(),
            err.trim()
        );
    }
}

/// `twinlab identify` on bad logs: each error names the file and the column or row, never
/// a panic; and a directory whose fit failed never keeps an `index.md` (a stale one from an
/// earlier fit is removed first), so it never looks complete.
#[test]
fn identify_refuses_bad_logs_naming_file_and_column_or_row() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.csv");
    twinlab([
        "run",
        "cartpole",
        "--duration",
        "3",
        "--set",
        "excitation.amplitude=3",
    ])
    .arg("--out")
    .arg(dir.path().join("good.rrd"))
    .arg("--csv")
    .arg(&good)
    .ok();
    let text = std::fs::read_to_string(&good).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let header: Vec<&str> = lines[0].split(',').collect();
    let force = header.iter().position(|c| *c == "physics.force").unwrap();
    let without_force: Vec<String> = lines
        .iter()
        .map(|l| {
            let mut cells: Vec<&str> = l.split(',').collect();
            cells.remove(force);
            cells.join(",")
        })
        .collect();
    let mut backwards: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
    backwards.swap(10, 11);
    let mut nan: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
    let mut cells: Vec<&str> = lines[20].split(',').collect();
    cells[2] = "NaN";
    nan[20] = cells.join(",");
    let user_units = format!(
        "t [s],cart_position [cm],pole_angle [rad],cart_velocity [m/s],pole_rate [rad/s],force [N]\n{}",
        lines[1..]
            .iter()
            .map(|l| l.split(',').take(6).collect::<Vec<_>>().join(","))
            .collect::<Vec<_>>()
            .join("\n")
    );
    let short = lines[..4].join("\n");
    let ragged: Vec<String> = (lines.iter().enumerate())
        .map(|(k, l)| match k {
            100 => l.split(',').take(5).collect::<Vec<_>>().join(","),
            _ => l.to_string(),
        })
        .collect();
    let duplicated = lines[0].replace("linear.force", "physics.force");
    let duplicated = [duplicated.as_str()]
        .into_iter()
        .chain(lines[1..].iter().copied());
    let duplicated: Vec<&str> = duplicated.collect();
    // Every other row: how a run past the bound on kept ticks writes its tables.
    let thinned: Vec<&str> = (lines.iter().enumerate())
        .filter(|(k, _)| *k == 0 || k % 2 == 1)
        .map(|(_, l)| *l)
        .collect();
    let write = |name: &str, body: String| {
        let p = dir.path().join(name);
        std::fs::write(&p, body + "\n").unwrap();
        p
    };
    // A user's Parquet log: the first six columns, units in the fields' metadata.
    let parquet = |name: &str, cart_unit: &str, bad_row: Option<(usize, Option<f64>)>| {
        use arrow::array::{ArrayRef, Float64Array};
        use arrow::datatypes::{DataType, Field, Schema};
        let names = [
            "t",
            "cart_position",
            "pole_angle",
            "cart_velocity",
            "pole_rate",
            "force",
        ];
        let units = ["s", cart_unit, "rad", "m/s", "rad/s", "N"];
        let rows: Vec<Vec<f64>> = lines[1..]
            .iter()
            .map(|l| l.split(',').take(6).map(|c| c.parse().unwrap()).collect())
            .collect();
        let fields: Vec<Field> = names
            .iter()
            .zip(units)
            .map(|(n, u)| {
                Field::new(*n, DataType::Float64, true).with_metadata(
                    std::collections::HashMap::from([("unit".to_string(), u.to_string())]),
                )
            })
            .collect();
        let columns: Vec<ArrayRef> = (0..6)
            .map(|i| {
                let values: Vec<Option<f64>> = rows
                    .iter()
                    .enumerate()
                    .map(|(k, r)| match bad_row {
                        Some((row, v)) if row == k + 1 && i == 2 => v,
                        _ => Some(r[i]),
                    })
                    .collect();
                std::sync::Arc::new(Float64Array::from(values)) as ArrayRef
            })
            .collect();
        let schema = std::sync::Arc::new(Schema::new(fields));
        let batch = arrow::record_batch::RecordBatch::try_new(schema.clone(), columns).unwrap();
        let p = dir.path().join(name);
        let mut w =
            parquet::arrow::ArrowWriter::try_new(std::fs::File::create(&p).unwrap(), schema, None)
                .unwrap();
        w.write(&batch).unwrap();
        w.close().unwrap();
        p
    };
    let keys = "physics.pole_mass_scale,physics.pole_length_scale";
    let cases: Vec<(PathBuf, &str, Vec<String>)> = vec![
        (
            parquet("null.parquet", "m", Some((7, None))),
            keys,
            vec![
                "null.parquet: row 7, column `pole_angle`".into(),
                "`null` is not a finite number".into(),
            ],
        ),
        (
            parquet("nan.parquet", "m", Some((9, Some(f64::NAN)))),
            keys,
            vec!["nan.parquet: row 9, column `pole_angle`: `NaN`".into()],
        ),
        (
            parquet("units.parquet", "mm", None),
            keys,
            vec!["units.parquet".into(), "`cart_position` is in [mm]".into()],
        ),
        (
            write("no_force.csv", without_force.join("\n")),
            keys,
            vec!["no_force.csv".into(), "no column `force`".into()],
        ),
        (
            write("backwards.csv", backwards.join("\n")),
            keys,
            vec!["backwards.csv: row 12".into(), "does not increase".into()],
        ),
        (
            write("nan.csv", nan.join("\n")),
            keys,
            vec![
                "nan.csv: row 21, column `physics.pole_angle`".into(),
                "`NaN` is not a finite number".into(),
            ],
        ),
        (
            write("units.csv", user_units),
            keys,
            vec![
                "units.csv".into(),
                "`cart_position` is in [cm]".into(),
                "[m]".into(),
            ],
        ),
        (
            write("short.csv", short),
            keys,
            vec![
                "short.csv: 3 samples".into(),
                "more residuals than unknowns".into(),
            ],
        ),
        (
            write("empty.csv", String::new()),
            keys,
            vec![
                "empty.csv: no column `t`".into(),
                "(the file is empty)".into(),
            ],
        ),
        (
            write("header_only.csv", lines[0].to_string()),
            keys,
            vec![
                "header_only.csv: 0 samples".into(),
                "a fit needs at least 2".into(),
            ],
        ),
        (
            write("ragged.csv", ragged.join("\n")),
            keys,
            vec![format!(
                "ragged.csv: row 101 has 5 cells, the header has {}",
                header.len()
            )],
        ),
        (
            write("duplicated.csv", duplicated.join("\n")),
            keys,
            vec![format!(
                "duplicated.csv: columns {} and {} are all `physics.force`",
                force + 1,
                header.iter().position(|c| *c == "linear.force").unwrap() + 1
            )],
        ),
        (
            write("thinned.csv", thinned.join("\n")),
            keys,
            vec![
                "thinned.csv: samples every 0.02 s (row 3), 2 times the control period".into(),
                "thinned".into(),
                "--whole".into(),
            ],
        ),
        (
            good.clone(),
            "physics.pole_mass_scale,gravity",
            vec![
                "`gravity` is not a fittable key of cartpole".into(),
                "physics.pole_length_scale [0.3, 3]".into(),
            ],
        ),
        (
            good.clone(),
            "physics.pole_damping",
            vec!["`physics.pole_damping` is a parameter of the physics only".into()],
        ),
    ];
    let out = dir.path().join("fit");
    std::fs::create_dir_all(&out).unwrap();
    for (log, keys, expected) in cases {
        // A stale report from an earlier fit must not survive a failed one.
        std::fs::write(out.join("index.md"), "# an earlier fit\n").unwrap();
        let mut cmd = twinlab(["identify", "cartpole", "--quiet", "--fit", keys, "--log"])
            .arg(&log)
            .arg("--out")
            .arg(&out);
        if keys == "physics.pole_damping" {
            cmd = cmd.args(["--against", "model"]);
        }
        let err = cmd.fails_with(&expected[0]);
        for e in &expected {
            assert!(err.contains(e.as_str()), "{log:?}: `{e}` not in {err}");
        }
        assert!(
            !out.join("index.md").exists(),
            "{log:?}: index.md left behind"
        );
        println!(
            "{}: {}",
            log.file_name().unwrap().to_string_lossy(),
            err.trim()
        );
    }
}

/// The ballbot's model with drives replays the motor voltages: a user's log of the planar
/// states and the controller's inputs, without them, is refused naming the column, and a
/// motor constant asked of the commanded model (which does not read it) is reported as not
/// excited, not given a number.
#[test]
fn a_ballbot_log_without_voltages_is_refused_for_the_model_with_drives() {
    let dir = tempfile::tempdir().unwrap();
    let header = "t [s],lean_x [rad],lean_x_rate [rad/s],ball_x [m],ball_vx [m/s],lean_y \
        [rad],lean_y_rate [rad/s],ball_y [m],ball_vy [m/s],wheel_1_ref [rad/s],wheel_2_ref \
        [rad/s],wheel_3_ref [rad/s],a1_ref [m/s²],a2_ref [m/s²]";
    let rows: Vec<String> = (0..400)
        .map(|k| {
            let t = k as f64 * 0.00125;
            format!("{t},{},0,0,0,0,0,0,0,0,0,0,0,0", 0.01 * (t * 3.0).sin())
        })
        .collect();
    let log = dir.path().join("user.csv");
    std::fs::write(&log, format!("{header}\n{}\n", rows.join("\n"))).unwrap();
    let run = |model: &str| {
        twinlab(["identify", "ballbot", "--quiet", "--against", "model"])
            .args(["--set", &format!("model={model}"), "--duration", "0.5"])
            .args(["--fit", "physics.torque_constant_scale", "--log"])
            .arg(&log)
            .arg("--out")
            .arg(dir.path().join(model))
    };
    let err = run("drives").fails_with("no column `voltage_1`");
    assert!(err.contains("user.csv"), "{err}");
    let o = run("commanded").ok();
    let out = String::from_utf8_lossy(&o.stdout);
    let report = std::fs::read_to_string(dir.path().join("commanded/index.md")).unwrap();
    assert!(report.contains("does not excite it"), "{out}\n{report}");
}

#[test]
fn a_vehicle_log_that_does_not_start_at_rest_is_refused_naming_the_input() {
    // The car's physics replays only from rest at the log's start; a log cut from a run
    // in motion has a speed command on its first row.
    let dir = tempfile::tempdir().unwrap();
    let header = "t [s],x [m],y [m],heading [rad],speed [m/s],steer [rad]";
    let rows: Vec<String> = (0..600)
        .map(|k| {
            let t = k as f64 * 0.001;
            format!("{t},{},0,0,1.5,0", 1.5 * t)
        })
        .collect();
    let log = dir.path().join("moving.csv");
    std::fs::write(&log, format!("{header}\n{}\n", rows.join("\n"))).unwrap();
    let out = dir.path().join("fit");
    let err = twinlab([
        "identify", "vehicle", "--quiet", "--fit", "friction", "--log",
    ])
    .arg(&log)
    .arg("--out")
    .arg(&out)
    .fails_with("`speed` = 1.5");
    assert!(
        err.contains("moving.csv") && err.contains("from rest"),
        "{err}"
    );
    assert!(
        !out.join("index.md").exists(),
        "no report for a refused log"
    );
}
