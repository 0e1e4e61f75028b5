//! Log formats as plug-ins: a [`LogFormat`] turns a file into what it holds, the robot's
//! own signals ([`Log`], replayed against the twin) or a flight controller's topics
//! ([`Topics`], fitted by the equation error of a model the robot offers for that format,
//! [`LogFit`]).
//!
//! The lab reads twinlab's and a user's CSV ([`Csv`]), Parquet ([`Parquet`]) and PX4's ULog
//! ([`Ulog`]). A robot adds a format by offering a fit of it
//! ([`crate::capabilities::Fitting::log_fits`]): the fit names its format, and the format
//! is tried before the built-in ones.

mod csv;
mod format;
mod parquet;
mod table;
pub mod topics;
mod ulog;

pub use self::csv::Csv;
pub use self::parquet::Parquet;
pub use self::ulog::Ulog;
pub use format::{LogContents, LogFit, LogFormat, Signals};
pub use topics::{Topic, Topics};

use std::path::Path;

/// The formats every lab reads, after a robot's own: PX4 ULog, Parquet, then CSV (which
/// claims any file the others do not).
pub const BUILT_IN: [&dyn LogFormat; 3] = [&Ulog, &Parquet, &Csv];

/// The first bytes of the file at `path` (fewer, or none, for a short or unreadable file:
/// the format's reader then names the problem).
pub fn head_of(path: &Path) -> Vec<u8> {
    use std::io::Read;
    let mut head = Vec::with_capacity(16);
    if let Ok(f) = std::fs::File::open(path) {
        let _ = f.take(16).read_to_end(&mut head);
    }
    head
}

/// The format of the file at `path`: the first of `own` (a robot's) and then
/// [`BUILT_IN`] that claims it.
pub fn detect<'a>(path: &Path, own: &[&'a dyn LogFormat]) -> &'a dyn LogFormat {
    let head = head_of(path);
    own.iter()
        .copied()
        .chain(BUILT_IN)
        .find(|f| f.claims(path, &head))
        .unwrap_or(&Csv)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_are_told_apart_by_their_first_bytes_and_a_ulog_by_its_name_too() {
        let dir = tempfile::tempdir().unwrap();
        let write = |name: &str, bytes: &[u8]| {
            let p = dir.path().join(name);
            std::fs::write(&p, bytes).unwrap();
            p
        };
        let parquet = write("table.csv", b"PAR1 and the rest");
        let ulog = write("flight.bin", b"ULog\x01\x12\x35 and the rest");
        let named = write("flight.ulg", b"not a ULog at all");
        let csv = write("log.txt", b"t,x\n0,1\n");
        assert_eq!(detect(&parquet, &[]).name(), "Parquet");
        assert_eq!(detect(&ulog, &[]).name(), "PX4 ULog");
        assert_eq!(detect(&named, &[]).name(), "PX4 ULog", "by its extension");
        assert_eq!(detect(&csv, &[]).name(), "CSV");
        assert_eq!(detect(&dir.path().join("missing"), &[]).name(), "CSV");
    }
}
