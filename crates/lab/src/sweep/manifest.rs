//! What a sweep (or one shard of it) wrote, beside its table: the definition, the base
//! scenario, where the numbers came from, and which points were done, failed or missing.
//! `twinlab merge` checks that shards' manifests agree before it joins their tables.

use super::axis::Axis;
use super::design::Design;
use super::shard::Shard;
use serde::{Deserialize, Serialize};
use twinlab_sim::assets::AssetRef;

/// The manifest's format version.
pub const MANIFEST_FORMAT: u32 = 1;

/// A point whose run failed, and why.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FailedPoint {
    /// The point's index in the whole sweep.
    pub point: usize,
    /// The error.
    pub error: String,
}

/// A metric without a finite value at a point that did not fail, and why.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UndefinedValue {
    /// The point's index in the whole sweep.
    pub point: usize,
    /// The metric.
    pub metric: String,
    /// Why (the robot's note for the metric).
    pub reason: String,
}

/// One sweep's or shard's manifest (`manifest.json`, or `manifest.shard-K-of-N.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// [`MANIFEST_FORMAT`].
    pub format: u32,
    /// The robot.
    pub robot: String,
    /// The swept keys, in the table's column order.
    pub axes: Vec<Axis>,
    /// How the points were chosen.
    pub design: Design,
    /// Points in the whole sweep (every shard's).
    pub total_points: usize,
    /// Which part this is.
    pub shard: Shard,
    /// The scenario every point starts from (the swept keys then set per point).
    pub base_scenario: toml::Value,
    /// The twinlab version that ran it.
    pub twinlab_version: String,
    /// The git commit it was built from.
    pub git_commit: String,
    /// The assets of the base scenario, with their SHA-256.
    pub assets: Vec<AssetRef>,
    /// Every seed that placed or drew a random number, by what it seeds.
    pub seeds: Vec<(String, u64)>,
    /// The command line of this part.
    pub command_line: Vec<String>,
    /// The machine it ran on.
    pub host: String,
    /// When it started and ended (RFC 3339, UTC).
    pub started: String,
    /// See `started`.
    pub finished: String,
    /// The table's file name, beside the manifest.
    pub table: String,
    /// The metric columns after the axes.
    pub metrics: Vec<String>,
    /// How many of this part's points were computed (failed ones included).
    pub points_done: usize,
    /// The points whose run failed (their metrics are NaN in the table).
    pub failed: Vec<FailedPoint>,
    /// Metrics written as NaN at points that did not fail, with the reason: a table never
    /// holds an infinity, and a NaN is always explained here or by `failed`.
    #[serde(default)]
    pub undefined: Vec<UndefinedValue>,
    /// This part's points that were not computed (interrupted): not in the table.
    pub missing: Vec<usize>,
    /// Whether the part stopped before all its points (then `interrupted` says why).
    pub partial: bool,
    /// The signal or reason that stopped it early.
    pub interrupted: Option<String>,
}

impl Manifest {
    /// The fields two parts of one sweep must share, with the first that differs named:
    /// robot, definition, base scenario, version, commit, assets, seeds and shard count.
    pub fn mismatch(&self, other: &Manifest) -> Option<&'static str> {
        let checks: [(&'static str, bool); 10] = [
            ("format", self.format == other.format),
            ("robot", self.robot == other.robot),
            ("axes", self.axes == other.axes),
            ("design", self.design == other.design),
            ("total_points", self.total_points == other.total_points),
            ("shard count", self.shard.count == other.shard.count),
            ("base_scenario", self.base_scenario == other.base_scenario),
            (
                "twinlab version and commit",
                self.twinlab_version == other.twinlab_version
                    && self.git_commit == other.git_commit,
            ),
            ("assets", self.assets == other.assets),
            ("seeds", self.seeds == other.seeds),
        ];
        checks.iter().find(|(_, same)| !same).map(|(name, _)| *name)
    }

    /// The manifest file name of a part: `manifest.json` for a whole sweep, else
    /// `manifest.shard-K-of-N.json`.
    pub fn file_name(shard: &Shard) -> String {
        if shard.is_whole() {
            "manifest.json".into()
        } else {
            format!("manifest.{}.json", shard.tag())
        }
    }

    /// The table file name of a part: `<robot>_sweep.csv` or `<robot>_sweep.shard-K-of-N.csv`.
    pub fn table_name(robot: &str, shard: &Shard) -> String {
        if shard.is_whole() {
            format!("{robot}_sweep.csv")
        } else {
            format!("{robot}_sweep.{}.csv", shard.tag())
        }
    }
}
