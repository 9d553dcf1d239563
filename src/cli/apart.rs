//! Outputs kept apart from inputs: no command writes its output over, into or above one of its
//! own inputs.
//!
//! Output directories are written atomically ([`crate::output::AtomicDir`]): the finished
//! directory *replaces* whatever stood at `--out`. So `knead --init P --out P` would replace the
//! prepared sample by the kneaded one, `--out` above an input (`--out .` with `--init ./P`)
//! would delete the input with everything else in that folder, and `--out` inside an input
//! adds foreign files to it. [`check`] refuses all three before anything is computed, in one
//! line naming both options.
//!
//! Paths are compared after resolution: an existing path by [`std::fs::canonicalize`] (so
//! symbolic links and `..` cannot hide a clash), a path that does not exist yet by
//! canonicalising its longest existing ancestor and appending the rest lexically.

use anyhow::{Result, bail};
use std::path::{Component, Path, PathBuf};

/// How an output may relate to one input.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Allow {
    /// Nothing: the output is neither the input, nor inside it, nor above it.
    Nothing,
    /// The output may be the input itself (a command whose purpose is to add to its input,
    /// like `aggregate` merging into the first folder); inside or above is still refused.
    Same,
}

/// One input of a command: the option that named it and its path (a file or a directory).
#[derive(Clone, Copy, Debug)]
pub struct Input<'a> {
    /// The option as the user typed it, e.g. `--init`.
    pub flag: &'a str,
    /// The path given.
    pub path: &'a Path,
    /// What the output may be.
    pub allow: Allow,
}

impl<'a> Input<'a> {
    /// An input the output must stay apart from.
    pub fn new(flag: &'a str, path: &'a Path) -> Self {
        Input {
            flag,
            path,
            allow: Allow::Nothing,
        }
    }
}

/// `path` made absolute and free of `.`/`..` and symbolic links as far as it exists.
pub fn resolve(path: &Path) -> PathBuf {
    let abs = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir()
            .map(|d| d.join(path))
            .unwrap_or_else(|_| path.to_path_buf())
    };
    // Split into the longest existing ancestor (canonicalised) and the rest.
    let mut rest: Vec<std::ffi::OsString> = Vec::new();
    let mut head = abs.as_path();
    loop {
        if let Ok(c) = std::fs::canonicalize(head) {
            let mut out = c;
            for part in rest.iter().rev() {
                push_lexical(&mut out, Path::new(part));
            }
            return out;
        }
        match (head.parent(), head.file_name()) {
            (Some(p), Some(name)) => {
                rest.push(name.to_os_string());
                head = p;
            }
            // `..` at the end, or the root: resolve lexically.
            _ => {
                let mut out = PathBuf::new();
                push_lexical(&mut out, &abs);
                return out;
            }
        }
    }
}

/// Append `part` to `out`, applying `.` and `..` lexically.
fn push_lexical(out: &mut PathBuf, part: &Path) {
    for c in part.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other.as_os_str()),
        }
    }
}

/// Refuse an output (`out_flag` naming `out`, a directory or file the command will write or
/// replace) that is one of `inputs`, lies inside one, or contains one. Inputs that do not exist
/// are skipped: reading them fails with its own message.
pub fn check(out_flag: &str, out: &Path, inputs: &[Input<'_>]) -> Result<()> {
    let o = resolve(out);
    for i in inputs {
        if !i.path.exists() {
            continue;
        }
        let p = resolve(i.path);
        let (what, clash) = if o == p {
            ("is", i.allow != Allow::Same)
        } else if o.starts_with(&p) {
            ("is inside", true)
        } else if p.starts_with(&o) {
            ("contains", true)
        } else {
            ("", false)
        };
        if clash {
            bail!(
                "{out_flag} {} {what} the input {} {}: it would be overwritten; choose another {out_flag}",
                out.display(),
                i.flag,
                i.path.display()
            );
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("kneader-apart-{name}-{}", std::process::id()));
        std::fs::create_dir_all(d.join("input/sub")).unwrap();
        d
    }

    #[test]
    fn same_inside_and_above_are_refused_and_siblings_pass() {
        let d = scratch("rel");
        let input = d.join("input");
        let inp = [Input::new("--init", &input)];
        let same = check("--out", &input, &inp).unwrap_err().to_string();
        assert!(same.contains("is the input --init"), "{same}");
        // Spelled differently: a trailing `.` and a detour through `..`.
        assert!(check("--out", &input.join("."), &inp).is_err());
        assert!(check("--out", &input.join("sub/.."), &inp).is_err());
        let inside = check("--out", &input.join("sub/new"), &inp).unwrap_err();
        assert!(inside.to_string().contains("is inside"), "{inside}");
        let above = check("--out", &d, &inp).unwrap_err();
        assert!(above.to_string().contains("contains"), "{above}");
        check("--out", &d.join("output"), &inp).unwrap();
        check("--out", &d.join("input2"), &inp).unwrap();
        std::fs::remove_dir_all(&d).ok();
    }

    #[cfg(unix)]
    #[test]
    fn a_symbolic_link_does_not_hide_the_input() {
        let d = scratch("link");
        let link = d.join("alias");
        std::os::unix::fs::symlink(d.join("input"), &link).unwrap();
        let input = d.join("input");
        assert!(check("--out", &link, &[Input::new("--init", &input)]).is_err());
        std::fs::remove_dir_all(&d).ok();
    }

    #[test]
    fn allow_same_permits_only_the_input_itself() {
        let d = scratch("same");
        let input = d.join("input");
        let inp = [Input {
            flag: "DIR",
            path: &input,
            allow: Allow::Same,
        }];
        check("--out", &input, &inp).unwrap();
        assert!(check("--out", &input.join("sub"), &inp).is_err());
        assert!(check("--out", &d, &inp).is_err());
        std::fs::remove_dir_all(&d).ok();
    }

    #[test]
    fn a_missing_input_is_left_to_its_reader() {
        let d = scratch("missing");
        check("--out", &d, &[Input::new("--init", &d.join("nope"))]).unwrap();
        std::fs::remove_dir_all(&d).ok();
    }
}
