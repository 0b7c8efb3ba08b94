//! The build-time relearning API: unchanged inputs skip learning, a changed scene relearns,
//! the output is the same bytes for the same inputs, broken inputs are errors naming the file.

use mln_runtime::relearn::{Outcome, Relearn};
use std::path::PathBuf;

const DECLS: &str = "class = {Cup, Plate}\nshp = {Cylinder, Disc}\n\
                     object(cluster, class!)\nshape(cluster, shp)\nflat(cluster)\n";

fn scenes(n: usize, offset: usize) -> String {
    let mut out = String::new();
    for s in offset..offset + n {
        if s > offset {
            out.push_str("---\n");
        }
        for c in 0..3 {
            let cup = (s + c) % 2 == 0;
            let noisy = (s * 3 + c) % 7 == 0;
            let shape = if cup != noisy { "Cylinder" } else { "Disc" };
            let class = if cup { "Cup" } else { "Plate" };
            out.push_str(&format!("object(C{c}, {class})\nshape(C{c}, {shape})\n"));
        }
    }
    out
}

fn folder(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mlnc-relearn-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(d.join("data")).unwrap();
    std::fs::write(d.join("decls.mln"), DECLS).unwrap();
    std::fs::write(d.join("data/a.db"), scenes(6, 0)).unwrap();
    std::fs::write(d.join("data/b.db"), scenes(6, 6)).unwrap();
    d
}

fn job(d: &std::path::Path) -> Relearn {
    Relearn::new(d.join("decls.mln"))
        .data(d.join("data"))
        .query("object")
        .cargo_metadata(false)
}

#[test]
fn learns_once_then_skips_until_a_scene_changes() {
    let d = folder("skip");
    let out = d.join("out/table.mln");
    let first = job(&d).write_to(&out).unwrap();
    assert!(
        matches!(first, Outcome::Learned { worlds: 12, .. }),
        "{first:?}"
    );
    let bytes = std::fs::read(&out).unwrap();
    assert_eq!(job(&d).write_to(&out).unwrap(), Outcome::Unchanged);
    // The same inputs elsewhere: the same bytes.
    let other = d.join("out/again.mln");
    job(&d).write_to(&other).unwrap();
    assert_eq!(bytes, std::fs::read(&other).unwrap());
    // A changed scene file: learned again.
    std::fs::write(d.join("data/b.db"), scenes(6, 7)).unwrap();
    assert!(matches!(
        job(&d).write_to(&out).unwrap(),
        Outcome::Learned { .. }
    ));
    // An edited output is not trusted either.
    std::fs::write(&out, "garbage").unwrap();
    assert!(matches!(
        job(&d).write_to(&out).unwrap(),
        Outcome::Learned { .. }
    ));
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn failures_name_the_file() {
    let d = folder("errors");
    let out = d.join("table.mln");
    std::fs::write(d.join("data/b.db"), "object(C0, Cup)\nshape(C0, Cylinder\n").unwrap();
    let e = job(&d).write_to(&out).unwrap_err();
    assert!(e.to_string().contains("b.db"), "{e}");
    assert!(!out.exists());
    let e = Relearn::new(d.join("decls.mln"))
        .data(d.join("nowhere"))
        .cargo_metadata(false)
        .write_to(&out)
        .unwrap_err();
    assert!(e.to_string().contains("nowhere"), "{e}");
    std::fs::write(d.join("decls.mln"), "object(cluster, class!\n").unwrap();
    let e = job(&d).write_to(&out).unwrap_err();
    assert!(e.to_string().contains("decls.mln"), "{e}");
    // `Debug` is the message (what `main() -> Result` prints).
    assert_eq!(format!("{e:?}"), e.to_string());
    std::fs::remove_dir_all(&d).ok();
}
