//! Writes the synthetic scene model and databases of `mln_runtime::learn::synthetic`:
//! `cargo run --release -p mln-runtime --example scenes -- DIR [SCENES] [SEED]` writes
//! `DIR/scenes.mln` and `DIR/scenes-SCENES.db` (`---`-separated worlds), e.g. for
//! `mlnc learnwts -i DIR/scenes.mln -t DIR/scenes-50.db -d -ne object -o out.mln`.
//! With `context` after the seed it writes the co-occurrence data set instead:
//! `DIR/context.mln` (with the co-occurrence formula), `DIR/context-plain.mln` (without) and
//! `DIR/context-SCENES.db`.

use mln_runtime::learn::synthetic;
use std::path::PathBuf;

fn main() -> std::io::Result<()> {
    let mut args = std::env::args().skip(1);
    let dir = PathBuf::from(args.next().unwrap_or_else(|| ".".into()));
    let scenes: usize = args
        .next()
        .map_or(50, |s| s.parse().expect("SCENES is a number"));
    let seed: u64 = args
        .next()
        .map_or(7, |s| s.parse().expect("SEED is a number"));
    std::fs::create_dir_all(&dir)?;
    if args.next().as_deref() == Some("context") {
        std::fs::write(
            dir.join("context.mln"),
            synthetic::context_model(true, false),
        )?;
        std::fs::write(
            dir.join("context-plain.mln"),
            synthetic::context_model(false, false),
        )?;
        let db = dir.join(format!("context-{scenes}.db"));
        std::fs::write(&db, synthetic::context_scenes(scenes, seed))?;
        eprintln!(
            "wrote {}/context.mln, context-plain.mln and {}",
            dir.display(),
            db.display()
        );
        return Ok(());
    }
    std::fs::write(dir.join("scenes.mln"), synthetic::scene_model())?;
    let db = dir.join(format!("scenes-{scenes}.db"));
    std::fs::write(&db, synthetic::scene_databases(scenes, seed))?;
    eprintln!(
        "wrote {} and {}",
        dir.join("scenes.mln").display(),
        db.display()
    );
    Ok(())
}
