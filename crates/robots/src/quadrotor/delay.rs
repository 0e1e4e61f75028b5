//! Command latency: rotor commands reach the motors a fixed time after they are sent.

use std::collections::VecDeque;

/// A queue that releases each command `latency` seconds after it was sent, counted in
/// physics steps.
#[derive(Clone, Debug)]
pub struct CommandDelay {
    steps: u64,
    now: u64,
    queue: VecDeque<(u64, [f64; 4])>,
    current: [f64; 4],
}

impl CommandDelay {
    /// A delay of `latency` seconds at physics step `dt`, holding `initial` until the first
    /// command arrives.
    pub fn new(latency: f64, dt: f64, initial: [f64; 4]) -> Self {
        Self {
            steps: (latency / dt).round().max(0.0) as u64,
            now: 0,
            queue: VecDeque::new(),
            current: initial,
        }
    }

    /// Sends a command now.
    pub fn send(&mut self, command: [f64; 4]) {
        self.queue.push_back((self.now + self.steps, command));
    }

    /// Advances one physics step and returns the command in force during it.
    pub fn tick(&mut self) -> [f64; 4] {
        while let Some(&(due, c)) = self.queue.front() {
            if due > self.now {
                break;
            }
            self.current = c;
            self.queue.pop_front();
        }
        self.now += 1;
        self.current
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commands_arrive_after_the_latency() {
        let mut d = CommandDelay::new(0.003, 0.001, [0.0; 4]);
        d.send([1.0; 4]);
        let seen: Vec<f64> = (0..5).map(|_| d.tick()[0]).collect();
        assert_eq!(seen, vec![0.0, 0.0, 0.0, 1.0, 1.0]);
        let mut z = CommandDelay::new(0.0, 0.001, [0.0; 4]);
        z.send([2.0; 4]);
        assert_eq!(z.tick()[0], 2.0, "no latency: effective at once");
    }
}
