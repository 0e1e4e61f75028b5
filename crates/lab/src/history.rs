//! How much of a run's past its members keep in memory, so that memory stays flat in the
//! run's duration: every tick up to a bound, then every second one, and so on.
//!
//! A run of `n` control ticks under [`History::Bounded`] with bound `max` keeps every tick
//! while `n ≤ max`. Past that, whenever `max` samples are held, every second one is dropped
//! and the stride between kept ticks doubles, so that between `max / 2` and `max` samples are
//! held at any time, evenly spaced by the current stride, plus the run's last tick.

/// Which ticks a run keeps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum History {
    /// Only the latest tick (benchmarks: nothing is read afterwards but the final state).
    Latest,
    /// At most `max` ticks, thinned by halving as the module says (`max` at least 2).
    Bounded {
        /// The most samples held at once.
        max: usize,
    },
    /// Every tick, however long the run (memory grows with its duration).
    Whole,
}

/// The bound a run keeps by default: 131,072 control ticks (2¹⁷), 22 min of a cart-pole
/// at 100 Hz, 2.7 min of the ballbot at 800 Hz. Every run the lab's validation and sweeps
/// make is shorter, so they keep every tick.
pub const DEFAULT_KEPT_TICKS: usize = 1 << 17;

impl Default for History {
    fn default() -> Self {
        History::Bounded {
            max: DEFAULT_KEPT_TICKS,
        }
    }
}

/// What to do with one tick's sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Keep {
    /// Leave it out.
    Skip,
    /// Append it.
    Push,
    /// Drop every second sample held (the first, the third, … stay), then append it.
    HalveThenPush,
    /// Clear what is held, then append it.
    ReplaceAll,
}

impl Keep {
    /// Applies the decision to one series, appending `sample` unless it is skipped.
    pub fn apply<T>(self, series: &mut Vec<T>, sample: T) {
        if self != Keep::Skip {
            self.make_room(series);
            series.push(sample);
        }
    }
    /// Makes room in `series` as the decision says (halving or clearing it), without
    /// appending.
    pub fn make_room<T>(self, series: &mut Vec<T>) {
        match self {
            Keep::HalveThenPush => halve(series),
            Keep::ReplaceAll => series.clear(),
            Keep::Skip | Keep::Push => {}
        }
    }
    /// How many samples a series of `len` holds after [`Keep::make_room`].
    pub fn len_after_room(self, len: usize) -> usize {
        match self {
            Keep::HalveThenPush => len.div_ceil(2),
            Keep::ReplaceAll => 0,
            Keep::Skip | Keep::Push => len,
        }
    }
}

/// Keeps the samples at even positions: `[a, b, c, d, e]` becomes `[a, c, e]`.
fn halve<T>(series: &mut Vec<T>) {
    let mut position = 0;
    series.retain(|_| {
        let keep = position % 2 == 0;
        position += 1;
        keep
    });
}

/// The decisions of one run, tick after tick.
#[derive(Clone, Debug)]
pub struct Thinning {
    history: History,
    stride: usize,
    held: usize,
    last_off_grid: bool,
}

impl Thinning {
    /// The decisions for a run under `history`.
    pub fn new(history: History) -> Self {
        Self {
            history,
            stride: 1,
            held: 0,
            last_off_grid: false,
        }
    }

    /// The decision for control tick `step` (taken in order from 0); `last` marks the run's
    /// final tick, which is kept whatever the stride.
    pub fn admit(&mut self, step: usize, last: bool) -> Keep {
        let max = match self.history {
            History::Latest => return Keep::ReplaceAll,
            History::Whole => return Keep::Push,
            // Even, so that the tick that finds the store full is on the coarser grid too.
            History::Bounded { max } => max.max(2).next_multiple_of(2),
        };
        let on_grid = step.is_multiple_of(self.stride);
        if !on_grid && !last {
            return Keep::Skip;
        }
        self.last_off_grid = !on_grid;
        if self.held < max {
            self.held += 1;
            return Keep::Push;
        }
        // Full, at tick `max · stride` (or at the run's last tick): the samples at
        // 0, 2·stride, 4·stride, … stay, and this one joins them.
        self.stride *= 2;
        self.held = max / 2 + 1;
        Keep::HalveThenPush
    }

    /// The stride between kept ticks now (1 while every tick is kept).
    pub fn stride(&self) -> usize {
        self.stride
    }

    /// Whether the last kept tick lies off the stride's grid (the run's final tick).
    pub fn last_off_grid(&self) -> bool {
        self.last_off_grid
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The ticks kept of a run of `ticks + 1` samples under the bound `max`, with the
    /// decisions applied to the tick numbers themselves.
    fn kept(max: usize, ticks: usize) -> (Vec<usize>, Thinning) {
        let mut thinning = Thinning::new(History::Bounded { max });
        let mut series = Vec::new();
        for step in 0..=ticks {
            thinning.admit(step, step == ticks).apply(&mut series, step);
        }
        (series, thinning)
    }

    #[test]
    fn a_run_within_the_bound_keeps_every_tick() {
        let (series, thinning) = kept(8, 7);
        assert_eq!(series, (0..=7).collect::<Vec<_>>());
        assert_eq!(thinning.stride(), 1);
        assert!(!thinning.last_off_grid());
    }

    #[test]
    fn a_longer_run_keeps_an_even_grid_within_the_bound_and_its_last_tick() {
        for ticks in 8..200 {
            let (series, thinning) = kept(8, ticks);
            let stride = thinning.stride();
            assert!(series.len() <= 8, "{ticks} ticks: {} held", series.len());
            assert!(series.len() > 8 / 2, "{ticks} ticks: {} held", series.len());
            assert_eq!(*series.last().unwrap(), ticks, "the last tick is kept");
            // Every kept tick but the last is on the grid, and no grid tick is missing.
            let grid: Vec<usize> = (0..=ticks).step_by(stride).collect();
            let body = &series[..series.len() - usize::from(thinning.last_off_grid())];
            assert_eq!(body, grid.as_slice(), "{ticks} ticks, stride {stride}");
        }
    }

    #[test]
    fn the_latest_history_holds_one_sample() {
        let mut thinning = Thinning::new(History::Latest);
        let mut series = Vec::new();
        for step in 0..10 {
            thinning.admit(step, step == 9).apply(&mut series, step);
        }
        assert_eq!(series, [9]);
    }

    #[test]
    fn the_whole_history_keeps_every_tick_past_any_bound() {
        let mut thinning = Thinning::new(History::Whole);
        let mut series = Vec::new();
        let ticks = 3 * DEFAULT_KEPT_TICKS;
        for step in 0..=ticks {
            thinning.admit(step, step == ticks).apply(&mut series, step);
        }
        assert_eq!(series.len(), ticks + 1);
        assert!(series.iter().enumerate().all(|(k, s)| k == *s));
        assert_eq!(thinning.stride(), 1);
    }

    #[test]
    fn halving_keeps_the_even_positions() {
        let mut v = vec!['a', 'b', 'c', 'd', 'e'];
        Keep::HalveThenPush.apply(&mut v, 'f');
        assert_eq!(v, ['a', 'c', 'e', 'f']);
    }
}
