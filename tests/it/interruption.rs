//! Interruption: SIGINT or SIGTERM during a long run stops it at the next control tick and
//! leaves the recording, the summary and the CSV written and readable; the command says
//! so and exits with 130.

use crate::common::{self, twinlab, Watched};
use std::time::{Duration, Instant};
use twinlab::record::read_back;

fn interrupt_a_long_run(signal: &str) {
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("long.rrd");
    let csv = dir.path().join("long.csv");
    // 3000 s of simulated cart-pole: minutes of wall time, far longer than we wait. The
    // signal goes as soon as the command says it is running (`run: …` on stderr): from that
    // line on the stop is graceful however early it comes, on a machine however loaded.
    let run = twinlab(["run", "cartpole", "--duration", "3000", "--out"]).arg(&rrd);
    let mut child = Watched::spawn(&mut run.arg("--csv").arg(&csv).into_command());
    child.wait_for_line("run: cartpole");
    let started = Instant::now();
    child.signal(signal);
    let (status, stderr) = child.finish();
    println!(
        "{signal}: stopped {:.2} s after the signal; stderr: {stderr}",
        started.elapsed().as_secs_f64()
    );
    assert_eq!(status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("interrupted"), "{stderr}");
    // Everything up to the stop is on disk and reads back.
    let contents = read_back(&rrd).expect("the recording reads back");
    let rows = std::fs::read_to_string(&csv).unwrap().lines().count();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(rrd.with_extension("summary.json")).unwrap())
            .unwrap();
    println!(
        "recording: {} entities; CSV: {rows} lines",
        contents.rows.len()
    );
    assert!(!contents.rows.is_empty());
    // The header and at least the initial state, and fewer rows than the 3000 s at 100 Hz
    // a full run would give.
    assert!((2..300_000).contains(&rows), "{rows}");
    assert_eq!(summary["robot"], "cartpole");
    assert!(summary["interrupted"]["at"].as_f64().is_some(), "{summary}");
}

#[test]
fn sigint_leaves_the_recording_and_csv_readable() {
    interrupt_a_long_run("-INT");
}

#[test]
fn sigterm_does_too() {
    interrupt_a_long_run("-TERM");
}

/// A signal that arrives while twinlab is still opening its input (here a FIFO nobody
/// writes to, where `open` blocks) ends the process at once: no simulation is running, so
/// there is nothing to stop gracefully and nothing to lose.
#[test]
fn a_signal_while_blocked_on_a_fifo_exits_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("scenario.toml");
    common::make_fifo(&fifo);
    let child = twinlab(["run", "cartpole", "--scenario"])
        .arg(&fifo)
        .into_command()
        .current_dir(dir.path())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Signal once the process is blocked in `open` (its handler is installed before it
    // reads any input), however long a loaded machine takes to get it there.
    common::wait_until_blocked_on_a_fifo(&child);
    let started = Instant::now();
    common::send_signal(&child, "-TERM");
    let out = child.wait_with_output().unwrap();
    let waited = started.elapsed().as_secs_f64();
    println!("exited {waited:.3} s after SIGTERM with {:?}", out.status);
    assert_eq!(out.status.code(), Some(130));
    // "At once": well under the second a user would notice (it is milliseconds).
    assert!(waited < 1.0, "{waited}");
}

/// A second Ctrl-C ends the process at once even when the graceful stop after the first is
/// stuck: here it writes its CSV into a FIFO nobody reads, where `open` blocks for ever.
#[test]
fn a_second_signal_exits_at_once_when_the_graceful_stop_is_stuck() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("series.csv");
    common::make_fifo(&fifo);
    let run = twinlab(["run", "cartpole", "--duration", "3000", "--csv"]).arg(&fifo);
    let mut watched = Watched::spawn(run.into_command().current_dir(dir.path()));
    watched.wait_for_line("run: cartpole");
    watched.signal("-INT");
    // The run stops at its next tick and writes its outputs until it blocks on the FIFO.
    common::wait_until_blocked_on_a_fifo(&watched.child);
    let child = &mut watched.child;
    assert!(child.try_wait().unwrap().is_none(), "blocked on the FIFO");
    let started = Instant::now();
    common::send_signal(child, "-INT");
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if started.elapsed() > Duration::from_secs(5) {
            let _ = child.kill();
            panic!("still running 5 s after the second signal");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    println!(
        "exited {:.3} s after the second signal",
        started.elapsed().as_secs_f64()
    );
    assert_eq!(status.code(), Some(130));
}

/// `validate` stopped by a signal as soon as it reports that it started: the robot it was
/// on finishes its section with its runs cut short, the report says so, and the command
/// exits with 130.
#[test]
fn sigterm_during_validate_leaves_a_report_that_says_it_was_interrupted() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let mut child = Watched::spawn(
        &mut twinlab(["validate", "all", "--out"])
            .arg(&out)
            .into_command(),
    );
    child.wait_for_line("validate: ");
    child.signal("-TERM");
    let (status, stderr) = child.finish();
    assert_eq!(status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("interrupted"), "{stderr}");
    let index = std::fs::read_to_string(out.join("index.md")).expect("a partial index.md");
    println!("{}", index.lines().take(12).collect::<Vec<_>>().join("\n"));
    assert!(index.to_lowercase().contains("interrupted"), "{index}");
}
