//! `mlnc perceive capture.pcd [--scene table] [-o scene.db] [--png scene.png] [--labels seg.pcd]`:
//! segment an RGB-D capture and write the shape, size and spatial-relation evidence.
//!
//! Also reads a 16-bit depth PNG (millimetres) with `--rgb colour.png` and `--intrinsics`.

use std::fmt::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use super::report;
use vision::depth::{Intrinsics, depth_to_cloud, read_png};
use vision::evidence::{is_constant, item_name};
use vision::pcd::{PcdFormat, read_pcd};
use vision::{PerceiveParams, PointCloud, perceive};

/// What `mlnc perceive --help` says after the options: what the predicates mean.
pub const AFTER_HELP: &str = "\
The evidence (`mlnc perceive --print-declarations` prints the declarations):
  isLeftTo(a, b), isRightTo(b, a)  a lies left of b in the image, with only table or a
                                   short background gap between them
  isAbove(a, b)                    a lies farther back across the table than b (higher in
                                   the image as the camera looks down at the table); it does
                                   not mean a stands on b
  hasCylinder, hasCircle, hasSphere, hasPlane (cyl, circ, sph, pln in the summary and the
  picture): a fit's inlier share passes its threshold (the shape options below); the summary
  prints the rule with the values in force.
  hasRightAngle                    two planar faces meet at a right angle (a box's front and
                                   top; not a can's lid and wall, not a book's single face)
  isOpen                           the camera sees inside it: part of the cylinder or sphere
                                   that holds faces its own axis (a cup's far inner wall, a
                                   bowl's inside; not a closed can, bottle or tin)
  isLong, isLarge, isTall          the segment's footprint on the table is --long-ratio times
                                   longer than wide, --large-width wide, its top --tall-height
                                   above the table (the summary prints the sizes)
  isWide                           the circle fitted for hasCircle has a radius of at least
                                   --wide-radius (a pot's or pan's wall seen as an arc
                                   measures its vessel; a pen's straight outline fits a large
                                   circle too)
  isVeryTall, isThin, isNarrow     the top at least --very-tall-height above the table
                                   (packaging standing upright), the segment thinner than
                                   --thin-thickness from its own bottom to its top (a book
                                   lying flat, not a box), the hasCircle circle's radius under
                                   --narrow-radius (a cup or a can, not a bowl or a tub)
  samePart(a, b), samePart(b, a)   a and b touch: points within --touch-distance (pieces of
                                   one object, or objects resting on each other)";

/// Arguments of `mlnc perceive`.
#[derive(clap::Args, Debug)]
pub struct PerceiveArgs {
    /// The capture: a `.pcd` file, or a 16-bit depth `.png` in millimetres.
    #[arg(required_unless_present = "print_declarations")]
    pub capture: Option<PathBuf>,
    /// Print the declarations of the predicates the evidence uses (`.mln` text for a model
    /// to include) and exit.
    #[arg(long, conflicts_with_all = ["capture", "output", "png", "labels"])]
    pub print_declarations: bool,
    /// Add `scene(NAME)` to the evidence.
    #[arg(long, value_name = "NAME")]
    pub scene: Option<String>,
    /// Write the evidence database here (default: standard output).
    #[arg(short = 'o', long = "output", value_name = "DB")]
    pub output: Option<PathBuf>,
    /// Draw the segmented scene into this PNG.
    #[arg(long, value_name = "PNG")]
    pub png: Option<PathBuf>,
    /// Write the cloud back with a `label` field (0 none, 1 plane, 2.. items).
    #[arg(long, value_name = "PCD")]
    pub labels: Option<PathBuf>,
    /// Colour image for a depth PNG capture.
    #[arg(long, value_name = "PNG")]
    pub rgb: Option<PathBuf>,
    /// Pinhole intrinsics `fx,fy,cx,cy` for depth PNGs and unorganised clouds
    /// (default: Kinect at 640x480, 525,525,319.5,239.5).
    #[arg(long, value_name = "FX,FY,CX,CY")]
    pub intrinsics: Option<String>,
    /// Object segmentation method.
    #[arg(long, value_enum, default_value = "region-growing")]
    pub method: MethodArg,
    /// Shape predicates: hasCylinder needs this share of a segment's points on the best
    /// cylinder, and `--shape-margin` more than the plane's share [default: 0.50].
    #[arg(long, value_name = "SHARE", value_parser = share, help_heading = SHAPES)]
    pub cylinder_share: Option<f64>,
    /// hasCircle needs this share of the top-view outline on the best circle [default: 0.70].
    #[arg(long, value_name = "SHARE", value_parser = share, help_heading = SHAPES)]
    pub circle_share: Option<f64>,
    /// hasSphere needs this share on the best sphere, and `--shape-margin` more than the
    /// plane's share [default: 0.60].
    #[arg(long, value_name = "SHARE", value_parser = share, help_heading = SHAPES)]
    pub sphere_share: Option<f64>,
    /// hasPlane needs this share on the best plane [default: 0.65].
    #[arg(long, value_name = "SHARE", value_parser = share, help_heading = SHAPES)]
    pub plane_share: Option<f64>,
    /// How much a cylinder's or sphere's share must beat the plane's (a flat face is also a
    /// slice of a wide cylinder) [default: 0.10].
    #[arg(long, value_name = "SHARE", value_parser = share, help_heading = SHAPES)]
    pub shape_margin: Option<f64>,
    /// Inlier distance of the shape fits, in metres (a point within it counts towards the
    /// share) [default: 0.006].
    #[arg(long, value_name = "METRES", value_parser = distance, help_heading = SHAPES)]
    pub shape_threshold: Option<f64>,
    /// isLong holds when a segment's footprint (its points projected onto the table) is this
    /// many times longer than wide: pens, spatulas, cutlery seen whole [default: 3].
    #[arg(long, value_name = "RATIO", value_parser = ratio, help_heading = SIZES)]
    pub long_ratio: Option<f64>,
    /// isLarge holds when the footprint is at least this wide across its narrow direction, in
    /// metres: plates, books, pots [default: 0.1].
    #[arg(long, value_name = "METRES", value_parser = size, help_heading = SIZES)]
    pub large_width: Option<f64>,
    /// isTall holds when the segment's top is at least this high above the table, in metres:
    /// cups, pots, boxes; not the rim of a bowl or a pan [default: 0.08].
    #[arg(long, value_name = "METRES", value_parser = size, help_heading = SIZES)]
    pub tall_height: Option<f64>,
    /// isWide holds when the circle fitted to a segment's outline (hasCircle) has at least
    /// this radius, in metres: pots, pans, plates, and most pens (a straight outline fits a
    /// large circle); not bowls or cups [default: 0.09].
    #[arg(long, value_name = "METRES", value_parser = size, help_heading = SIZES)]
    pub wide_radius: Option<f64>,
    /// isVeryTall holds when the segment's top is at least this high above the table, in
    /// metres: packaging standing upright, tall tins and bottles; not a cup or a bowl
    /// [default: 0.12].
    #[arg(long, value_name = "METRES", value_parser = size, help_heading = SIZES)]
    pub very_tall_height: Option<f64>,
    /// isThin holds when the segment is thinner than this from its own bottom to its top, in
    /// metres: a book or a plate lying flat; not a box lying flat [default: 0.038].
    #[arg(long, value_name = "METRES", value_parser = size, help_heading = SIZES)]
    pub thin_thickness: Option<f64>,
    /// isNarrow holds when the circle fitted to a segment's outline (hasCircle) has a radius
    /// under this, in metres: cups, cans, bottles; not bowls or tubs [default: 0.06].
    #[arg(long, value_name = "METRES", value_parser = size, help_heading = SIZES)]
    pub narrow_radius: Option<f64>,
    /// samePart(a, b) holds when a point of a lies within this distance of a point of b, in
    /// metres [default: 0.015].
    #[arg(long, value_name = "METRES", value_parser = touch, help_heading = SIZES)]
    pub touch_distance: Option<f64>,
    /// Inlier distance of the support plane, in metres [default: 0.01].
    #[arg(long, value_name = "METRES", value_parser = distance, help_heading = SEGMENTS)]
    pub plane_threshold: Option<f64>,
    /// Object candidates start this far above the support plane, in metres (thin objects such
    /// as cutlery need less than the default) [default: 0.015].
    #[arg(long, value_name = "METRES", value_parser = distance, help_heading = SEGMENTS)]
    pub min_height: Option<f64>,
    /// Object candidates lie at least this far inside the support plane's outline, in metres:
    /// drops walls and cabinet sides that rise at the table's edge, and the noise where they
    /// meet it [default: 0; with --model: the recording's 0.02].
    #[arg(long, value_name = "METRES", value_parser = edge_margin, help_heading = SEGMENTS)]
    pub edge_margin: Option<f64>,
    /// Segments with fewer points are dropped [default: 200].
    #[arg(long, value_name = "POINTS", value_parser = clap::value_parser!(u32).range(1..), help_heading = SEGMENTS)]
    pub min_segment: Option<u32>,
    /// Classify the segments with a model learned from the recorded scenes (table, kitchen,
    /// study, or all: every context, with `--scene` as its evidence). Prints each item's most
    /// probable classes, captions the `--png` picture with them, and perceives with the
    /// settings the scenes were recorded with (the segmentation options above still apply).
    #[arg(long, value_name = "MODEL", value_parser = super::classify::parse_model, help_heading = MODELS)]
    pub model: Option<models::classify::Which>,
    /// With `--model`: print the classification as JSON (per item `class`, `probability`,
    /// `known`: false when the class is Other, what the model does not know, `classes`,
    /// `shapes`, `sizes`, `relations`).
    #[arg(long, requires = "model", help_heading = MODELS)]
    pub json: bool,
    /// With `--model`: Gibbs samples per chain.
    #[arg(long, value_name = "N", default_value_t = 1000, value_parser = clap::value_parser!(u32).range(1..=10_000_000), help_heading = MODELS)]
    pub samples: u32,
    /// With `--model`: the sampler's seed (the same seed gives the same output).
    #[arg(long, value_name = "N", default_value_t = 1, help_heading = MODELS)]
    pub seed: u64,
    /// Perceive the recorded table scene bundled with mlnc instead of a file (the main job).
    #[arg(skip)]
    pub bundled: bool,
}

impl PerceiveArgs {
    /// The main job's arguments: the bundled table scene, the table model, the picture in
    /// `out/scene.png`.
    pub fn main_job() -> Self {
        PerceiveArgs {
            capture: None,
            print_declarations: false,
            scene: None,
            output: None,
            png: Some(PathBuf::from(super::classify::MAIN_JOB_PNG)),
            labels: None,
            rgb: None,
            intrinsics: None,
            method: MethodArg::RegionGrowing,
            cylinder_share: None,
            circle_share: None,
            sphere_share: None,
            plane_share: None,
            shape_margin: None,
            shape_threshold: None,
            long_ratio: None,
            large_width: None,
            tall_height: None,
            wide_radius: None,
            very_tall_height: None,
            thin_thickness: None,
            narrow_radius: None,
            touch_distance: None,
            plane_threshold: None,
            min_height: None,
            min_segment: None,
            edge_margin: None,
            model: Some(models::classify::Which::Table),
            json: false,
            samples: 1000,
            seed: 1,
            bundled: true,
        }
    }
}

/// The help heading of the model options.
const MODELS: &str = "Classification";

/// The help heading of the segmentation options.
const SEGMENTS: &str = "Segmentation";

/// The help heading of the shape-predicate options.
const SHAPES: &str = "Shape predicates (the summary and the picture print the rule)";

/// The help heading of the size options.
const SIZES: &str = "Size predicates and samePart (the summary prints each segment's size)";

/// A length-to-width ratio: above 1 (every footprint is at least as long as wide), at most 100.
fn ratio(s: &str) -> Result<f64, String> {
    super::numbers::bounded(
        s,
        1.0,
        false,
        100.0,
        "a length-to-width ratio (above 1, at most 100)",
    )
}

/// An object's size in metres: above 0, at most 2.
fn size(s: &str) -> Result<f64, String> {
    super::numbers::bounded(s, 0.0, false, 2.0, "a size (metres, above 0 and at most 2)")
}

/// A touching distance in metres: above 0, at most 0.1 (segments farther apart are separate
/// objects).
fn touch(s: &str) -> Result<f64, String> {
    super::numbers::bounded(
        s,
        0.0,
        false,
        0.1,
        "a touching distance (metres, above 0 and at most 0.1)",
    )
}

/// A share: a number from 0 to 1.
fn share(s: &str) -> Result<f64, String> {
    super::numbers::bounded(s, 0.0, true, 1.0, "a share (a number from 0 to 1)")
}

/// An inlier distance in metres: above 0, at most 0.1 (10 cm).
fn distance(s: &str) -> Result<f64, String> {
    super::numbers::bounded(
        s,
        0.0,
        false,
        0.1,
        "an inlier distance (metres, above 0 and at most 0.1)",
    )
}

/// Parses `--edge-margin`: metres, 0 (the whole outline) up to 0.2.
fn edge_margin(s: &str) -> Result<f64, String> {
    super::numbers::bounded(
        s,
        0.0,
        true,
        0.2,
        "a margin inside the table's outline (metres, 0 to 0.2)",
    )
}

/// The shape thresholds: the defaults, with each option given replacing its value.
fn shape_params(args: &PerceiveArgs) -> vision::shapes::ShapeParams {
    let mut p = vision::shapes::ShapeParams::default();
    for (arg, field) in [
        (args.cylinder_share, &mut p.cylinder_share),
        (args.circle_share, &mut p.circle_share),
        (args.sphere_share, &mut p.sphere_share),
        (args.plane_share, &mut p.plane_share),
        (args.shape_margin, &mut p.margin),
        (args.shape_threshold, &mut p.threshold),
    ] {
        if let Some(v) = arg {
            *field = v;
        }
    }
    p
}

/// The settings of every stage: vision's defaults, or the recording's under `--model` (a
/// model meets the evidence it was learned from), with each option given replacing its value.
fn settings(args: &PerceiveArgs) -> Result<PerceiveParams, String> {
    let mut params = match args.model {
        Some(_) => models::record::perception(),
        None => PerceiveParams::default(),
    };
    if let Some(s) = &args.intrinsics {
        params.intrinsics = parse_intrinsics(s)?;
    }
    params.shapes = shape_params(args);
    apply_size_options(args, &mut params);
    if let Some(v) = args.plane_threshold {
        params.segment.plane.threshold = v;
    }
    if let Some(v) = args.min_height {
        params.segment.min_height = v;
    }
    if let Some(v) = args.min_segment {
        params.segment.min_segment = v as usize;
    }
    if let Some(v) = args.edge_margin {
        params.segment.edge_margin = v;
    }
    params.segment.method = match args.method {
        MethodArg::RegionGrowing => vision::segment::Method::RegionGrowing,
        MethodArg::Euclidean => vision::segment::Method::Euclidean,
    };
    Ok(params)
}

/// Each size option given replaces its value in `params` (vision's defaults, or the
/// recording's under `--model`).
fn apply_size_options(args: &PerceiveArgs, params: &mut PerceiveParams) {
    for (arg, field) in [
        (args.long_ratio, &mut params.size.long_ratio),
        (args.large_width, &mut params.size.large_width),
        (args.tall_height, &mut params.size.tall_height),
        (args.wide_radius, &mut params.size.wide_radius),
        (args.very_tall_height, &mut params.size.very_tall_height),
        (args.thin_thickness, &mut params.size.thin_thickness),
        (args.narrow_radius, &mut params.size.narrow_radius),
        (args.touch_distance, &mut params.parts.max_distance),
    ] {
        if let Some(v) = arg {
            *field = v;
        }
    }
}

/// The `--method` values.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum MethodArg {
    /// Smooth patches merged across convex seams (default).
    RegionGrowing,
    /// PCL's Euclidean clustering (the baseline).
    Euclidean,
}

fn load(args: &PerceiveArgs, capture: &Path, intr: &Intrinsics) -> Result<PointCloud, String> {
    let is_png = capture
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if is_png {
        let depth = read_png(capture).map_err(|e| e.to_string())?;
        let rgb = match &args.rgb {
            Some(p) => Some(read_png(p).map_err(|e| e.to_string())?),
            None => None,
        };
        let mut intr = *intr;
        intr.width = depth.width;
        intr.height = depth.height;
        depth_to_cloud(&depth, rgb.as_ref(), &intr, 1000.0)
            .map_err(|e| format!("{}: {e}", capture.display()))
    } else {
        read_pcd(capture).map_err(|e| e.to_string())
    }
}

/// Parses `--intrinsics fx,fy,cx,cy`.
pub fn parse_intrinsics(s: &str) -> Result<Intrinsics, String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|t| t.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("--intrinsics `{s}`: expected four numbers fx,fy,cx,cy"))?;
    match v[..] {
        // `nan` and `inf` parse as numbers but place no pixel.
        [fx, fy, cx, cy] if fx > 0.0 && fy > 0.0 && v.iter().all(|x| x.is_finite()) => {
            Ok(Intrinsics {
                fx,
                fy,
                cx,
                cy,
                ..Intrinsics::default()
            })
        }
        _ => Err(format!(
            "--intrinsics `{s}`: expected four numbers fx,fy,cx,cy (finite, fx and fy > 0)"
        )),
    }
}

/// Why a capture gave no segment, and what to try: the support plane's size, and whether
/// anything lay above it.
fn no_segments(
    name: &str,
    cloud: &PointCloud,
    seg: &vision::segment::Segmentation,
    params: &vision::segment::SegmentParams,
) -> String {
    let plane = &seg.plane;
    // Shoelace formula over the inliers' convex outline (in metres, in the plane).
    let h = &plane.hull;
    let area = (0..h.len())
        .map(|i| {
            let (a, b) = (h[i], h[(i + 1) % h.len()]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f64>()
        .abs()
        / 2.0;
    let share = 100.0 * plane.inliers.len() as f64 / cloud.valid_count().max(1) as f64;
    // A table top is larger than a tenth of a square metre; a box's face is not.
    let small = if area < 0.1 {
        ", smaller than a table top"
    } else {
        ""
    };
    let support = format!(
        "the support plane has {} inliers ({share:.0}% of the valid points) over {area:.2} m^2{small}",
        plane.inliers.len()
    );
    if seg.candidates == 0 {
        format!(
            "{name}: no segments: {support}, and no point lies {:.1} to {:.0} cm above it, {}inside \
             its outline and nearer than {:.1} m; if that plane is an object's face or a wall \
             rather than the table, use a capture that shows more of the table around the objects",
            params.min_height * 100.0,
            params.max_height * 100.0,
            if params.edge_margin > 0.0 {
                format!("{:.1} cm ", params.edge_margin * 100.0)
            } else {
                String::new()
            },
            params.max_range
        )
    } else {
        format!(
            "{name}: no segments: {support}; the {} points above it formed no segment of at least \
             {} points lower than {:.0} cm; try --method euclidean",
            seg.candidates,
            params.min_segment,
            params.max_object_height * 100.0
        )
    }
}

/// Runs `mlnc perceive`.
pub fn run(args: &PerceiveArgs) -> ExitCode {
    report::finish(run_inner(args))
}

fn run_inner(args: &PerceiveArgs) -> report::Result<()> {
    let capture = match &args.capture {
        _ if args.bundled => Path::new(models::BUNDLED_CAPTURE.0),
        Some(c) if !args.print_declarations => c.as_path(),
        _ => return report::stdout(vision::evidence::DECLARATIONS),
    };
    let mut inputs = vec![("capture", capture)];
    inputs.extend(args.rgb.iter().map(|c| ("colour image", c.as_path())));
    let outputs: Vec<(&str, &std::path::Path)> = [
        ("-o", &args.output),
        ("--png", &args.png),
        ("--labels", &args.labels),
    ]
    .into_iter()
    .filter_map(|(flag, p)| p.as_deref().map(|p| (flag, p)))
    .collect();
    super::output::check_outputs(&inputs, &outputs)?;
    if let Some(s) = &args.scene {
        if !is_constant(s) {
            return Err(
                format!("--scene `{s}` is not a constant (letters, digits, _ and -)").into(),
            );
        }
    }
    let params = settings(args)?;
    let t0 = Instant::now();
    let cloud = if args.bundled {
        vision::pcd::parse_pcd(models::BUNDLED_CAPTURE.1, models::BUNDLED_CAPTURE.0)
            .map_err(|e| e.to_string())?
    } else {
        load(args, capture, &params.intrinsics)?
    };
    let t_read = t0.elapsed().as_secs_f64();
    let name = capture.display().to_string();
    let p = perceive(&cloud, &params).map_err(|e| format!("{name}: {e}"))?;
    if p.segmentation.segments.is_empty() {
        report::warning(no_segments(&name, &cloud, &p.segmentation, &params.segment));
    }
    let scene = args
        .scene
        .as_deref()
        .or(args.model.and_then(|m| m.context()));
    let ev = p.evidence(scene);
    let db = ev.to_db(&name);
    let classified = match args.model {
        Some(which) => {
            let items: Vec<String> = (0..ev.items).map(item_name).collect();
            let config = mln_runtime::GibbsConfig {
                samples: args.samples as usize,
                seed: args.seed,
                ..Default::default()
            };
            let c = models::classify::classify(which, &db, &name, &items, &config)?;
            Some((which, c))
        }
        None => None,
    };
    // Every output is encoded before any is written, so that an encoding failure leaves the
    // old files; each is then replaced whole (`write_outputs` says which were written if one
    // fails).
    let t1 = Instant::now();
    let mut files: Vec<(&str, &std::path::Path, Vec<u8>)> = Vec::new();
    if let Some(path) = &args.output {
        files.push(("-o", path, db.clone().into_bytes()));
    }
    let mut t_png = 0.0;
    if let Some(path) = &args.png {
        let t = Instant::now();
        let captions = classified
            .as_ref()
            .map(|(_, c)| super::classify::captions(c));
        let title = classified.as_ref().map(|(w, _)| format!("mlnc: {w} model"));
        let bytes = p
            .render_with(&cloud, |o| {
                if let Some(t) = title {
                    o.title = t;
                }
                let Some(captions) = &captions else { return };
                for m in o.marks.iter_mut() {
                    let k = m.label as usize - 2;
                    if let Some(caption) = captions.get(k) {
                        let name = item_name(k);
                        let shapes = m.text.strip_prefix(&name).unwrap_or("").trim();
                        m.text = format!("{name} {caption} {shapes}");
                        m.caption = Some(caption.clone());
                    }
                }
            })
            .png_bytes()
            .map_err(|e| format!("--png {}: {e}", path.display()))?;
        files.push(("--png", path, bytes));
        t_png = t.elapsed().as_secs_f64();
    }
    let mut t_labels = 0.0;
    if let Some(path) = &args.labels {
        let t = Instant::now();
        let bytes = vision::pcd::pcd_bytes(&p.labelled_cloud(&cloud), PcdFormat::Binary);
        files.push(("--labels", path, bytes));
        t_labels = t.elapsed().as_secs_f64();
    }
    if args.bundled {
        if let Some(dir) = args.png.as_deref().and_then(Path::parent) {
            std::fs::create_dir_all(dir)
                .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        }
    }
    super::output::write_outputs(&files)?;
    if let Some((which, c)) = &classified {
        let segments: Vec<(usize, [f64; 3])> = p
            .segmentation
            .segments
            .iter()
            .map(|s| (s.points.len(), [s.centroid.x, s.centroid.y, s.centroid.z]))
            .collect();
        let reports = super::classify::item_reports(&ev, c, &segments);
        let (samples, seed) = (args.samples as usize, args.seed);
        let text = if args.json {
            super::classify::json(*which, &name, samples, seed, &reports)
        } else {
            super::classify::text(*which, &name, samples, seed, &reports)
        };
        report::stdout(&text)?;
    } else if args.output.is_none() {
        report::stdout(&db)?;
    }
    let t_out = t1.elapsed().as_secs_f64();
    // The summary goes to stderr when the evidence itself goes to stdout.
    let mut s = describe(&name, &cloud, &p, &params);
    let t = &p.timings;
    let _ = writeln!(
        s,
        "timings ms: read {:.1}, grid {:.1}, plane {:.1}, segments {:.1}, shapes {:.1}, relations {:.1}, png {:.1}, labels {:.1}; perceive {:.1}, total {:.1}",
        t_read * 1e3,
        t.grid * 1e3,
        t.plane * 1e3,
        t.segments * 1e3,
        t.shapes * 1e3,
        t.relations * 1e3,
        t_png * 1e3,
        t_labels * 1e3,
        t.total() * 1e3,
        (t_read + t.total() + t_out) * 1e3
    );
    for (flag, path) in [("--png", &args.png), ("-o", &args.output)] {
        if let Some(path) = path {
            let _ = writeln!(s, "wrote {} ({flag})", path.display());
        }
    }
    if args.output.is_some() && classified.is_none() {
        report::stdout(&s)?;
    } else {
        report::summary(s.trim_end())?;
    }
    Ok(())
}

/// The summary's description of what was perceived: the cloud and its support plane, each
/// segment's shares, size and predicates, the rules in force and the relations.
fn describe(
    name: &str,
    cloud: &PointCloud,
    p: &vision::Perception,
    params: &PerceiveParams,
) -> String {
    let seg = &p.segmentation;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{name}: {} points ({} valid, {}), support plane {} inliers, normal ({:.2}, {:.2}, {:.2})",
        cloud.len(),
        cloud.valid_count(),
        if cloud.is_organized() {
            format!("organised {}x{}", cloud.width, cloud.height)
        } else {
            "unorganised".to_string()
        },
        seg.plane.inliers.len(),
        seg.plane.plane.normal.x,
        seg.plane.plane.normal.y,
        seg.plane.plane.normal.z
    );
    let _ = writeln!(
        s,
        "{} segments from {} candidate points:",
        seg.segments.len(),
        seg.candidates
    );
    for (k, sg) in seg.segments.iter().enumerate() {
        let c = sg.centroid;
        let sh = &p.shapes[k];
        let z = &p.sizes[k];
        let share = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.2}"));
        let preds: Vec<&str> = sh.predicates.iter().chain(&z.predicates).copied().collect();
        let _ = writeln!(
            s,
            "  {:7} {:6} points at ({:.2}, {:.2}, {:.2})  shares cyl {} circ {} sph {} pln {}  size {:.1} x {:.1} x {:.1} cm{}  {}",
            item_name(k),
            sg.points.len(),
            c.x,
            c.y,
            c.z,
            share(sh.cylinder.map(|x| x.1)),
            share(sh.circle.map(|x| x.1)),
            share(sh.sphere.map(|x| x.1)),
            share(sh.plane.map(|x| x.1)),
            z.length * 100.0,
            z.width * 100.0,
            z.height * 100.0,
            sh.circle_radius()
                .map_or(String::new(), |r| format!(" circle r {:.1} cm", r * 100.0)),
            if preds.is_empty() {
                "-".to_string()
            } else {
                preds.join(" ")
            }
        );
    }
    if !seg.segments.is_empty() {
        let rules: Vec<String> = params
            .shapes
            .rules()
            .iter()
            .map(|(_, pred, cond)| format!("{pred} if {cond}"))
            .collect();
        let _ = writeln!(
            s,
            "shape rules: {}; {}",
            rules.join("; "),
            params.shapes.share_meaning()
        );
        let sizes: Vec<String> = params
            .size
            .rules()
            .iter()
            .map(|(pred, cond)| format!("{pred} if {cond}"))
            .collect();
        let _ = writeln!(
            s,
            "size rules: {}; size = length x width of the footprint on the table x height above it",
            sizes.join("; ")
        );
    }
    let touching = format!(
        "{} samePart (touching within {} m, written both ways)",
        p.same_part.len(),
        params.parts.max_distance
    );
    let _ = match &p.relations {
        Ok(r) => writeln!(
            s,
            "relations: {} isLeftTo (+ as many isRightTo), {} isAbove (farther back across the \
             table, higher in the image; not stacking), {touching}",
            r.left_of.len(),
            r.above.len()
        ),
        Err(e) => writeln!(s, "relations: none ({e}); {touching}"),
    };
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intrinsics_are_four_finite_numbers() {
        let k = parse_intrinsics("525,525,319.5,239.5").unwrap();
        assert_eq!((k.fx, k.fy, k.cx, k.cy), (525.0, 525.0, 319.5, 239.5));
        for bad in [
            "nan,525,319.5,239.5",
            "525,inf,319.5,239.5",
            "525,525,nan,239.5",
            "525,525,319.5,-inf",
            "0,525,1,1",
            "525,525,1",
            "525,525,1,1,1",
            "a,b,c,d",
        ] {
            let e = parse_intrinsics(bad).unwrap_err();
            assert!(e.starts_with(&format!("--intrinsics `{bad}`")), "{e}");
        }
    }
}
