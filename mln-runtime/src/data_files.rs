//! The evidence files a command or a build script reads: `.db` files named one by one or
//! found in a data directory. One listing for every reader (`mlnc eval`, `relearn`), so that
//! they agree on what a directory holds and in which order.

use std::path::{Path, PathBuf};

/// A data path that cannot be listed: the path and why.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}: {message}", path.display())]
pub struct DataPathError {
    /// The directory (or path) concerned.
    pub path: PathBuf,
    /// What went wrong.
    pub message: String,
}

/// The `.db` files of directory `dir`: regular files (or links to them) whose extension is
/// `db`, sorted by path, so the order is the same on every file system. Not recursive. An
/// error names `dir` when it cannot be read or holds no `.db` file.
pub fn db_files_in(dir: &Path) -> Result<Vec<PathBuf>, DataPathError> {
    let fail = |message: String| DataPathError {
        path: dir.to_path_buf(),
        message,
    };
    let entries = std::fs::read_dir(dir).map_err(|e| fail(format!("cannot read: {e}")))?;
    let mut files = Vec::new();
    for entry in entries {
        let path = entry.map_err(|e| fail(format!("cannot read: {e}")))?.path();
        if path.extension().is_some_and(|x| x == "db") && path.is_file() {
            files.push(path);
        }
    }
    if files.is_empty() {
        return Err(fail("no .db files in this directory".into()));
    }
    files.sort();
    Ok(files)
}

/// Every `.db` file that `paths` name: a directory is replaced by its `.db` files
/// ([`db_files_in`]), a file is kept as it is, in the order given. A path that is neither is
/// an error naming it.
pub fn db_files(paths: &[impl AsRef<Path>]) -> Result<Vec<PathBuf>, DataPathError> {
    let mut files = Vec::new();
    for p in paths {
        let p = p.as_ref();
        if p.is_dir() {
            files.extend(db_files_in(p)?);
        } else if p.is_file() {
            files.push(p.to_path_buf());
        } else {
            return Err(DataPathError {
                path: p.to_path_buf(),
                message: "no such file or directory".into(),
            });
        }
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::{db_files, db_files_in};

    /// A fresh directory under the target's temporary space, named for the test.
    fn scratch(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("mln_data_files_{name}_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn a_directory_lists_its_db_files_in_name_order() {
        let d = scratch("order");
        for f in ["b.db", "a.db", "c.txt", "A.db", "10.db", "9.db"] {
            std::fs::write(d.join(f), "").unwrap();
        }
        std::fs::create_dir(d.join("sub.db")).unwrap();
        std::fs::write(d.join("sub.db").join("inner.db"), "").unwrap();
        let names: Vec<String> = db_files_in(&d)
            .unwrap()
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        // Byte order of the names, not numeric; no directory, no other extension.
        assert_eq!(names, ["10.db", "9.db", "A.db", "a.db", "b.db"]);
        // Files and directories mixed keep the order given.
        let mixed = db_files(&[d.join("b.db"), d.clone()]).unwrap();
        assert_eq!(mixed.len(), 6);
        assert_eq!(mixed[0], d.join("b.db"));
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn errors_name_the_path() {
        let d = scratch("errors");
        std::fs::write(d.join("notes.txt"), "").unwrap();
        let e = db_files_in(&d).unwrap_err();
        assert_eq!(e.path, d);
        assert_eq!(
            e.to_string(),
            format!("{}: no .db files in this directory", d.display())
        );
        let missing = d.join("missing");
        let e = db_files(&[&missing]).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!("{}: no such file or directory", missing.display())
        );
        let e = db_files_in(&missing).unwrap_err();
        assert!(
            e.to_string()
                .starts_with(&format!("{}: cannot read: ", missing.display()))
        );
        std::fs::remove_dir_all(&d).unwrap();
    }
}
