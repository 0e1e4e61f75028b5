//! Decoding a recording back, to check what it contains.

use re_log_encoding::rrd::DecoderApp;
use re_log_types::{LogMsg, StoreKind};
use std::collections::BTreeMap;
use std::path::Path;

/// What a recording holds: rows per entity path of the data store (blueprint excluded).
#[derive(Clone, Debug, Default)]
pub struct RecordingContents {
    /// Number of rows logged per entity path.
    pub rows: BTreeMap<String, usize>,
    /// Whether a blueprint was stored in the file.
    pub has_blueprint: bool,
    /// Application id of the recording.
    pub application_id: Option<String>,
}

/// Decodes `path` and counts rows per entity.
pub fn read_back(path: impl AsRef<Path>) -> Result<RecordingContents, String> {
    let path = path.as_ref();
    let file = std::fs::File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let decoder = DecoderApp::decode_eager(std::io::BufReader::new(file))
        .map_err(|e| format!("{}: not a Rerun recording: {e}", path.display()))?;
    let mut out = RecordingContents::default();
    for msg in decoder {
        let msg = msg.map_err(|e| format!("{}: corrupt recording: {e}", path.display()))?;
        match msg {
            LogMsg::SetStoreInfo(info) => {
                if info.info.store_id.kind() == StoreKind::Blueprint {
                    out.has_blueprint = true;
                } else {
                    out.application_id = Some(info.info.store_id.application_id().to_string());
                }
            }
            LogMsg::ArrowMsg(store, arrow) => {
                if store.kind() != StoreKind::Recording {
                    continue;
                }
                let chunk = re_chunk::Chunk::from_arrow_msg(&arrow)
                    .map_err(|e| format!("{}: undecodable chunk: {e}", path.display()))?;
                *out.rows.entry(chunk.entity_path().to_string()).or_default() += chunk.num_rows();
            }
            _ => {}
        }
    }
    Ok(out)
}
