//! An output folder that appears complete or not at all.
//!
//! `run` writes every file into a staging folder beside the target (`.NAME.partial-PID`); only
//! when all outputs are written does [`StagedDir::commit`] move it into place. An existing
//! target is replaced only with `force`, and then only after the new results are complete: a
//! failure midway leaves an earlier result untouched, byte for byte.

use std::fs;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::options::OptionName;

/// A staging folder for the outputs of one run.
#[derive(Debug)]
pub struct StagedDir {
    target: PathBuf,
    staging: PathBuf,
    committed: bool,
}

fn sibling(target: &Path, tag: &str) -> PathBuf {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    target.with_file_name(format!(".{name}.{tag}-{}", std::process::id()))
}

impl StagedDir {
    /// Prepares to write `target`. Fails up front when `target` exists and `force` is off,
    /// when it exists and is not a folder, or when its parent folder is missing or not
    /// writable.
    pub fn create(target: &Path, force: bool) -> Result<Self> {
        let target = if target.as_os_str().is_empty() {
            PathBuf::from(".")
        } else {
            target.to_path_buf()
        };
        if target.exists() {
            if !target.is_dir() {
                return Err(Error::input(format!(
                    "{} exists and is not a folder; choose another output folder",
                    target.display()
                )));
            }
            if !force {
                return Err(Error::input(format!(
                    "{} already exists; use {} to replace it (it is kept until the new results are complete)",
                    target.display(),
                    OptionName::Force
                )));
            }
        }
        let staging = sibling(&target, "partial");
        if staging.exists() {
            fs::remove_dir_all(&staging).map_err(|e| Error::io(&staging, "remove", e))?;
        }
        fs::create_dir_all(&staging)
            .map_err(|e| Error::io(&target, "create the output folder", e))?;
        Ok(StagedDir {
            target,
            staging,
            committed: false,
        })
    }

    /// Path of output file `name` inside the staging folder.
    pub fn file(&self, name: &str) -> PathBuf {
        self.staging.join(name)
    }

    /// The final folder.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Moves the complete outputs into place, replacing an earlier folder only now.
    pub fn commit(mut self) -> Result<PathBuf> {
        let old = sibling(&self.target, "old");
        let had_old = self.target.exists();
        if had_old {
            if old.exists() {
                fs::remove_dir_all(&old).map_err(|e| Error::io(&old, "remove", e))?;
            }
            fs::rename(&self.target, &old)
                .map_err(|e| Error::io(&self.target, "move the earlier results aside", e))?;
        }
        if let Err(e) = fs::rename(&self.staging, &self.target) {
            if had_old {
                let _ = fs::rename(&old, &self.target);
            }
            return Err(Error::io(&self.target, "move the results into place", e));
        }
        self.committed = true;
        if had_old {
            remove_earlier(&old);
        }
        Ok(self.target.clone())
    }
}

/// Removes the earlier results moved aside by a commit, its files in parallel (freeing a large
/// file's blocks takes milliseconds). Best effort: what cannot be removed stays.
fn remove_earlier(old: &Path) {
    use rayon::prelude::*;
    let entries: Vec<PathBuf> = match fs::read_dir(old) {
        Ok(dir) => dir.filter_map(|e| e.ok().map(|e| e.path())).collect(),
        Err(_) => return,
    };
    entries.par_iter().with_max_len(1).for_each(|path| {
        let _ = if path.is_dir() {
            fs::remove_dir_all(path)
        } else {
            fs::remove_file(path)
        };
    });
    let _ = fs::remove_dir_all(old);
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.staging);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commit_creates_the_folder_with_its_files() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let s = StagedDir::create(&out, false).unwrap();
        fs::write(s.file("a.txt"), b"1").unwrap();
        s.commit().unwrap();
        assert_eq!(fs::read(out.join("a.txt")).unwrap(), b"1");
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn existing_folder_needs_force_and_survives_a_failed_run() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        fs::create_dir(&out).unwrap();
        fs::write(out.join("old.txt"), b"old").unwrap();
        fs::create_dir(out.join("sub")).unwrap();
        fs::write(out.join("sub").join("deep.txt"), b"deep").unwrap();
        let msg = StagedDir::create(&out, false).unwrap_err().to_string();
        assert!(msg.contains("`force`"), "{msg}");
        {
            let s = StagedDir::create(&out, true).unwrap();
            fs::write(s.file("new.txt"), b"new").unwrap();
            // dropped without commit: a failed run
        }
        assert_eq!(fs::read(out.join("old.txt")).unwrap(), b"old");
        assert!(!out.join("new.txt").exists());
        assert_eq!(
            fs::read_dir(dir.path()).unwrap().count(),
            1,
            "staging removed"
        );
        let s = StagedDir::create(&out, true).unwrap();
        fs::write(s.file("new.txt"), b"new").unwrap();
        s.commit().unwrap();
        assert!(!out.join("old.txt").exists());
        assert!(!out.join("sub").exists());
        assert_eq!(fs::read(out.join("new.txt")).unwrap(), b"new");
        assert_eq!(
            fs::read_dir(dir.path()).unwrap().count(),
            1,
            "the earlier results, files and folders, removed"
        );
    }

    #[test]
    fn a_file_in_the_way_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        fs::write(&out, b"x").unwrap();
        let msg = StagedDir::create(&out, true).unwrap_err().to_string();
        assert!(msg.contains("not a folder"), "{msg}");
    }
}
