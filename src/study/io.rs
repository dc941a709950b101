//! Atomic result files: write to a temporary file beside the target, then rename, so an
//! interrupted run never leaves a half-written file.

use std::path::Path;

use serde::Serialize;

use super::error::{Result, StudyError};

/// Writes `text` to `path` atomically.
pub fn write_text_atomic(path: &Path, text: &str) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(StudyError::io("creating", dir))?;
    }
    let tmp = path.with_extension(format!("tmp-{}", std::process::id()));
    std::fs::write(&tmp, text).map_err(StudyError::io("writing", &tmp))?;
    let renaming = format!("renaming {} to", tmp.display());
    std::fs::rename(&tmp, path).map_err(StudyError::io(&renaming, path))
}

/// Writes `value` as pretty JSON to `path` atomically.
pub fn write_json_atomic<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(StudyError::Serialise)?;
    write_text_atomic(path, &(text + "\n"))
}
