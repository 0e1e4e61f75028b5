//! Helpers the integration tests share: signals to a child process and FIFOs.
// Each test binary compiles this module on its own and uses only some of it.
#![allow(dead_code)]

use std::path::Path;
use std::process::{Child, Command};

/// Sends `signal` (`-INT`, `-TERM`) to `child` with `kill`.
pub fn send_signal(child: &Child, signal: &str) {
    let status = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(status.success(), "kill {signal} {}", child.id());
}

/// Makes a FIFO at `path` with `mkfifo`.
pub fn make_fifo(path: &Path) {
    let status = Command::new("mkfifo")
        .arg(path)
        .status()
        .expect("mkfifo runs");
    assert!(status.success(), "mkfifo {}", path.display());
}

/// A child process whose stderr is read line by line as it runs, so that a test can act at
/// a moment the process itself reports (a line it prints) rather than after a sleep, which
/// a loaded machine can make too short.
pub struct Watched {
    /// The process.
    pub child: Child,
    lines: std::sync::mpsc::Receiver<String>,
    /// Every stderr line received so far.
    pub stderr: Vec<String>,
}

impl Watched {
    /// Spawns `command` with stderr piped (stdout discarded).
    pub fn spawn(command: &mut Command) -> Self {
        let mut child = command
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("the command starts");
        let stderr = child.stderr.take().expect("stderr is piped");
        let (send, lines) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            use std::io::BufRead;
            for line in std::io::BufReader::new(stderr).lines() {
                let Ok(line) = line else { break };
                if send.send(line).is_err() {
                    break;
                }
            }
        });
        Self {
            child,
            lines,
            stderr: Vec::new(),
        }
    }

    /// Waits for a stderr line starting with `prefix` and returns it. Panics, naming what
    /// was printed, if the process ends first or nothing comes within ten minutes (a bound
    /// for a hung process only: the lines waited for come within seconds).
    pub fn wait_for_line(&mut self, prefix: &str) -> String {
        loop {
            match self.lines.recv_timeout(std::time::Duration::from_secs(600)) {
                Ok(line) => {
                    self.stderr.push(line.clone());
                    if line.starts_with(prefix) {
                        return line;
                    }
                }
                Err(e) => {
                    let _ = self.child.kill();
                    panic!("no stderr line `{prefix}…` ({e}); got {:?}", self.stderr);
                }
            }
        }
    }

    /// Sends `signal` to the process.
    pub fn signal(&self, signal: &str) {
        send_signal(&self.child, signal);
    }

    /// Waits for the process to end: its status and its whole stderr.
    pub fn finish(mut self) -> (std::process::ExitStatus, String) {
        let status = self.child.wait().expect("the process is waited for");
        // The reader thread ends with the pipe: collect what it still holds.
        self.stderr.extend(self.lines.iter());
        (status, self.stderr.join("\n"))
    }
}

/// Waits until `child` sleeps in the kernel's FIFO open (`/proc/PID/wchan` reads
/// `wait_for_partner`, the function `open` waits in for the FIFO's other end): the moment a
/// test wants to signal a process blocked there. Panics if the process ends first; gives up after a
/// minute with a message naming what the kernel said.
pub fn wait_until_blocked_on_a_fifo(child: &Child) {
    let pid = child.id();
    let started = std::time::Instant::now();
    let mut last = String::new();
    while started.elapsed() < std::time::Duration::from_secs(60) {
        let Ok(wchan) = std::fs::read_to_string(format!("/proc/{pid}/wchan")) else {
            panic!("process {pid} ended before blocking on the FIFO");
        };
        if wchan.contains("wait_for_partner") || wchan.contains("fifo") {
            return;
        }
        last = wchan;
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    panic!("process {pid} not blocked on a FIFO after 60 s (wchan: {last:?})");
}

/// Runs the twinlab binary with `args`, asserts it succeeded (printing its stderr if not),
/// and returns its output.
pub fn twinlab_ok(args: &[&str]) -> std::process::Output {
    let out = Command::new(env!("CARGO_BIN_EXE_twinlab"))
        .args(args)
        .output()
        .expect("the twinlab binary runs");
    assert!(
        out.status.success(),
        "twinlab {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}
