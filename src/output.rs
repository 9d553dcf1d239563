//! Writing results without half-written output: everything goes to a temporary sibling
//! directory that is renamed into place only when complete.

use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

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
        std::fs::create_dir_all(parent)
            .with_context(|| format!("cannot create {}", parent.display()))?;
        let tmp = parent.join(format!(".{name}.partial-{}", std::process::id()));
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp).ok();
        }
        std::fs::create_dir_all(&tmp)
            .with_context(|| format!("cannot create {}", tmp.display()))?;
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
            std::fs::remove_dir_all(&self.fin)
                .with_context(|| format!("cannot replace {}", self.fin.display()))?;
        }
        std::fs::rename(&self.tmp, &self.fin)
            .with_context(|| format!("cannot move output to {}", self.fin.display()))?;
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
    std::fs::write(&tmp, contents).with_context(|| format!("cannot write {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("cannot write {}", path.display()))?;
    if let Ok(rd) = std::fs::read_dir(parent) {
        for e in rd.flatten() {
            if e.file_name().to_string_lossy().starts_with(&stem) {
                std::fs::remove_file(e.path()).ok();
            }
        }
    }
    Ok(())
}
