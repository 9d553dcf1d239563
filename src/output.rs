//! Writing results without half-written output: everything goes to a temporary sibling
//! directory that is renamed into place only when complete.

use std::io;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// What went wrong writing output (the path and the operating system's reason).
#[derive(Debug, Error)]
pub enum OutputError {
    /// A directory could not be created.
    #[error("cannot create {}", .path.display())]
    Create {
        /// The directory.
        path: PathBuf,
        /// The reason.
        #[source]
        source: io::Error,
    },
    /// An existing output directory could not be removed to be replaced.
    #[error("cannot replace {}", .path.display())]
    Replace {
        /// The directory.
        path: PathBuf,
        /// The reason.
        #[source]
        source: io::Error,
    },
    /// The finished directory could not be moved into place.
    #[error("cannot move output to {}", .path.display())]
    Move {
        /// The final location.
        path: PathBuf,
        /// The reason.
        #[source]
        source: io::Error,
    },
    /// A file could not be written (or its temporary renamed into place).
    #[error("cannot write {}", .path.display())]
    Write {
        /// The file (or its temporary).
        path: PathBuf,
        /// The reason.
        #[source]
        source: io::Error,
    },
}

type Result<T> = std::result::Result<T, OutputError>;

/// A directory being written. Files go to [`AtomicDir::path`]; [`AtomicDir::commit`] moves them
/// to the final location. Dropped without commit, the temporary directory is removed.
pub struct AtomicDir {
    tmp: PathBuf,
    fin: PathBuf,
    done: bool,
}

impl AtomicDir {
    /// Start writing `dir`. An existing `dir` is replaced on commit.
    pub fn create(dir: &Path) -> Result<Self> {
        let fin = dir.to_path_buf();
        let name = fin
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "out".into());
        let parent = fin
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        std::fs::create_dir_all(parent).map_err(|source| OutputError::Create {
            path: parent.to_path_buf(),
            source,
        })?;
        let tmp = parent.join(format!(".{name}.partial-{}", std::process::id()));
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp).ok();
        }
        std::fs::create_dir_all(&tmp).map_err(|source| OutputError::Create {
            path: tmp.clone(),
            source,
        })?;
        Ok(AtomicDir {
            tmp,
            fin,
            done: false,
        })
    }

    /// Where to write files now.
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// Path of a file inside the directory being written.
    pub fn file(&self, name: &str) -> PathBuf {
        self.tmp.join(name)
    }

    /// Move the finished directory into place.
    pub fn commit(mut self) -> Result<PathBuf> {
        if self.fin.exists() {
            std::fs::remove_dir_all(&self.fin).map_err(|source| OutputError::Replace {
                path: self.fin.clone(),
                source,
            })?;
        }
        std::fs::rename(&self.tmp, &self.fin).map_err(|source| OutputError::Move {
            path: self.fin.clone(),
            source,
        })?;
        self.done = true;
        Ok(self.fin.clone())
    }
}

impl Drop for AtomicDir {
    fn drop(&mut self) {
        if !self.done {
            std::fs::remove_dir_all(&self.tmp).ok();
        }
    }
}

/// Write `contents` to `path` atomically: to a hidden temporary sibling
/// (`.NAME.partial-PID`, never taken for a result) renamed into place. Temporaries of the
/// same file left by a killed earlier process are removed once the file is written.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<()> {
    let name = path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let parent = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let stem = format!(".{name}.partial-");
    let tmp = parent.join(format!("{stem}{}", std::process::id()));
    std::fs::write(&tmp, contents).map_err(|source| OutputError::Write {
        path: tmp.clone(),
        source,
    })?;
    std::fs::rename(&tmp, path).map_err(|source| OutputError::Write {
        path: path.to_path_buf(),
        source,
    })?;
    if let Ok(rd) = std::fs::read_dir(parent) {
        for e in rd.flatten() {
            if e.file_name().to_string_lossy().starts_with(&stem) {
                std::fs::remove_file(e.path()).ok();
            }
        }
    }
    Ok(())
}
