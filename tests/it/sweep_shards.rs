//! Sweeps split into shards and merged: the merged table is the unsharded one byte for
//! byte; manifests carry the provenance; merge refuses what does not fit; the scheduler's
//! environment picks the shard; SIGTERM leaves a valid partial shard.

use crate::common;

use std::path::Path;
use std::process::Output;

/// The binary with `args` in the environment `env`, its output printed.
fn twinlab(args: &[&str], env: &[(&str, &str)]) -> Output {
    let command = env
        .iter()
        .fold(common::twinlab(args), |c, (k, v)| c.env(k, v));
    let out = command.output();
    println!(
        "twinlab {}: {}{}",
        args.join(" "),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn sweep(definition: &[&str], out: &Path, extra: &[&str], env: &[(&str, &str)]) {
    let mut args = vec![
        "sweep",
        "cartpole",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(definition);
    args.extend(extra);
    assert!(twinlab(&args, env).status.success());
}

/// `twinlab merge PARTS --out OUT EXTRA…`.
fn merge(parts: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "merge",
        parts.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(extra);
    twinlab(&args, &[])
}

fn manifest(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Runs `definition` whole and in `shards` shards (into one directory), merges, and checks
/// that the merged table and figures are the whole sweep's, byte for byte.
fn merged_equals_whole(definition: &[&str], shards: usize) -> serde_json::Value {
    let dir = tempfile::tempdir().unwrap();
    let (whole, parts, merged) = (
        dir.path().join("whole"),
        dir.path().join("parts"),
        dir.path().join("merged"),
    );
    sweep(definition, &whole, &[], &[]);
    for k in 1..=shards {
        sweep(
            definition,
            &parts,
            &["--shard", &format!("{k}/{shards}")],
            &[],
        );
    }
    let m = merge(&parts, &merged, &[]);
    assert!(m.status.success());
    let mut compared = 0;
    for entry in std::fs::read_dir(&whole).unwrap() {
        let name = entry.unwrap().file_name();
        let name = name.to_str().unwrap();
        if name.ends_with(".csv") || name.ends_with(".svg") {
            let a = std::fs::read(whole.join(name)).unwrap();
            let b = std::fs::read(merged.join(name)).unwrap();
            assert!(
                a == b,
                "{name} differs between the whole and the merged sweep"
            );
            compared += 1;
        }
    }
    assert!(compared >= 1);
    let whole_manifest = manifest(&whole.join("manifest.json"));
    let merged_manifest = manifest(&merged.join("manifest.json"));
    for key in [
        "robot",
        "axes",
        "design",
        "total_points",
        "base_scenario",
        "twinlab_version",
        "git_commit",
        "assets",
        "seeds",
        "points_done",
    ] {
        assert_eq!(whole_manifest[key], merged_manifest[key], "{key}");
    }
    let part = manifest(&parts.join(format!("manifest.shard-1-of-{shards}.json")));
    assert_eq!(part["shard"]["count"], shards);
    assert_eq!(part["partial"], false);
    whole_manifest
}

#[test]
fn a_grid_merged_from_three_shards_is_the_whole_sweep() {
    let m = merged_equals_whole(
        &[
            "--over",
            "initial.theta=0..0.6:7",
            "--over",
            "initial.theta_dot=[-2, 0, 2]",
            "--duration",
            "2",
        ],
        3,
    );
    // Provenance: version, commit (captured at build time), the assets by name and hash.
    assert_eq!(m["total_points"], 21);
    assert!(m["twinlab_version"].as_str().unwrap().starts_with("0."));
    assert!(!m["git_commit"].as_str().unwrap().is_empty());
    assert_eq!(m["assets"][0]["name"], "builtin:cartpole.urdf");
    assert_eq!(m["assets"][0]["sha256"].as_str().unwrap().len(), 64);
}

#[test]
fn a_four_axis_latin_hypercube_over_the_physics_parameters_merges_too() {
    let m = merged_equals_whole(
        &[
            "--sample",
            "256",
            "--design",
            "lhs",
            "--seed",
            "7",
            "--over",
            "physics.pole_mass_scale=0.7..1.3",
            "--over",
            "physics.pole_length_scale=0.7..1.3",
            "--over",
            "physics.cart_mass_scale=0.7..1.3",
            "--over",
            "initial.theta=0..0.4",
            "--duration",
            "2",
        ],
        3,
    );
    assert_eq!(m["total_points"], 256);
    assert_eq!(m["seeds"], serde_json::json!([["design", 7]]));
}

#[test]
fn merge_lists_missing_points_and_refuses_parts_of_other_sweeps() {
    let dir = tempfile::tempdir().unwrap();
    let parts = dir.path().join("parts");
    let def = ["--over", "initial.theta=0..0.3:4", "--duration", "1"];
    sweep(&def, &parts, &["--shard", "1/2"], &[]);
    let out = dir.path().join("merged");
    let m = merge(&parts, &out, &[]);
    assert_eq!(m.status.code(), Some(1));
    let err = String::from_utf8_lossy(&m.stderr);
    assert!(err.contains("2 of 4 points are missing: 1, 3"), "{err}");
    assert!(!out.join("cartpole_sweep.csv").exists());
    let m = merge(&parts, &out, &["--allow-partial"]);
    assert!(m.status.success());
    let merged = manifest(&out.join("manifest.json"));
    assert_eq!(merged["partial"], true);
    assert_eq!(merged["missing"], serde_json::json!([1, 3]));
    // A part of another sweep (another base scenario) is refused, naming what differs.
    let other = dir.path().join("other");
    sweep(
        &["--over", "initial.theta=0..0.3:4", "--duration", "2"],
        &other,
        &["--shard", "2/2"],
        &[],
    );
    let m = twinlab(
        &["merge", parts.to_str().unwrap(), other.to_str().unwrap()],
        &[],
    );
    assert_eq!(m.status.code(), Some(1));
    let err = String::from_utf8_lossy(&m.stderr);
    assert!(
        err.contains("not parts of one sweep: their base_scenario differ"),
        "{err}"
    );
}

#[test]
fn the_scheduler_environment_picks_the_shard() {
    // Each way of choosing a shard, with the exact points it must run (point i belongs to
    // shard K of N when i mod N = K − 1): an assignment off by one runs other points, which
    // a merge of all shards would hide.
    let def = ["--over", "initial.theta=0..0.3:5", "--duration", "1"];
    let points = |dir: &Path, table: &str| -> Vec<usize> {
        let text = std::fs::read_to_string(dir.join(table)).unwrap();
        text.lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap().parse().unwrap())
            .collect()
    };
    type Case<'a> = (
        &'a str,
        Vec<&'a str>,
        Vec<(&'a str, &'a str)>,
        &'a str,
        Vec<usize>,
    );
    let cases: Vec<Case> = vec![
        (
            "--shard 2/3",
            vec!["--shard", "2/3"],
            vec![],
            "cartpole_sweep.shard-2-of-3.csv",
            vec![1, 4],
        ),
        (
            "--shard 3/3",
            vec!["--shard", "3/3"],
            vec![],
            "cartpole_sweep.shard-3-of-3.csv",
            vec![2],
        ),
        (
            "sbatch --array=1-2, task 2",
            vec![],
            vec![
                ("SLURM_ARRAY_TASK_ID", "2"),
                ("SLURM_ARRAY_TASK_MIN", "1"),
                ("SLURM_ARRAY_TASK_COUNT", "2"),
            ],
            "cartpole_sweep.shard-2-of-2.csv",
            vec![1, 3],
        ),
        (
            "sbatch --array=0-2, task 0 (no COUNT: from MIN and MAX)",
            vec![],
            vec![
                ("SLURM_ARRAY_TASK_ID", "0"),
                ("SLURM_ARRAY_TASK_MIN", "0"),
                ("SLURM_ARRAY_TASK_MAX", "2"),
            ],
            "cartpole_sweep.shard-1-of-3.csv",
            vec![0, 3],
        ),
        (
            "Kubernetes Indexed Job, index 1 of 3",
            vec![],
            vec![("JOB_COMPLETION_INDEX", "1"), ("TWINLAB_SHARDS", "3")],
            "cartpole_sweep.shard-2-of-3.csv",
            vec![1, 4],
        ),
        // `--shard` wins over the environment.
        (
            "--shard 1/1 under a Kubernetes index",
            vec!["--shard", "1/1"],
            vec![("JOB_COMPLETION_INDEX", "0"), ("TWINLAB_SHARDS", "3")],
            "cartpole_sweep.csv",
            vec![0, 1, 2, 3, 4],
        ),
    ];
    for (what, extra, env, table, expected) in cases {
        let dir = tempfile::tempdir().unwrap();
        sweep(&def, dir.path(), &extra, &env);
        assert_eq!(points(dir.path(), table), expected, "{what}");
        let manifest_name = table
            .replace("cartpole_sweep", "manifest")
            .replace(".csv", ".json");
        let m = manifest(&dir.path().join(manifest_name));
        assert_eq!(m["points_done"], expected.len(), "{what}");
    }
}

#[test]
fn sigterm_leaves_a_valid_partial_shard() {
    // 1600 points of 10 s: minutes of work, far longer than we wait; the signal goes at
    // the command's opening line, however long a loaded machine took to get there.
    let (done, missing, rows) = interrupt_a_sweep(
        &["initial.theta=0..0.6:40", "initial.theta_dot=-2..2:40"],
        &[],
    );
    assert_eq!(
        done + missing,
        800,
        "the shard's 800 points are done or listed missing"
    );
    assert_eq!(rows, 1 + done, "a header and one row per point done");
    println!("interrupted after {done} of 800 points");
    assert!(done < 800);
}

/// A signal before any point has finished: every point of 5000 simulated seconds takes
/// seconds of CPU, and the signal goes the moment the command says it starts them, so no
/// point can be done. The shard is still told apart from one that never started: a partial
/// manifest listing all its points missing, and a table with its header only.
#[test]
fn sigterm_before_the_first_point_leaves_a_partial_manifest_and_an_empty_table() {
    let (done, missing, rows) =
        interrupt_a_sweep(&["initial.theta=0..0.2:4"], &["--duration", "5000"]);
    assert_eq!((done, missing, rows), (0, 2, 1));
}

/// Runs shard 1 of 2 of a cart-pole sweep over `over`, sends SIGTERM as soon as the
/// command prints its opening line (`sweep: N of M points …`, written after the partial
/// manifest and the table's header), and checks what it left: exit code 130, a partial
/// manifest that says why, and a table that reads. Returns (points done, points listed
/// missing, lines of the table).
fn interrupt_a_sweep(over: &[&str], extra: &[&str]) -> (usize, usize, usize) {
    let dir = tempfile::tempdir().unwrap();
    let overs = over.iter().flat_map(|o| ["--over", o]);
    let command = common::twinlab(["sweep", "cartpole", "--shard", "1/2"]).args(overs);
    let mut command = command
        .args(extra)
        .arg("--out")
        .arg(dir.path())
        .into_command();
    let mut child = common::Watched::spawn(&mut command);
    child.wait_for_line("sweep: ");
    child.signal("-TERM");
    let (status, stderr) = child.finish();
    assert_eq!(status.code(), Some(130), "{stderr}");
    let m = manifest(&dir.path().join("manifest.shard-1-of-2.json"));
    assert_eq!(m["partial"], true);
    assert!(m["interrupted"].as_str().unwrap().contains("signal"), "{m}");
    let done = m["points_done"].as_u64().unwrap() as usize;
    let missing = m["missing"].as_array().unwrap().len();
    let table =
        std::fs::read_to_string(dir.path().join("cartpole_sweep.shard-1-of-2.csv")).unwrap();
    assert!(table.starts_with("point,"), "{table}");
    (done, missing, table.lines().count())
}

#[test]
fn summaries_and_manifests_name_the_seeds_they_drew_from() {
    let dir = tempfile::tempdir().unwrap();
    let summary = |robot: &str, extra: &[&str]| -> serde_json::Value {
        let rrd = dir.path().join(format!("{robot}.rrd"));
        let mut args = vec![
            "run",
            robot,
            "--duration",
            "0.2",
            "--json",
            "--out",
            rrd.to_str().unwrap(),
        ];
        args.extend(extra);
        let out = twinlab(&args, &[]);
        assert!(out.status.success());
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let q = summary("quadrotor", &["--seed", "3"]);
    assert_eq!(
        q["provenance"]["seeds"],
        serde_json::json!({"sensor noise": 3})
    );
    assert!(
        q["provenance"]["git_commit"].is_string() && q["provenance"]["twinlab_version"].is_string()
    );
    let clean = summary("quadrotor", &["--set", "sensor_noise=false"]);
    assert_eq!(clean["provenance"]["seeds"], serde_json::json!({}));
    assert_eq!(
        summary("cartpole", &[])["provenance"]["seeds"],
        serde_json::json!({})
    );
    // A sampled quadrotor sweep: the design's seed and the robot's.
    let out = dir.path().join("q");
    let args = [
        "sweep",
        "quadrotor",
        "--quiet",
        "--sample",
        "2",
        "--seed",
        "5",
        "--over",
        "latency=0..0.01",
        "--duration",
        "0.2",
        "--out",
        out.to_str().unwrap(),
    ];
    assert!(twinlab(&args, &[]).status.success());
    let m = manifest(&out.join("manifest.json"));
    assert_eq!(
        m["seeds"],
        serde_json::json!([["design", 5], ["sensor noise", 7]])
    );
}
