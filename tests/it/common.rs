//! What the integration tests share: the `twinlab` binary run with its arguments and its
//! outcome asserted, a CSV column, signals to a child process and FIFOs.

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

/// The `twinlab` binary about to run with `args`: a [`Command`] to add to (paths, an
/// environment), run by [`Twinlab::output`], [`Twinlab::ok`] or [`Twinlab::fails_with`].
pub struct Twinlab {
    command: Command,
    shown: String,
}

/// The `twinlab` binary with `args`.
pub fn twinlab<S: AsRef<std::ffi::OsStr>>(args: impl IntoIterator<Item = S>) -> Twinlab {
    let mut command = Command::new(env!("CARGO_BIN_EXE_twinlab"));
    let mut shown = String::from("twinlab");
    for a in args {
        shown.push(' ');
        shown.push_str(&a.as_ref().to_string_lossy());
        command.arg(a);
    }
    Twinlab { command, shown }
}

impl Twinlab {
    /// One more argument (a path, say).
    pub fn arg(mut self, arg: impl AsRef<std::ffi::OsStr>) -> Self {
        self.shown.push(' ');
        self.shown.push_str(&arg.as_ref().to_string_lossy());
        self.command.arg(arg);
        self
    }

    /// More arguments.
    pub fn args<S: AsRef<std::ffi::OsStr>>(mut self, args: impl IntoIterator<Item = S>) -> Self {
        for a in args {
            self = self.arg(a);
        }
        self
    }

    /// An environment variable for the process.
    pub fn env(mut self, key: &str, value: &str) -> Self {
        self.command.env(key, value);
        self
    }

    /// The command, to spawn it another way.
    pub fn into_command(self) -> Command {
        self.command
    }

    /// Runs it to its end, whatever its status.
    pub fn output(mut self) -> std::process::Output {
        self.command.output().expect("the twinlab binary runs")
    }

    /// Runs it and asserts that it succeeded (its stderr in the message if not).
    pub fn ok(self) -> std::process::Output {
        let shown = self.shown.clone();
        let out = self.output();
        assert!(
            out.status.success(),
            "{shown}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        out
    }

    /// Runs it and asserts that it failed without a panic, saying `text` on stderr: its
    /// stderr.
    pub fn fails_with(self, text: &str) -> String {
        self.refused(None, text)
    }

    /// Runs it and asserts that it failed without a panic: its stderr.
    pub fn fails(self) -> String {
        self.refused(None, "")
    }

    /// [`Twinlab::fails_with`], and with exit code `code`.
    pub fn exits_with(self, code: i32, text: &str) -> String {
        self.refused(Some(code), text)
    }

    fn refused(self, code: Option<i32>, text: &str) -> String {
        let shown = self.shown.clone();
        let out = self.output();
        let stderr = String::from_utf8_lossy(&out.stderr).to_string();
        assert!(!out.status.success(), "{shown}: accepted\n{stderr}");
        if let Some(code) = code {
            assert_eq!(out.status.code(), Some(code), "{shown}: {stderr}");
        }
        assert!(!stderr.contains("panicked"), "{shown}: {stderr}");
        assert!(stderr.contains(text), "{shown}: `{text}` not in {stderr}");
        stderr
    }
}

/// The values of column `name` of the CSV at `path` (NaN where a cell is not a number).
pub fn csv_column(path: &Path, name: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(path).expect("the CSV is readable");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let i = header
        .iter()
        .position(|h| *h == name)
        .unwrap_or_else(|| panic!("{}: no column `{name}` in {header:?}", path.display()));
    lines
        .map(|l| {
            l.split(',')
                .nth(i)
                .and_then(|c| c.parse().ok())
                .unwrap_or(f64::NAN)
        })
        .collect()
}
