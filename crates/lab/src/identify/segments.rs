//! How a log is cut for a fit: the fitted segments (multiple shooting, or one replay from
//! rest) and the held-out part.

use super::log::{Log, LogError};
use super::settings::IdentifyError;
use crate::fit_key::ReplayStart;
use crate::signal::Signal;

/// A segment of the log: samples `start..end`, replayed from `start`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Segment {
    /// Its first sample, where the replay starts.
    pub start: usize,
    /// One past its last sample.
    pub end: usize,
}

/// `range` cut into segments of `len` samples (the last one shorter), each of two samples
/// at least.
pub fn segments(range: std::ops::Range<usize>, len: usize) -> Vec<Segment> {
    let mut out = Vec::new();
    let mut a = range.start;
    while a + 1 < range.end {
        let b = (a + len).min(range.end);
        out.push(Segment { start: a, end: b });
        a = b;
    }
    out
}

/// The held-out part of a log as replays: its own segments (multiple shooting), or the
/// whole log replayed from its start and scored from `scored_from` on.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct HeldOut {
    /// The replays.
    pub segments: Vec<Segment>,
    /// The first sample scored, where the replays run through the fitted part first.
    pub scored_from: Option<usize>,
}

/// The fitted and held-out segments of a log of `n` samples whose first `n_train` are
/// fitted: segments of `seg_len` from `warm_up` on, or, for a plant that replays only from
/// rest, one fitted segment from the log's start and its continuation held out.
pub fn split(
    start: ReplayStart,
    n: usize,
    n_train: usize,
    warm_up: usize,
    seg_len: usize,
) -> (Vec<Segment>, HeldOut) {
    match start {
        ReplayStart::AnyLoggedState => (
            segments(warm_up..n_train, seg_len),
            HeldOut {
                segments: segments(n_train..n, seg_len),
                scored_from: None,
            },
        ),
        ReplayStart::Rest { .. } => (
            segments(0..n_train, n_train.max(2)),
            HeldOut {
                segments: if n_train < n {
                    vec![Segment { start: 0, end: n }]
                } else {
                    Vec::new()
                },
                scored_from: Some(n_train),
            },
        ),
    }
}

/// Refuses a log that does not start at rest for a plant that replays only from rest
/// (`inputs` names the log's input columns).
pub fn check_start(start: ReplayStart, log: &Log, inputs: &[Signal]) -> Result<(), IdentifyError> {
    if let ReplayStart::Rest { still_input, why } = start {
        let value = log.u.first().map_or(0.0, |u| u[still_input]);
        if value.abs() > 1e-9 {
            return Err(IdentifyError::Log(LogError::NotAtRest {
                path: log.source.clone(),
                time: log.t.first().copied().unwrap_or(0.0),
                column: inputs[still_input].name.to_string(),
                value,
                why: why.to_string(),
            }));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_log_is_cut_into_segments_that_share_their_ends() {
        let s = segments(2..10, 3);
        let ends: Vec<(usize, usize)> = s.iter().map(|s| (s.start, s.end)).collect();
        assert_eq!(ends, [(2, 5), (5, 8), (8, 10)]);
        assert!(segments(4..5, 3).is_empty(), "one sample is no segment");
    }

    #[test]
    fn multiple_shooting_holds_out_the_end_and_a_replay_from_rest_its_continuation() {
        let (train, test) = split(ReplayStart::AnyLoggedState, 100, 70, 10, 20);
        assert_eq!(train.first().unwrap().start, 10, "after the warm-up");
        assert_eq!(train.last().unwrap().end, 70);
        assert_eq!(test.segments.first().unwrap().start, 70);
        assert_eq!(test.scored_from, None);
        let rest = ReplayStart::Rest {
            still_input: 0,
            why: "",
        };
        let (train, test) = split(rest, 100, 70, 10, 20);
        assert_eq!(train, [Segment { start: 0, end: 70 }]);
        assert_eq!(test.segments, [Segment { start: 0, end: 100 }]);
        assert_eq!(test.scored_from, Some(70));
    }
}
