//! Writing results without half-written output: everything goes to a temporary sibling
//! directory (`.NAME.partial-HOST-PID`) that is renamed into place only when complete. A
//! temporary left by a killed process of this host (no destructor ran) is removed by the next
//! writer of the same `NAME` once that process is gone; the host in the name keeps writers on
//! other nodes of a shared file system apart.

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
/// to the final location. Dropped without commit, the temporary directory is removed; one left
/// by a killed writer is removed by the next [`AtomicDir::create`] of the same directory.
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
        let host = host_name();
        let stem = format!(".{name}.partial-");
        remove_abandoned(parent, &stem, host.as_deref());
        let tag = match &host {
            Some(h) => format!("{h}-{}", std::process::id()),
            None => std::process::id().to_string(),
        };
        let tmp = parent.join(format!("{stem}{tag}"));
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

/// This machine's host name as it goes into a temporary's name (ASCII letters, digits, `.`
/// and `_`; `None` where the kernel does not say).
fn host_name() -> Option<String> {
    let raw = std::fs::read_to_string("/proc/sys/kernel/hostname").ok()?;
    let h: String = raw
        .trim()
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect();
    (!h.is_empty()).then_some(h)
}

/// Remove the temporary directories `STEM HOST-PID` in `parent` that a process of this host
/// left when it was killed (`SIGKILL` runs no destructor): those whose process no longer
/// exists. A temporary of another host (a file system shared by cluster nodes), of a process
/// still alive, or without a host in its name (older versions) is left alone, since its writer
/// may still be at work. A PID reused since by an unrelated process only keeps a temporary
/// longer.
fn remove_abandoned(parent: &Path, stem: &str, host: Option<&str>) {
    let (Some(host), Ok(rd)) = (host, std::fs::read_dir(parent)) else {
        return;
    };
    let own = std::process::id();
    for e in rd.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some((h, pid)) = name.strip_prefix(stem).and_then(|t| t.rsplit_once('-')) else {
            continue;
        };
        let Ok(pid) = pid.parse::<u32>() else {
            continue;
        };
        if h == host && pid != own && !Path::new(&format!("/proc/{pid}")).exists() {
            std::fs::remove_dir_all(e.path()).ok();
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A process id that has just ended (a child waited for).
    fn dead_pid() -> u32 {
        let mut c = std::process::Command::new("true").spawn().unwrap();
        let pid = c.id();
        c.wait().unwrap();
        pid
    }

    #[test]
    fn a_killed_writers_temporary_is_removed_and_live_or_foreign_ones_are_kept() {
        let Some(host) = host_name() else {
            eprintln!("skipped: /proc/sys/kernel/hostname is not readable here");
            return;
        };
        let root = std::env::temp_dir().join(format!("kneader-abandoned-{}", std::process::id()));
        std::fs::remove_dir_all(&root).ok();
        std::fs::create_dir_all(&root).unwrap();
        let dead = dead_pid();
        let live = std::os::unix::process::parent_id();
        let make = |n: &str| {
            let d = root.join(n);
            std::fs::create_dir_all(&d).unwrap();
            std::fs::write(d.join("series.csv"), b"half").unwrap();
            d
        };
        let abandoned = make(&format!(".run.partial-{host}-{dead}"));
        let alive = make(&format!(".run.partial-{host}-{live}"));
        let foreign = make(&format!(".run.partial-{host}x-{dead}"));
        let old_style = make(&format!(".run.partial-{dead}"));
        let other_name = make(&format!(".runs.partial-{host}-{dead}"));

        let d = AtomicDir::create(&root.join("run")).unwrap();
        assert!(
            !abandoned.exists(),
            "the dead writer's temporary is still there"
        );
        for kept in [&alive, &foreign, &old_style, &other_name] {
            assert!(kept.exists(), "{} was removed", kept.display());
        }
        assert_eq!(
            d.path().file_name().unwrap().to_string_lossy(),
            format!(".run.partial-{host}-{}", std::process::id())
        );
        std::fs::write(d.file("a"), b"x").unwrap();
        d.commit().unwrap();
        assert!(root.join("run/a").is_file());
        std::fs::remove_dir_all(&root).ok();
    }
}
