//! The binary needs no checkout: copied away from the repository and run from another
//! directory, it runs every robot from its built-in assets, and no summary it writes names
//! an absolute path.

use std::process::Command;

#[test]
fn a_binary_moved_away_runs_every_robot_and_names_no_absolute_path() {
    let dir = tempfile::tempdir().unwrap();
    let binary = dir.path().join("twinlab");
    std::fs::copy(env!("CARGO_BIN_EXE_twinlab"), &binary).unwrap();
    for robot in ["cartpole", "particle", "vehicle", "quadrotor", "ballbot"] {
        let out = Command::new(&binary)
            .args(["run", robot, "--duration", "0.5"])
            .current_dir(dir.path())
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{robot}: {stderr}");
        let summary =
            std::fs::read_to_string(dir.path().join(format!("{robot}.summary.json"))).unwrap();
        let json: serde_json::Value = serde_json::from_str(&summary).unwrap();
        let assets = json["provenance"]["assets"].as_array().unwrap();
        assert!(!assets.is_empty(), "{robot} names its assets");
        for a in assets {
            let name = a["name"].as_str().unwrap();
            assert!(name.starts_with("builtin:"), "{robot}: {name}");
            assert_eq!(a["sha256"].as_str().unwrap().len(), 64, "{robot}: {a}");
        }
        let repository = env!("CARGO_MANIFEST_DIR");
        assert!(!summary.contains(repository), "{robot} names the checkout");
        assert!(
            !summary.contains("\"/"),
            "{robot}: an absolute path in {summary}"
        );
    }
}
