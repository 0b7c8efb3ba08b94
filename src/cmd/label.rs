//! `mlnc label CAPTURE [--rgb C.png] [--intrinsics fx,fy,cx,cy] [--png OUT.png] [-o
//! NAME.labels.txt]`: perceives a capture as the models see it and writes the numbered
//! picture and a labels file to fill in, one line per segment (`models::real`'s format), which
//! `mlnc record` then turns into a training scene.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use super::report;
use models::classify::Which;
use models::real::{ItemToLabel, write_item_labels};
use vision::depth::{depth_to_cloud, read_png};
use vision::evidence::item_name;

/// What `mlnc label --help` says after the options.
pub const AFTER_HELP: &str = "\
The labels file has one line per segment, `item3 ?  // 4187 points; the table model says Cup
0.83`. Replace each `?` by the class of the object the segment shows (the model's guess is
only a hint), as seen in the picture, whose segments carry the same numbers:
  a model class       Plate Bowl Cup Glass Fork Knife Spoon Pot Pan Spatula Pen Book Box
  no model class      Can Bottle Jar Tin Tube unknown, `not an object` (all train as Other)
  Other               the table, a wall, noise: no object
A deleted line is Other. Keep the `// N points`: when mlnc's segmentation changes, the
recorder sees it and asks for the capture to be labelled again. Then
  mlnc record DIR --out scenes/
turns every labelled capture of DIR into a training scene.";

/// Arguments of `mlnc label`.
#[derive(clap::Args, Debug)]
pub struct LabelArgs {
    /// The capture: a `.pcd` file, or a 16-bit depth `NAME.depth.png` in millimetres (with
    /// `NAME.rgb.png` beside it taken as its colour unless --rgb names another).
    pub capture: PathBuf,
    /// Colour image for a depth PNG capture.
    #[arg(long, value_name = "PNG")]
    pub rgb: Option<PathBuf>,
    /// Pinhole intrinsics `fx,fy,cx,cy` for depth PNGs (default: Kinect at 640x480,
    /// 525,525,319.5,239.5).
    #[arg(long, value_name = "FX,FY,CX,CY")]
    pub intrinsics: Option<String>,
    /// The picture with the numbered segments [default: NAME.segments.png beside the
    /// capture].
    #[arg(long, value_name = "PNG")]
    pub png: Option<PathBuf>,
    /// The labels file to fill in [default: NAME.labels.txt beside the capture, where `mlnc
    /// record` looks for it]. An existing file is never overwritten (it is the labeller's
    /// work).
    #[arg(short = 'o', long = "output", value_name = "TXT")]
    pub output: Option<PathBuf>,
    /// Gibbs samples of the table model's guesses.
    #[arg(long, value_name = "N", default_value_t = 1000, value_parser = clap::value_parser!(u32).range(1..=10_000_000))]
    pub samples: u32,
    /// The sampler's seed.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub seed: u64,
}

/// A capture's name: its file name without `.depth.png`, `.png` or `.pcd`.
pub fn capture_stem(path: &Path) -> String {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    for ext in [".depth.png", ".png", ".pcd"] {
        if let Some(s) = name.strip_suffix(ext) {
            return s.to_string();
        }
    }
    path.file_stem()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or(name)
}

/// Runs `mlnc label`.
pub fn run(args: &LabelArgs) -> ExitCode {
    report::finish(run_inner(args))
}

fn run_inner(args: &LabelArgs) -> report::Result<()> {
    let capture = args.capture.as_path();
    let stem = capture_stem(capture);
    let beside = |suffix: &str| capture.with_file_name(format!("{stem}{suffix}"));
    let labels = args.output.clone().unwrap_or_else(|| beside(".labels.txt"));
    let png = args.png.clone().unwrap_or_else(|| beside(".segments.png"));
    // The colour image the recorder reads beside a depth PNG is an input too.
    let sibling_rgb = beside(".rgb.png");
    let mut inputs = vec![("capture", capture)];
    inputs.extend(args.rgb.iter().map(|c| ("colour image", c.as_path())));
    if sibling_rgb.is_file() {
        inputs.push(("colour image", sibling_rgb.as_path()));
    }
    super::output::check_outputs(
        &inputs,
        &[("-o", labels.as_path()), ("--png", png.as_path())],
    )?;
    if labels.exists() {
        return Err(format!(
            "{} exists: it may hold labels already, and mlnc label never overwrites it; move it away to label {} again, or name another file with -o",
            labels.display(),
            capture.display()
        )
        .into());
    }
    let mut intr = vision::depth::Intrinsics::default();
    if let Some(s) = &args.intrinsics {
        intr = super::perceive::parse_intrinsics(s)?;
    }
    let cloud = match &args.rgb {
        Some(rgb) => {
            let depth = read_png(capture).map_err(|e| format!("{}: {e}", capture.display()))?;
            let colour = read_png(rgb).map_err(|e| format!("{}: {e}", rgb.display()))?;
            intr.width = depth.width;
            intr.height = depth.height;
            depth_to_cloud(&depth, Some(&colour), &intr, 1000.0)
                .map_err(|e| format!("{}: {e}", capture.display()))?
        }
        None => models::real::read_capture(capture, &intr).map_err(|e| e.to_string())?,
    };
    let mut params = models::record::perception();
    params.intrinsics = intr;
    let name = capture.display().to_string();
    let p = vision::perceive(&cloud, &params).map_err(|e| format!("{name}: {e}"))?;
    let n = p.segmentation.segments.len();
    if n == 0 {
        return Err(format!(
            "{name}: mlnc finds no segment in it (see `mlnc perceive {name} --model table`): nothing to label"
        )
        .into());
    }
    let which = Which::Table;
    let ev = p.evidence(which.context());
    let items: Vec<String> = (0..n).map(item_name).collect();
    let config = mln_runtime::GibbsConfig {
        samples: args.samples as usize,
        seed: args.seed,
        ..Default::default()
    };
    let classified = models::classify::classify(which, &ev.to_db(&name), &name, &items, &config)?;
    let to_label: Vec<ItemToLabel> = p
        .segmentation
        .segments
        .iter()
        .zip(&classified)
        .map(|(s, c)| {
            let (k, prob) = c.best();
            ItemToLabel {
                points: s.points.len(),
                guess: Some((k.to_string(), prob)),
            }
        })
        .collect();
    let text = write_item_labels(&name, which.name(), &to_label);
    let captions = super::classify::captions(&classified);
    let picture = p
        .render_with(&cloud, |o| {
            o.title = format!("mlnc label: {n} segments (guesses of the {which} model)");
            for m in o.marks.iter_mut() {
                let k = m.label as usize - 2;
                if let Some(caption) = captions.get(k) {
                    let item = item_name(k);
                    m.text = format!("{item} ({caption}?)");
                }
            }
        })
        .png_bytes()
        .map_err(|e| format!("--png {}: {e}", png.display()))?;
    // The labels file is created new, so that a file that appeared meanwhile is kept.
    use std::io::Write;
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&labels)
        .map_err(|e| format!("cannot create {}: {e}", labels.display()))?;
    f.write_all(text.as_bytes())
        .and_then(|()| f.sync_all())
        .map_err(|e| format!("cannot write {}: {e}", labels.display()))?;
    super::output::write_outputs(&[("--png", png.as_path(), picture)])?;
    report::summary(format_args!(
        "{name}: {n} segments; wrote {} (numbered segments) and {} (fill in each `?`, then `mlnc record`)",
        png.display(),
        labels.display()
    ))
}
