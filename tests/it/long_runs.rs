//! A run longer than the history's bound keeps its memory flat by thinning what it holds
//! (every second tick, then every fourth, …, plus the last); what it keeps is exactly what
//! an unthinned run computes at those ticks. The peak memory itself is measured by
//! `bench/run_memory.sh`, not here.

use twinlab::lab::history::DEFAULT_KEPT_TICKS;
use twinlab::lab::outputs::Column;
use twinlab::lab::scenario::apply_override_value;
use twinlab::robots::registry::robot;

/// The particle's run over `duration` s (1 kHz control), without a recording.
fn particle(duration: f64) -> twinlab::lab::outputs::RunOutput {
    let r = robot("particle").unwrap();
    let sc = apply_override_value(&r.default_scenario(), &format!("duration={duration}")).unwrap();
    r.run(&sc, None).unwrap()
}

fn column<'a>(series: &'a [Column], name: &str) -> &'a [f64] {
    &series.iter().find(|c| c.name == name).unwrap().values
}

#[test]
fn a_run_past_the_bound_keeps_every_second_tick_as_an_unthinned_run_computed_it() {
    // 140 s at 1 kHz is 140,001 ticks, past the bound of 131,072 but short of twice it:
    // one halving, a stride of 2. 100 s (100,001 ticks) stays within the bound.
    let long_ticks = 140_000;
    assert!(long_ticks + 1 > DEFAULT_KEPT_TICKS && long_ticks < 2 * DEFAULT_KEPT_TICKS);
    let long = particle(140.0);
    let short = particle(100.0);
    assert_eq!(long.json["thinned"]["every"], 2, "{}", long.json);
    assert!(
        short.json.get("thinned").is_none(),
        "the short run keeps every tick"
    );

    let (t_long, t_short) = (column(&long.series, "t"), column(&short.series, "t"));
    assert_eq!(t_short.len(), 100_001);
    // Every even tick, ending on the last (140,000 is even: no extra sample).
    assert_eq!(t_long.len(), long_ticks / 2 + 1);
    assert_eq!(*t_long.last().unwrap(), 140.0);
    for name in long.series.iter().map(|c| c.name.as_str()) {
        let (a, b) = (column(&long.series, name), column(&short.series, name));
        assert_eq!(a.len(), t_long.len(), "{name}: aligned with t");
        // The same deterministic computation: bit for bit at every kept tick up to 100 s.
        for (k, v) in a.iter().take(50_001).enumerate() {
            assert_eq!(
                v.to_bits(),
                b[2 * k].to_bits(),
                "{name} at kept sample {k} (t = {} s)",
                t_long[k]
            );
        }
    }
}

/// `twinlab run --whole` keeps every tick past the bound: its CSV has all 140,001 rows,
/// where the same run without it has every second one.
#[test]
fn a_whole_run_past_the_bound_writes_every_tick() {
    let dir = tempfile::tempdir().unwrap();
    let rows = |whole: bool| {
        let csv = dir.path().join(format!("whole_{whole}.csv"));
        let mut cmd = crate::common::twinlab(["run", "particle", "--duration", "140", "--csv"])
            .arg(&csv)
            .arg("--out")
            .arg(dir.path().join("run.rrd"));
        if whole {
            cmd = cmd.arg("--whole");
        }
        cmd.ok();
        crate::common::csv_column(&csv, "t")
    };
    let whole = rows(true);
    assert_eq!(whole.len(), 140_001);
    assert!(whole.windows(2).all(|w| (w[1] - w[0] - 1e-3).abs() < 1e-9));
    assert_eq!(rows(false).len(), 70_001);
}
