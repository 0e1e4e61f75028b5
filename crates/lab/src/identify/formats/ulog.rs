//! PX4's ULog, read by `px4-ulog` (the PX4 project's own parser): topics come back as
//! flattened fields (`control[0]`, `accelerometer_m_s2[2]`), each topic's first instance.

use super::format::{LogContents, LogFormat, Signals};
use super::topics::{Topic, Topics};
use crate::identify::log::LogError;
use px4_ulog::full_parser::{read_file, SomeVec};
use std::path::Path;

/// "ULog" then 0x01 0x12 0x35: the file magic.
const MAGIC: &[u8] = b"ULog\x01\x12\x35";

/// A PX4 flight log (`.ulg`).
pub struct Ulog;

fn as_f64(v: &SomeVec) -> Vec<f64> {
    match v {
        SomeVec::Int8(x) => x.iter().map(|a| *a as f64).collect(),
        SomeVec::UInt8(x) => x.iter().map(|a| *a as f64).collect(),
        SomeVec::Int16(x) => x.iter().map(|a| *a as f64).collect(),
        SomeVec::UInt16(x) => x.iter().map(|a| *a as f64).collect(),
        SomeVec::Int32(x) => x.iter().map(|a| *a as f64).collect(),
        SomeVec::UInt32(x) => x.iter().map(|a| *a as f64).collect(),
        SomeVec::Int64(x) => x.iter().map(|a| *a as f64).collect(),
        SomeVec::UInt64(x) => x.iter().map(|a| *a as f64).collect(),
        SomeVec::Float(x) => x.iter().map(|a| *a as f64).collect(),
        SomeVec::Double(x) => x.clone(),
        SomeVec::Bool(x) => x.iter().map(|a| f64::from(u8::from(*a))).collect(),
        SomeVec::Char(x) => x.iter().map(|a| *a as u32 as f64).collect(),
    }
}

impl LogFormat for Ulog {
    fn name(&self) -> &'static str {
        "PX4 ULog"
    }
    /// A file named `.ulg`, or one that starts with the ULog magic.
    fn claims(&self, path: &Path, head: &[u8]) -> bool {
        head.starts_with(MAGIC)
            || path
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("ulg"))
    }
    fn replays(&self) -> bool {
        false
    }
    fn read(&self, path: &Path, _signals: &Signals<'_>) -> Result<LogContents, LogError> {
        let unreadable = LogError::reading(path);
        let read = |message: String| unreadable(format!("not a readable ULog: {message}"));
        let text = path
            .to_str()
            .ok_or_else(|| read("the path is not UTF-8".into()))?;
        let header = std::fs::read(path).map_err(|e| read(e.to_string()))?;
        if header.len() < 16 || !header.starts_with(MAGIC) {
            return Err(read(
                "the file does not start with the ULog magic bytes".into(),
            ));
        }
        // The parser panics on some malformed files; a bad log must be an error.
        let parsed = std::panic::catch_unwind(|| read_file(text))
            .map_err(|_| read("the parser failed on a malformed message".into()))?
            .map_err(|e| read(e.to_string()))?;
        let topics = parsed
            .messages
            .into_iter()
            .filter_map(|(name, instances)| {
                // The first instance of each topic (multi-id 0 where there are several).
                let mut ids: Vec<_> = instances.into_iter().collect();
                ids.sort_by_key(|(id, _)| format!("{id:?}"));
                let (_, fields) = ids.into_iter().next()?;
                let fields = fields.iter().map(|(k, v)| (k.clone(), as_f64(v))).collect();
                Some((name, Topic { fields }))
            })
            .collect();
        Ok(LogContents::Topics(Topics {
            source: path.to_path_buf(),
            format: self.name(),
            clock: ("timestamp", 1e-6),
            topics,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A file named `.ulg` that is not a ULog is an error naming it; one with the magic and
    /// nothing after it reads as a log without topics, whose first use names the file and
    /// the missing topic. Neither panics.
    #[test]
    fn a_file_that_is_not_a_ulog_is_refused_naming_it() {
        let dir = tempfile::tempdir().unwrap();
        let signals = Signals {
            robot: "quadrotor",
            states: &[],
            inputs: &[],
        };
        let text = dir.path().join("notes.ulg");
        std::fs::write(&text, b"not a flight log").unwrap();
        let err = Ulog.read(&text, &signals).err().unwrap().to_string();
        assert!(
            err.contains("notes.ulg") && err.contains("not a readable ULog"),
            "{err}"
        );
        let empty = dir.path().join("empty.ulg");
        std::fs::write(&empty, MAGIC).unwrap();
        match Ulog.read(&empty, &signals) {
            Ok(LogContents::Topics(t)) => {
                let err = t
                    .field("actuator_motors", "control[0]", "the commands")
                    .unwrap_err();
                let err = err.to_string();
                assert!(
                    err.contains("empty.ulg") && err.contains("actuator_motors"),
                    "{err}"
                );
            }
            Ok(LogContents::Signals(_)) => panic!("a ULog read as signals"),
            Err(e) => assert!(e.to_string().contains("empty.ulg"), "{e}"),
        }
        assert!(Ulog.claims(&text, b"") && !Ulog.replays());
    }
}
