//! Parquet output reads back: the same numbers as the CSV, every state and input with its
//! unit, the scenario and the provenance in the schema metadata.

use crate::common::twinlab;

use arrow::array::{Array, Float64Array};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::path::Path;

/// The file's columns (name, unit, values) and its schema metadata.
type Table = (
    Vec<(String, Option<String>, Vec<Option<f64>>)>,
    std::collections::HashMap<String, String>,
);

fn read(path: &Path) -> Table {
    let builder =
        ParquetRecordBatchReaderBuilder::try_new(std::fs::File::open(path).unwrap()).unwrap();
    let schema = builder.schema().clone();
    let mut cols: Vec<(String, Option<String>, Vec<Option<f64>>)> = schema
        .fields()
        .iter()
        .map(|f| {
            (
                f.name().clone(),
                f.metadata().get("unit").cloned(),
                Vec::new(),
            )
        })
        .collect();
    for batch in builder.build().unwrap() {
        let batch = batch.unwrap();
        for (k, c) in cols.iter_mut().enumerate() {
            let a = batch
                .column(k)
                .as_any()
                .downcast_ref::<Float64Array>()
                .unwrap();
            c.2.extend((0..a.len()).map(|i| (!a.is_null(i)).then(|| a.value(i))));
        }
    }
    (cols, schema.metadata().clone())
}

/// The CSV's columns, blanks as `None`.
fn read_csv(path: &Path) -> Vec<(String, Vec<Option<f64>>)> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let mut cols: Vec<(String, Vec<Option<f64>>)> = r
        .headers()
        .unwrap()
        .iter()
        .map(|h| (h.to_string(), Vec::new()))
        .collect();
    for rec in r.records() {
        for (c, v) in cols.iter_mut().zip(rec.unwrap().iter()) {
            c.1.push(if v.is_empty() {
                None
            } else {
                Some(v.parse().unwrap())
            });
        }
    }
    cols
}

fn same_as_csv(table: &Table, csv: &Path) {
    let csv = read_csv(csv);
    assert_eq!(table.0.len(), csv.len());
    for ((name, _, values), (csv_name, csv_values)) in table.0.iter().zip(&csv) {
        assert_eq!(name, csv_name);
        assert_eq!(values.len(), csv_values.len(), "{name}");
        for (a, b) in values.iter().zip(csv_values) {
            // The CSV prints the shortest decimal that reads back as the same f64.
            assert!(
                a == b || a.zip(*b).is_some_and(|(a, b)| a.is_nan() && b.is_nan()),
                "{name}: {a:?} vs {b:?}"
            );
        }
    }
}

#[test]
fn a_run_reads_back_with_its_units_scenario_and_provenance() {
    let dir = tempfile::tempdir().unwrap();
    let (pq, csv) = (dir.path().join("run.parquet"), dir.path().join("run.csv"));
    twinlab([
        "run",
        "cartpole",
        "--duration",
        "1",
        "--set",
        "initial.theta=0.25",
        "--out",
        dir.path().join("run.rrd").to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
        "--parquet",
        pq.to_str().unwrap(),
    ])
    .ok();
    let table = read(&pq);
    same_as_csv(&table, &csv);
    let unit = |name: &str| {
        table
            .0
            .iter()
            .find(|c| c.0 == name)
            .and_then(|c| c.1.clone())
    };
    assert_eq!(unit("t").as_deref(), Some("s"));
    assert_eq!(unit("physics.pole_angle").as_deref(), Some("rad"));
    assert_eq!(unit("model.cart_velocity").as_deref(), Some("m/s"));
    assert_eq!(unit("physics.force").as_deref(), Some("N"));
    println!("{} columns, {} rows", table.0.len(), table.0[0].2.len());
    let scenario: toml::Value = toml::from_str(&table.1["twinlab.scenario"]).unwrap();
    assert_eq!(scenario["initial"]["theta"].as_float(), Some(0.25));
    let provenance: serde_json::Value =
        serde_json::from_str(&table.1["twinlab.provenance"]).unwrap();
    assert!(provenance["git_commit"].is_string() && provenance["twinlab_version"].is_string());
}

#[test]
fn a_sweep_table_reads_back_with_its_manifest() {
    let dir = tempfile::tempdir().unwrap();
    twinlab([
        "sweep",
        "cartpole",
        "--over",
        "initial.theta=0..0.3:4",
        "--over",
        "initial.theta_dot=[-1, 1]",
        "--duration",
        "1",
        "--format",
        "parquet",
        "--quiet",
        "--out",
        dir.path().to_str().unwrap(),
    ])
    .ok();
    let table = read(&dir.path().join("cartpole_sweep.parquet"));
    same_as_csv(&table, &dir.path().join("cartpole_sweep.csv"));
    let manifest: serde_json::Value = serde_json::from_str(&table.1["twinlab.manifest"]).unwrap();
    assert_eq!(manifest["total_points"], 8);
    assert_eq!(manifest["robot"], "cartpole");
}

/// Every state and input column of every plant, for every robot, carries the unit its
/// summary's `signals` gives that signal (the cart-pole test above checks four by name).
#[test]
fn every_state_and_input_column_of_every_robot_has_its_unit() {
    let dir = tempfile::tempdir().unwrap();
    for robot in ["cartpole", "particle", "vehicle", "quadrotor", "ballbot"] {
        let pq = dir.path().join(format!("{robot}.parquet"));
        let rrd = dir.path().join(format!("{robot}.rrd"));
        twinlab([
            "run",
            robot,
            "--duration",
            "0.05",
            "--out",
            rrd.to_str().unwrap(),
            "--parquet",
            pq.to_str().unwrap(),
        ])
        .ok();
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(rrd.with_extension("summary.json")).unwrap(),
        )
        .unwrap();
        let (columns, _) = read(&pq);
        let mut checked = 0;
        for kind in ["states", "inputs"] {
            for signal in summary["signals"][kind].as_array().unwrap() {
                let (name, unit) = (
                    signal["name"].as_str().unwrap(),
                    signal["unit"].as_str().unwrap(),
                );
                let matching: Vec<_> = columns
                    .iter()
                    .filter(|c| c.0.split_once('.').is_some_and(|(_, s)| s == name))
                    .collect();
                assert!(
                    !matching.is_empty(),
                    "{robot}: no column for {kind} `{name}`"
                );
                for c in matching {
                    assert_eq!(c.1.as_deref(), Some(unit), "{robot}: column {}", c.0);
                    checked += 1;
                }
            }
        }
        println!("{robot}: {checked} state and input columns with their units");
    }
}
