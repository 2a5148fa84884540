//! Checkpoints: the whole state of a run between two frames, so that
//! `rainbough resume` goes on from it and ends with the same bytes as a
//! run never stopped.
//!
//! The file, `checkpoint.bin`, is a header and a payload:
//!
//! | bytes | what |
//! |---|---|
//! | 16 | magic `RAINBOUGH-CKPT\0\0` |
//! | 4 | layout version, little-endian `u32` ([`CHECKPOINT_FORMAT`]) |
//! | 4 | length of the program's name and version, `u32` |
//! | n | the program's name and version (`rainbough 0.1.0`) |
//! | 8 | payload length, `u64` |
//! | 4 | CRC-32 (IEEE) of the payload, `u32` |
//! | m | payload: a [`Checkpoint`] in postcard (serde) |
//!
//! A checkpoint of another layout or another version of rainbough, or one
//! whose length or CRC does not match, is refused with a message saying
//! which.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::RunRecorder;
use crate::export::recording::Recording;
use crate::scene::Scene;
use crate::world::WorldState;

/// The checkpoint's file name in a run's folder.
pub const CHECKPOINT_FILE: &str = "checkpoint.bin";

/// Version of the checkpoint layout.
pub const CHECKPOINT_FORMAT: u32 = 2;

const MAGIC: &[u8; 16] = b"RAINBOUGH-CKPT\0\0";

/// Errors of reading a checkpoint.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// The file could not be read.
    #[error("cannot read {path}: {reason}")]
    Io {
        /// File.
        path: String,
        /// Cause.
        reason: std::io::Error,
    },
    /// Not a checkpoint, or a damaged one.
    #[error("{path}: {reason}")]
    Invalid {
        /// File.
        path: String,
        /// What is wrong.
        reason: String,
    },
}

/// A run's state between two frames.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Checkpoint {
    /// The scene as run (overrides applied), as scene-file TOML.
    pub scene_toml: String,
    /// The folder the scene's relative paths start from.
    pub base_dir: PathBuf,
    /// The world.
    pub world: WorldState,
    /// The figures recorded so far.
    pub recorder: RunRecorder,
    /// The animation recorded so far (for glTF and USD).
    pub animation: Recording,
}

impl Checkpoint {
    /// The scene this checkpoint's world was built from.
    pub fn scene(&self, origin: &str) -> Result<Scene, crate::scene::SceneError> {
        let mut scene = Scene::from_toml(&self.scene_toml, origin)?;
        scene.base_dir.clone_from(&self.base_dir);
        Ok(scene)
    }

    /// The file's bytes: header and payload.
    #[must_use]
    pub fn to_bytes(&self) -> Vec<u8> {
        let payload = postcard::to_allocvec(self).expect("checkpoints serialise");
        let program = super::folder::program();
        let mut out = Vec::with_capacity(payload.len() + 64);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&CHECKPOINT_FORMAT.to_le_bytes());
        out.extend_from_slice(&(program.len() as u32).to_le_bytes());
        out.extend_from_slice(program.as_bytes());
        out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        out.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
        out.extend_from_slice(&payload);
        out
    }

    /// Reads a checkpoint from its bytes; `path` names it in errors.
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Self, CheckpointError> {
        let bad = |reason: String| CheckpointError::Invalid {
            path: path.display().to_string(),
            reason,
        };
        if !bytes.starts_with(MAGIC) {
            return Err(bad("not a rainbough checkpoint".into()));
        }
        let mut rest = &bytes[MAGIC.len()..];
        let mut take = |n: usize, what: &str| -> Result<&[u8], CheckpointError> {
            if rest.len() < n {
                return Err(bad(format!("cut short in its {what}")));
            }
            let (head, tail) = rest.split_at(n);
            rest = tail;
            Ok(head)
        };
        let u32_of = |b: &[u8]| u32::from_le_bytes(b.try_into().expect("4 bytes"));
        let format = u32_of(take(4, "header")?);
        if format != CHECKPOINT_FORMAT {
            return Err(bad(format!(
                "checkpoint layout {format}; this rainbough reads layout {CHECKPOINT_FORMAT}"
            )));
        }
        let n = u32_of(take(4, "header")?) as usize;
        let writer = String::from_utf8_lossy(take(n.min(256), "header")?).into_owned();
        let ours = super::folder::program();
        if writer != ours {
            return Err(bad(format!(
                "written by {writer}; this is {ours}, which resumes only its own checkpoints \
                 (run the scene again)"
            )));
        }
        let len = u64::from_le_bytes(take(8, "header")?.try_into().expect("8 bytes"));
        let crc = u32_of(take(4, "header")?);
        if rest.len() as u64 != len {
            return Err(bad(format!(
                "damaged: {} payload bytes, the header says {len}",
                rest.len()
            )));
        }
        if crc32fast::hash(rest) != crc {
            return Err(bad("damaged: its checksum does not match".into()));
        }
        postcard::from_bytes(rest).map_err(|e| bad(format!("damaged: {e}")))
    }

    /// Reads the checkpoint file at `path`.
    pub fn read(path: &Path) -> Result<Self, CheckpointError> {
        let bytes = std::fs::read(path).map_err(|reason| CheckpointError::Io {
            path: path.display().to_string(),
            reason,
        })?;
        Self::from_bytes(&bytes, path)
    }
}
