//! The files a command writes: nothing the user gave is overwritten, and every output is
//! replaced whole ([`write_atomic`]): a reader sees the old file or the new one, never a
//! mixture or an empty file, whatever happens to the writer.

use std::io::Write;
use std::path::{Path, PathBuf};

/// Whether `a` and `b` name the same file: the same device and inode (so a hard link to an
/// input counts), or the same path through symbolic links and `..`; a file that does not exist
/// yet is compared by its parent directory and name.
pub fn same_file(a: &Path, b: &Path) -> bool {
    if let (Ok(x), Ok(y)) = (std::fs::metadata(a), std::fs::metadata(b)) {
        if same_inode(&x, &y) {
            return true;
        }
    }
    let canon = |p: &Path| {
        p.canonicalize().ok().or_else(|| {
            let parent = p.parent().filter(|q| !q.as_os_str().is_empty());
            let dir = match parent {
                Some(d) => d.canonicalize().ok()?,
                None => std::env::current_dir().ok()?,
            };
            Some(dir.join(p.file_name()?))
        })
    };
    match (canon(a), canon(b)) {
        (Some(x), Some(y)) => x == y,
        _ => a == b,
    }
}

#[cfg(unix)]
fn same_inode(a: &std::fs::Metadata, b: &std::fs::Metadata) -> bool {
    use std::os::unix::fs::MetadataExt;
    a.dev() == b.dev() && a.ino() == b.ino()
}

#[cfg(not(unix))]
fn same_inode(_: &std::fs::Metadata, _: &std::fs::Metadata) -> bool {
    false
}

/// Refuses to start when an output (`(flag, path)`) is one of the inputs, or when two outputs
/// are the same file; the error names both.
pub fn check_outputs(inputs: &[(&str, &Path)], outputs: &[(&str, &Path)]) -> Result<(), String> {
    for (k, (flag, out)) in outputs.iter().enumerate() {
        if let Some((what, _)) = inputs.iter().find(|(_, i)| same_file(i, out)) {
            return Err(format!(
                "{flag} {} is the {what}; choose another output (inputs are never overwritten)",
                out.display()
            ));
        }
        if let Some((other, _)) = outputs[..k].iter().find(|(_, o)| same_file(o, out)) {
            return Err(format!(
                "{flag} and {other} are the same file {}; choose two outputs",
                out.display()
            ));
        }
    }
    Ok(())
}

/// The environment variable of the fault-injection hook: when it holds a number of seconds,
/// [`write_atomic`] stops for that long halfway through writing its temporary file, so that a
/// test can kill the writer mid-write (tests/mlnc/output_atomic.rs).
pub const STALL_ENV: &str = "MLNC_TEST_STALL_WRITE";

/// Writes `bytes` to `path` so that `path` is never seen half-written: the bytes go to a
/// temporary file in the same directory (`.NAME.mlnc-PID-N.tmp`), which is synced and then
/// renamed over `path`. A killed writer leaves the old file (and at most a stray temporary
/// file); two writers leave one complete result. The permissions of a file replaced are kept;
/// a symbolic link is followed (the file it points to is replaced). A destination that is not
/// a regular file (`/dev/null`, a pipe) is written in place, as there is nothing to rename over.
/// A missing parent folder is created (`-o out/scene.db` on a fresh clone).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let target = match std::fs::metadata(path) {
        Ok(m) if !m.is_file() => return std::fs::write(path, bytes),
        // Through a symbolic link: replace the file it points to, not the link.
        Ok(_) if path.symlink_metadata().is_ok_and(|m| m.is_symlink()) => path.canonicalize()?,
        _ => path.to_path_buf(),
    };
    let (tmp, mut file) = create_temporary(&target)?;
    let written = (|| {
        if let Ok(m) = std::fs::metadata(&target) {
            file.set_permissions(m.permissions())?;
        }
        let half = bytes.len() / 2;
        file.write_all(&bytes[..half])?;
        stall_for_tests(&file);
        file.write_all(&bytes[half..])?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&tmp, &target)
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

/// A new file beside `target`, named after it, that no other writer holds.
fn create_temporary(target: &Path) -> std::io::Result<(PathBuf, std::fs::File)> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".into());
    loop {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let tmp = dir.join(format!(".{name}.mlnc-{}-{n}.tmp", std::process::id()));
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
        {
            Ok(f) => return Ok((tmp, f)),
            // Left by an earlier process of the same id that was killed: take the next name.
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && n < 1000 => continue,
            Err(e) => return Err(e),
        }
    }
}

/// The fault-injection hook ([`STALL_ENV`]): the first half is on disk, then a pause.
fn stall_for_tests(file: &std::fs::File) {
    let Some(secs) = std::env::var(STALL_ENV)
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
    else {
        return;
    };
    let _ = file.sync_all();
    std::thread::sleep(std::time::Duration::from_secs_f64(secs.clamp(0.0, 600.0)));
}

/// Writes each output (`(flag, path, bytes)`) with [`write_atomic`], in order. When one fails
/// after others were written, the error says which were written and which were not, so that a
/// half-finished set of outputs is never left without a word.
pub fn write_outputs(outputs: &[(&str, &Path, Vec<u8>)]) -> Result<(), String> {
    for (k, (flag, path, bytes)) in outputs.iter().enumerate() {
        if let Err(e) = write_atomic(path, bytes) {
            let list = |o: &[(&str, &Path, Vec<u8>)]| {
                o.iter()
                    .map(|(f, p, _)| format!("{f} {}", p.display()))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let mut msg = format!("cannot write {flag} {}: {e}", path.display());
            if k > 0 {
                msg += &format!("; already written: {}", list(&outputs[..k]));
            }
            if k + 1 < outputs.len() {
                msg += &format!("; not written: {}", list(&outputs[k + 1..]));
            }
            return Err(msg);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_file_sees_through_dots_and_missing_files() {
        let dir = std::env::temp_dir().join(format!("mlnc-output-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        let f = dir.join("model.mln");
        std::fs::write(&f, "").unwrap();
        assert!(same_file(&f, &dir.join("sub/../model.mln")));
        assert!(!same_file(&f, &dir.join("other.mln")));
        // Not written yet: still the same path.
        assert!(same_file(&dir.join("new.db"), &dir.join("sub/../new.db")));
        let ins = [("model", f.as_path())];
        let err = check_outputs(&ins, &[("-r", &dir.join("sub/../model.mln"))]).unwrap_err();
        assert!(err.contains("-r") && err.contains("the model"), "{err}");
        let (a, b) = (dir.join("a.png"), dir.join("sub/../a.png"));
        let err = check_outputs(&ins, &[("-o", &a), ("--png", &b)]).unwrap_err();
        assert!(err.contains("--png and -o"), "{err}");
        assert!(check_outputs(&ins, &[("-o", &a), ("--png", &dir.join("b.png"))]).is_ok());
        std::fs::remove_dir_all(&dir).ok();
    }

    fn scratch(tag: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("mlnc-output-{tag}-{}", std::process::id()));
        std::fs::remove_dir_all(&dir).ok();
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn a_hard_link_to_an_input_is_the_input() {
        let dir = scratch("link");
        let ev = dir.join("ev.db");
        std::fs::write(&ev, "P(A)\n").unwrap();
        std::fs::hard_link(&ev, dir.join("out.db")).unwrap();
        assert!(same_file(&ev, &dir.join("out.db")));
        let err =
            check_outputs(&[("evidence file", &ev)], &[("-r", &dir.join("out.db"))]).unwrap_err();
        assert!(err.contains("is the evidence file"), "{err}");
        // A copy is another file.
        std::fs::copy(&ev, dir.join("copy.db")).unwrap();
        assert!(!same_file(&ev, &dir.join("copy.db")));
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn write_atomic_replaces_whole_and_leaves_no_temporary() {
        let dir = scratch("atomic");
        let out = dir.join("r.txt");
        write_atomic(&out, b"old\n").unwrap();
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o640)).unwrap();
        }
        write_atomic(&out, b"new result\n").unwrap();
        assert_eq!(std::fs::read(&out).unwrap(), b"new result\n");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = std::fs::metadata(&out).unwrap().permissions().mode();
            assert_eq!(
                mode & 0o777,
                0o640,
                "the replaced file's permissions are kept"
            );
            // Through a symbolic link the target is replaced and the link stays a link.
            let link = dir.join("link.txt");
            std::os::unix::fs::symlink(&out, &link).unwrap();
            write_atomic(&link, b"via link\n").unwrap();
            assert!(link.symlink_metadata().unwrap().is_symlink());
            assert_eq!(std::fs::read(&out).unwrap(), b"via link\n");
        }
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert!(names.iter().all(|n| !n.ends_with(".tmp")), "{names:?}");
        // A folder that does not exist is created; one that cannot be (a file is in the way)
        // is the creation's error.
        write_atomic(&dir.join("new/deeper/r.txt"), b"x").unwrap();
        assert_eq!(std::fs::read(dir.join("new/deeper/r.txt")).unwrap(), b"x");
        std::fs::write(dir.join("a-file"), b"").unwrap();
        assert!(write_atomic(&dir.join("a-file/r.txt"), b"x").is_err());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_failed_output_says_which_were_written() {
        let dir = scratch("partial");
        // A file where the picture's folder should be: that folder cannot be created.
        std::fs::write(dir.join("no"), b"").unwrap();
        let (db, png, pcd) = (dir.join("s.db"), dir.join("no/s.png"), dir.join("l.pcd"));
        let outs = [
            ("-o", db.as_path(), b"db".to_vec()),
            ("--png", png.as_path(), b"png".to_vec()),
            ("--labels", pcd.as_path(), b"pcd".to_vec()),
        ];
        let err = write_outputs(&outs).unwrap_err();
        assert!(err.starts_with("cannot write --png "), "{err}");
        assert!(err.contains("already written: -o "), "{err}");
        assert!(err.contains("not written: --labels "), "{err}");
        assert!(db.exists() && !pcd.exists());
        std::fs::remove_dir_all(&dir).ok();
    }
}
