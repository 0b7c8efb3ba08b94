//! Guards for the files a command writes: nothing the user gave is overwritten.

use std::path::Path;

/// Whether `a` and `b` name the same file, through symbolic links and `..`; a file that does
/// not exist yet is compared by its parent directory and name.
pub fn same_file(a: &Path, b: &Path) -> bool {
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
}
