//! A run owns its output folder: `run.json`, the manifest, says which run
//! wrote the folder (scene, seed, command, version), how it ended, and
//! every file it wrote. The next run into the folder removes exactly
//! those files, and nothing a user put beside them.
//!
//! While a run goes on, the names of the files it is about to write are
//! appended to `run.journal` (one line each, before the file is written),
//! so a run killed with `kill -9` still leaves the list of what it wrote;
//! when the run ends, the journal is folded into `run.json`.

use std::collections::BTreeSet;
use std::io::Write as _;
use std::path::{Component, Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::files::{ExportError, write_atomic};

/// The manifest's file name.
pub const MANIFEST_FILE: &str = "run.json";

/// The journal of a run in progress.
pub const JOURNAL_FILE: &str = "run.journal";

/// Version of the manifest's layout.
pub const MANIFEST_FORMAT: u32 = 1;

/// How a run ended (or that it has not).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RunStatus {
    /// Still going, or killed without a word (`kill -9`, a crash, a power
    /// cut): `rainbough resume` continues it from its last checkpoint.
    #[default]
    Running,
    /// Every frame simulated and every output written.
    Complete,
    /// Stopped by Ctrl-C or SIGTERM after a whole frame; the outputs
    /// describe the frames simulated; `rainbough resume` continues it.
    Interrupted,
    /// The simulation or an output failed; `error` says why.
    Failed,
}

impl RunStatus {
    /// The status's name, as in `run.json` and `summary.json`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Running => "running",
            Self::Complete => "complete",
            Self::Interrupted => "interrupted",
            Self::Failed => "failed",
        }
    }
}

/// What `run.json` holds.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RunManifest {
    /// Layout version ([`MANIFEST_FORMAT`]).
    pub format: u32,
    /// The program and its version, e.g. `rainbough 0.1.0`.
    pub program: String,
    /// Scene name.
    pub scene: String,
    /// Seed.
    pub seed: u64,
    /// The command's arguments after the program name (`rainbough resume`
    /// reads its rendering options from them).
    pub command: Vec<String>,
    /// The working folder the command ran in, which relative paths in
    /// `command` start from.
    pub working_dir: String,
    /// How the run ended.
    pub status: RunStatus,
    /// Why it failed, if it did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// Frames simulated so far.
    pub frames_done: u64,
    /// Frames the run was asked for.
    pub frames_total: u64,
    /// The files the run wrote, relative to the folder, `/`-separated,
    /// sorted.
    pub files: Vec<String>,
}

impl RunManifest {
    /// A manifest for a run starting now.
    #[must_use]
    pub fn new(scene: &str, seed: u64, frames_total: u64, command: Vec<String>) -> Self {
        Self {
            format: MANIFEST_FORMAT,
            program: program(),
            scene: scene.to_string(),
            seed,
            command,
            working_dir: std::env::current_dir()
                .map(|d| d.display().to_string())
                .unwrap_or_default(),
            frames_total,
            ..Self::default()
        }
    }
}

/// `rainbough` and the library's version.
#[must_use]
pub fn program() -> String {
    format!("rainbough {}", env!("CARGO_PKG_VERSION"))
}

/// Errors of the output folder's bookkeeping.
#[derive(Debug, thiserror::Error)]
pub enum FolderError {
    /// The manifest (or journal) there is not one of ours.
    #[error(
        "{path}: not a rainbough run manifest ({reason}); remove it, or choose another output folder"
    )]
    Manifest {
        /// File.
        path: String,
        /// What is wrong.
        reason: String,
    },
    /// A file could not be removed, read or written.
    #[error(transparent)]
    Io(#[from] ExportError),
}

/// Whether `name` is a plain relative path inside the folder (no `..`, no
/// root), so a manifest cannot point a run at files outside its folder.
fn inside(name: &str) -> bool {
    let p = Path::new(name);
    !name.is_empty()
        && p.components()
            .all(|c| matches!(c, Component::Normal(_) | Component::CurDir))
}

/// The manifest in `out_dir` with its journal's files added, if there is
/// one.
pub fn read_manifest(out_dir: &Path) -> Result<Option<RunManifest>, FolderError> {
    let path = out_dir.join(MANIFEST_FILE);
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(reason) => {
            return Err(FolderError::Io(ExportError {
                path: path.display().to_string(),
                reason,
            }));
        }
    };
    let bad = |reason: String| FolderError::Manifest {
        path: path.display().to_string(),
        reason,
    };
    let mut manifest: RunManifest = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
    if manifest.format != MANIFEST_FORMAT {
        return Err(bad(format!(
            "layout {}, this rainbough reads {MANIFEST_FORMAT}",
            manifest.format
        )));
    }
    if let Some(name) = manifest.files.iter().find(|n| !inside(n)) {
        return Err(bad(format!("lists {name:?}, outside the folder")));
    }
    if let Ok(journal) = std::fs::read_to_string(out_dir.join(JOURNAL_FILE)) {
        let mut files: BTreeSet<String> = manifest.files.into_iter().collect();
        // A torn last line (a kill mid-write) names no file of ours.
        files.extend(journal.lines().filter(|l| inside(l)).map(str::to_string));
        manifest.files = files.into_iter().collect();
    }
    Ok(Some(manifest))
}

/// The output folder of a run: the files it wrote, in its manifest and
/// journal.
#[derive(Debug)]
pub struct OutputFolder {
    dir: PathBuf,
    manifest: RunManifest,
    files: BTreeSet<String>,
    journal: Option<std::fs::File>,
}

impl OutputFolder {
    /// Takes `dir` for a new run: removes the files an earlier run's
    /// manifest lists (only those), then writes `manifest` (status
    /// running). Returns the folder and the earlier manifest, if any.
    pub fn claim(
        dir: &Path,
        manifest: RunManifest,
    ) -> Result<(Self, Option<RunManifest>), FolderError> {
        let earlier = read_manifest(dir)?;
        if let Some(m) = &earlier {
            for name in &m.files {
                let path = dir.join(name);
                match std::fs::remove_file(&path) {
                    Ok(()) => {}
                    Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                    Err(reason) => {
                        return Err(FolderError::Io(ExportError {
                            path: path.display().to_string(),
                            reason,
                        }));
                    }
                }
            }
        }
        remove_if_there(&dir.join(JOURNAL_FILE))?;
        let mut folder = Self {
            dir: dir.to_path_buf(),
            manifest,
            files: BTreeSet::new(),
            journal: None,
        };
        folder.save()?;
        Ok((folder, earlier))
    }

    /// Takes `dir` back to continue the run its manifest describes, keeping
    /// its files (status running again).
    pub fn reopen(dir: &Path) -> Result<Self, FolderError> {
        let mut folder = Self::adopt(dir)?;
        folder.manifest.status = RunStatus::Running;
        folder.manifest.error = None;
        folder.save()?;
        Ok(folder)
    }

    /// Takes `dir`, keeping its files and its status, to add files to what
    /// its run wrote (`rainbough render`); end with [`close`](Self::close).
    pub fn adopt(dir: &Path) -> Result<Self, FolderError> {
        let manifest = read_manifest(dir)?.ok_or_else(|| FolderError::Manifest {
            path: dir.join(MANIFEST_FILE).display().to_string(),
            reason: "there is none: the folder holds no run".into(),
        })?;
        let files = manifest.files.iter().cloned().collect();
        Ok(Self {
            dir: dir.to_path_buf(),
            manifest,
            files,
            journal: None,
        })
    }

    /// Folds the journal into the manifest, keeping the status.
    pub fn close(&mut self) -> Result<(), FolderError> {
        let (status, error) = (self.manifest.status, self.manifest.error.take());
        self.finish(status, error)
    }

    /// The folder.
    #[must_use]
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The manifest as it stands.
    #[must_use]
    pub fn manifest(&self) -> &RunManifest {
        &self.manifest
    }

    /// The path of `name` in the folder.
    #[must_use]
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Notes that the run is about to write `name` (relative, `/`
    /// separated): appended to the journal before the file exists.
    pub fn will_write(&mut self, name: &str) -> Result<(), ExportError> {
        debug_assert!(inside(name), "{name}");
        if self.files.contains(name) {
            return Ok(());
        }
        let journal_path = self.dir.join(JOURNAL_FILE);
        let err = |reason| ExportError {
            path: journal_path.display().to_string(),
            reason,
        };
        if self.journal.is_none() {
            let file = std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(&journal_path)
                .map_err(err)?;
            self.journal = Some(file);
        }
        let journal = self.journal.as_mut().expect("opened above");
        writeln!(journal, "{name}").map_err(err)?;
        self.files.insert(name.to_string());
        Ok(())
    }

    /// [`will_write`](Self::will_write) for a path in the folder.
    pub fn will_write_path(&mut self, path: &Path) -> Result<(), ExportError> {
        let name = relative_name(&self.dir, path).ok_or_else(|| ExportError {
            path: path.display().to_string(),
            reason: std::io::Error::other("outside the run's output folder"),
        })?;
        self.will_write(&name)
    }

    /// Writes `bytes` to `name` in the folder, atomically, journalled first.
    pub fn write(&mut self, name: &str, bytes: &[u8]) -> Result<(), ExportError> {
        self.will_write(name)?;
        write_atomic(&self.dir.join(name), bytes)
    }

    /// Records frames simulated so far.
    pub fn set_frames_done(&mut self, frames: u64) {
        self.manifest.frames_done = frames;
    }

    /// Ends the run with `status` (and `error`): the manifest lists every
    /// file written and the journal goes.
    pub fn finish(&mut self, status: RunStatus, error: Option<String>) -> Result<(), FolderError> {
        self.manifest.status = status;
        self.manifest.error = error;
        // Planned files that never came (no ffmpeg, a stopped render).
        self.files.retain(|n| self.dir.join(n).exists());
        self.save()?;
        self.journal = None;
        remove_if_there(&self.dir.join(JOURNAL_FILE))
    }

    /// Writes the manifest as it stands, every file noted so far listed
    /// (the journal stays). Several processes sharing the folder (render
    /// shards) each list the same files, so the last to save loses none.
    pub fn save(&mut self) -> Result<(), FolderError> {
        self.manifest.files = self.files.iter().cloned().collect();
        let json = serde_json::to_string_pretty(&self.manifest).expect("manifests serialise");
        write_atomic(&self.dir.join(MANIFEST_FILE), json.as_bytes())?;
        Ok(())
    }
}

/// `path` relative to `dir`, `/`-separated, if it is inside.
fn relative_name(dir: &Path, path: &Path) -> Option<String> {
    let rel = path.strip_prefix(dir).ok()?;
    let parts: Vec<String> = rel
        .components()
        .map(|c| match c {
            Component::Normal(s) => Some(s.to_string_lossy().into_owned()),
            _ => None,
        })
        .collect::<Option<_>>()?;
    (!parts.is_empty()).then(|| parts.join("/"))
}

fn remove_if_there(path: &Path) -> Result<(), FolderError> {
    match std::fs::remove_file(path) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(reason) => Err(FolderError::Io(ExportError {
            path: path.display().to_string(),
            reason,
        })),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_outside_the_folder_are_refused() {
        assert!(inside("frames/frame_00001.png"));
        assert!(inside("summary.json"));
        for bad in ["", "../x", "/etc/passwd", "frames/../../x"] {
            assert!(!inside(bad), "{bad}");
        }
    }

    #[test]
    fn a_second_run_removes_what_the_first_wrote_and_nothing_else() {
        let dir = std::env::temp_dir().join(format!("rainbough-folder-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("frames")).unwrap();
        std::fs::write(dir.join("frames/frame_00007.png"), b"user's").unwrap();
        std::fs::write(dir.join("notes.txt"), b"user's").unwrap();
        let m = RunManifest::new("s", 1, 3, vec![]);
        let (mut a, earlier) = OutputFolder::claim(&dir, m.clone()).unwrap();
        assert!(earlier.is_none());
        a.write("frames/frame_00001.png", b"a").unwrap();
        a.write("rain.gif", b"a").unwrap();
        // Killed: no finish. The journal still lists both.
        drop(a);
        let listed = read_manifest(&dir).unwrap().unwrap().files;
        assert_eq!(listed, ["frames/frame_00001.png", "rain.gif"]);
        let (mut b, earlier) = OutputFolder::claim(&dir, m).unwrap();
        assert_eq!(earlier.unwrap().status, RunStatus::Running);
        assert!(!dir.join("rain.gif").exists());
        assert!(!dir.join("frames/frame_00001.png").exists());
        assert!(dir.join("frames/frame_00007.png").exists());
        assert!(dir.join("notes.txt").exists());
        b.write("summary.json", b"{}").unwrap();
        b.finish(RunStatus::Complete, None).unwrap();
        assert!(!dir.join(JOURNAL_FILE).exists());
        let m = read_manifest(&dir).unwrap().unwrap();
        assert_eq!(m.status, RunStatus::Complete);
        assert_eq!(m.files, ["summary.json"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_manifest_that_points_outside_is_refused() {
        let dir = std::env::temp_dir().join(format!("rainbough-folder-bad-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let mut m = RunManifest::new("s", 1, 3, vec![]);
        m.files = vec!["../victim".into()];
        std::fs::write(dir.join(MANIFEST_FILE), serde_json::to_string(&m).unwrap()).unwrap();
        let e = OutputFolder::claim(&dir, RunManifest::new("s", 1, 3, vec![])).unwrap_err();
        assert!(e.to_string().contains("outside the folder"), "{e}");
        std::fs::write(dir.join(MANIFEST_FILE), b"not json").unwrap();
        let e = read_manifest(&dir).unwrap_err();
        assert!(
            e.to_string().contains("not a rainbough run manifest"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
