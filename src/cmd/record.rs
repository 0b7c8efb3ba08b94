//! `mlnc record DIR... [--table TSV --captures DIR] --out OUTDIR [--context Table]
//! [--intrinsics ...]`: every labelled capture becomes a training scene `OUTDIR/NAME.db`
//! (`models::real::record_capture`), with `OUTDIR/summary.md` saying what vision made of
//! them (`models::real_eval::summary`).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use super::report;
use models::real::{LabelledCapture, RealRecording};

/// What `mlnc record --help` says after the options.
pub const AFTER_HELP: &str = "\
A labelled capture is either
  - per pixel: a folder's labels.tsv (scene, object_id, class, note) with NAME.depth.png,
    NAME.rgb.png and a 16-bit NAME.labels.png of object ids, or NAME.pcd with a label field
    (the format of ../shared/data/real/mosd-learn/); --table names such a table elsewhere
    (also the capture/settings/id/class/note form of shared-captures.tsv, its `gt` rows);
  - per segment: NAME.labels.txt beside the capture, written by `mlnc label` and filled in.
Each segment takes the class of the object holding most of its points (Other: background or
an object of no class). The scenes are the training data of the models a tabletop robot uses:
  mlnc record ../shared/data/real/mosd-learn --table ../shared/data/real/shared-captures.tsv \\
      --captures ../shared/data/pointclouds --out models/data/real
  MLNC_SCENES=/path/to/OUTDIR cargo build --release   # your own kitchen's recordings
Files in OUTDIR are replaced only when they are recordings themselves (a .db whose first line
starts with `// evidence from`, a summary.md that mlnc record wrote); anything else stops the
command before it writes.";

/// Arguments of `mlnc record`.
#[derive(clap::Args, Debug)]
pub struct RecordArgs {
    /// Folders of labelled captures (a labels.tsv and/or NAME.labels.txt files).
    #[arg(value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// A labels table elsewhere than its captures' folder (see below), with --captures.
    #[arg(long, value_name = "TSV", requires = "captures")]
    pub table: Option<PathBuf>,
    /// The folder of --table's captures.
    #[arg(long, value_name = "DIR", requires = "table")]
    pub captures: Option<PathBuf>,
    /// The folder of the scenes and summary.md.
    #[arg(long, value_name = "OUTDIR")]
    pub out: PathBuf,
    /// The `scene(..)` evidence of every capture: Table, Kitchen or Study (the table and all
    /// models learn from recorded real scenes, whatever their context).
    #[arg(long, value_name = "NAME", default_value = "Table")]
    pub context: String,
    /// Pinhole intrinsics `fx,fy,cx,cy` for depth PNGs (default: Kinect at 640x480,
    /// 525,525,319.5,239.5).
    #[arg(long, value_name = "FX,FY,CX,CY")]
    pub intrinsics: Option<String>,
}

/// Runs `mlnc record`.
pub fn run(args: &RecordArgs) -> ExitCode {
    report::finish(run_inner(args))
}

/// Every labelled capture of `dirs` and of the table, in order, with no name twice.
pub fn read_captures(
    dirs: &[PathBuf],
    table: Option<(&Path, &Path)>,
    intrinsics: Option<&str>,
) -> report::Result<Vec<LabelledCapture>> {
    if dirs.is_empty() && table.is_none() {
        return Err("no labelled captures given: name a folder, or --table with --captures".into());
    }
    let intr = match intrinsics {
        Some(s) => super::perceive::parse_intrinsics(s)?,
        None => vision::depth::Intrinsics::default(),
    };
    let mut all: Vec<LabelledCapture> = Vec::new();
    for d in dirs {
        all.extend(models::real::read_folder(d, &intr).map_err(|e| e.to_string())?);
    }
    if let Some((t, c)) = table {
        all.extend(models::real::read_table(t, c, &intr).map_err(|e| e.to_string())?);
    }
    for (k, c) in all.iter().enumerate() {
        if let Some(o) = all[..k].iter().find(|o| o.name == c.name) {
            return Err(format!(
                "two captures are named `{}` ({} and {}): each names its scene, so rename one",
                c.name,
                o.path.display(),
                c.path.display()
            )
            .into());
        }
    }
    Ok(all)
}

/// Perceives and records each capture, reporting on `bar` (when on a terminal).
pub fn record_all(
    captures: &[LabelledCapture],
    context: &str,
) -> report::Result<Vec<RealRecording>> {
    let bar = super::progress::bar(captures.len(), "captures");
    let mut out = Vec::new();
    for c in captures {
        if let Some(b) = &bar {
            b.set_message(c.name.clone());
        }
        out.push(models::real::record_capture(c, context).map_err(|e| e.to_string())?);
        if let Some(b) = &bar {
            b.inc(1);
        }
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    Ok(out)
}

/// Whether the file at `path` may be replaced: it does not exist, or its first line is
/// `first` (a recording, or a summary mlnc record wrote).
fn replaceable(path: &Path, first: &str) -> report::Result<()> {
    let Ok(text) = std::fs::read(path) else {
        return if path.exists() {
            Err(format!("{} exists and cannot be read: not replaced", path.display()).into())
        } else {
            Ok(())
        };
    };
    let line = text.split(|&b| b == b'\n').next().unwrap_or_default();
    if line.starts_with(first.as_bytes()) {
        Ok(())
    } else {
        Err(format!(
            "{} exists and is not a recording (its first line does not start with `{first}`): mlnc record replaces only its own files; move it away or choose another --out",
            path.display()
        )
        .into())
    }
}

fn run_inner(args: &RecordArgs) -> report::Result<()> {
    // The recorded scenes declare the contexts (a closed domain): another would fail the build
    // that learns from them.
    if !models::Context::ALL
        .iter()
        .any(|c| c.name() == args.context)
    {
        let names: Vec<&str> = models::Context::ALL.iter().map(|c| c.name()).collect();
        return Err(format!(
            "--context `{}` is none of the recorded scenes' contexts ({})",
            args.context,
            names.join(", ")
        )
        .into());
    }
    let table = args.table.as_deref().zip(args.captures.as_deref());
    let captures = read_captures(&args.dirs, table, args.intrinsics.as_deref())?;
    let recs = record_all(&captures, &args.context)?;
    let mut files: Vec<(PathBuf, Vec<u8>)> = recs
        .iter()
        .map(|r| {
            (
                args.out.join(format!("{}.db", r.name)),
                r.db.clone().into_bytes(),
            )
        })
        .collect();
    let summary_path = args.out.join("summary.md");
    // Every output is checked before any is written.
    let mut inputs: Vec<(&str, &Path)> = captures
        .iter()
        .map(|c| ("capture", c.path.as_path()))
        .collect();
    inputs.extend(args.table.iter().map(|t| ("labels table", t.as_path())));
    for (path, _) in &files {
        super::output::check_outputs(&inputs, &[("--out", path.as_path())])?;
        replaceable(path, "// evidence from")?;
    }
    replaceable(&summary_path, models::real_eval::SUMMARY_TITLE)?;
    files.push((summary_path, models::real_eval::summary(&recs).into_bytes()));
    let outputs: Vec<(&str, &Path, Vec<u8>)> = files
        .iter()
        .map(|(p, b)| ("--out", p.as_path(), b.clone()))
        .collect();
    super::output::write_outputs(&outputs)?;
    let segments: usize = recs.iter().map(|r| r.segments.len()).sum();
    let objects: usize = recs.iter().map(|r| r.objects.len()).sum();
    let matched: usize = recs
        .iter()
        .flat_map(|r| &r.objects)
        .filter(|m| {
            m.best
                .is_some_and(|(_, iou)| iou >= models::real_eval::MATCH_IOU)
        })
        .count();
    report::summary(format_args!(
        "recorded {} scenes ({segments} segments; {objects} labelled objects, {matched} matched by a segment at IoU >= {}) into {} (summary.md beside them)",
        recs.len(),
        models::real_eval::MATCH_IOU,
        args.out.display()
    ))
}
