//! Files written whole: every output goes through [`write_atomic`] (a
//! temporary name in the same folder, then a rename), so an interrupted
//! run leaves only complete files, and a writer tells a [`Journal`] of
//! each file before it exists. It depends on nothing else in the crate;
//! the renderers, the exporters and runs all write through it.

use std::io::Write;
use std::path::{Path, PathBuf};

/// Errors of writing outputs.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {path}: {reason}")]
pub struct ExportError {
    /// File.
    pub path: String,
    /// Cause.
    pub reason: std::io::Error,
}

/// Told of each file a writer is about to write, before it exists (a
/// run's [`OutputFolder`](crate::run::folder::OutputFolder) journals it).
pub type Journal<'a> = &'a mut dyn FnMut(&Path) -> Result<(), ExportError>;

/// Writes `bytes` to `path` through a temporary file in the same folder.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ExportError> {
    let err = |reason| ExportError {
        path: path.display().to_string(),
        reason,
    };
    if let Some(dir) = path.parent()
        && !dir.as_os_str().is_empty()
    {
        std::fs::create_dir_all(dir).map_err(err)?;
    }
    let mut tmp = PathBuf::from(path);
    let name = format!(
        ".{}.tmp",
        path.file_name()
            .map(|n| n.to_string_lossy())
            .unwrap_or_default()
    );
    tmp.set_file_name(name);
    let mut f = std::fs::File::create(&tmp).map_err(err)?;
    f.write_all(bytes).map_err(err)?;
    f.sync_all().map_err(err)?;
    std::fs::rename(&tmp, path).map_err(err)
}
