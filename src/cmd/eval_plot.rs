//! The pictures of `mlnc eval --out`: a confusion matrix per system and the learning curve,
//! each as SVG (labels as text) and PNG (through [`super::eval_png`], lettered in vision's
//! bitmap font: plotters' bitmap backend cannot letter without a font library, and fonts
//! would weigh on the build). One drawing function per picture serves both formats.

use super::eval_png;
use mln_runtime::eval::{Confusion, Report, mean_std};
use plotters::coord::Shift;
use plotters::prelude::*;

type Res = Result<(), String>;

fn err(e: impl std::fmt::Display) -> String {
    format!("cannot draw: {e}")
}

/// A picture's files: `(file name, bytes)`, written by the caller with the other outputs.
pub type Files = Vec<(String, Vec<u8>)>;

/// A picture's file stem for a system's name: its words, lower case, joined by `-`
/// (`MLN (table model)` -> `mln-table-model`, `Naive Bayes` -> `naive-bayes`).
pub fn slug(name: &str) -> String {
    let words: Vec<String> = name
        .split(|c: char| !c.is_ascii_alphanumeric())
        .filter(|w| !w.is_empty())
        .map(str::to_lowercase)
        .collect();
    words.join("-")
}

/// Writes `files` into the folder `out` (`--out`), each replaced whole (a kill mid-write leaves
/// the old file), a failure naming what was and was not written.
pub fn write_in(out: &std::path::Path, files: Files) -> Result<(), String> {
    let paths: Vec<std::path::PathBuf> = files.iter().map(|(name, _)| out.join(name)).collect();
    let outputs: Vec<(&str, &std::path::Path, Vec<u8>)> = paths
        .iter()
        .zip(files)
        .map(|(p, (_, bytes))| ("--out", p.as_path(), bytes))
        .collect();
    super::output::write_outputs(&outputs)
}

/// `<stem>.svg` and `<stem>.png`.
fn both(stem: &str, svg: String, png: Vec<u8>) -> Files {
    vec![
        (format!("{stem}.svg"), svg.into_bytes()),
        (format!("{stem}.png"), png),
    ]
}

/// `<stem>.svg` and `<stem>.png`, the summed confusion matrix.
pub fn confusion(stem: &str, title: &str, c: &Confusion) -> Result<Files, String> {
    let used = c.used();
    let cell = 44u32;
    let (left, top) = (90u32, 70u32);
    let side = cell * used.len() as u32;
    let title = format!("{title}: rows truth, columns predicted");
    let title_w = eval_png::text_size(&title, 14.0).0 + 20;
    let size = ((left + side + 20).max(title_w), top + side + 20);
    let mut svg = String::new();
    draw_confusion(
        &SVGBackend::with_string(&mut svg, size).into_drawing_area(),
        &title,
        c,
        &used,
        cell,
        (left, top),
    )?;
    let png = eval_png::png(size, |root| {
        draw_confusion(root, &title, c, &used, cell, (left, top))
    })?;
    Ok(both(stem, svg, png))
}

fn draw_confusion<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    c: &Confusion,
    used: &[usize],
    cell: u32,
    (left, top): (u32, u32),
) -> Res {
    root.fill(&WHITE).map_err(err)?;
    let font = ("sans-serif", 14).into_font();
    let small = ("sans-serif", 12).into_font();
    let at = |i: usize| i as i32 * cell as i32;
    let (l, t) = (left as i32, top as i32);
    root.draw(&Text::new(title.to_string(), (10, 10), font.clone()))
        .map_err(err)?;
    for (r, &tr) in used.iter().enumerate() {
        let row_total: u64 = c.counts[tr].iter().sum();
        root.draw(&Text::new(
            c.classes[tr].clone(),
            (8, t + at(r) + cell as i32 / 2 - 6),
            small.clone(),
        ))
        .map_err(err)?;
        for (k, &pr) in used.iter().enumerate() {
            let n = c.counts[tr][pr];
            // Shade by the share of the true class's items.
            let share = if row_total > 0 {
                n as f64 / row_total as f64
            } else {
                0.0
            };
            let v = (255.0 * (1.0 - 0.85 * share)) as u8;
            let (x0, y0) = (l + at(k), t + at(r));
            root.draw(&Rectangle::new(
                [(x0, y0), (x0 + cell as i32, y0 + cell as i32)],
                RGBColor(v, v, 255).filled(),
            ))
            .map_err(err)?;
            root.draw(&Rectangle::new(
                [(x0, y0), (x0 + cell as i32, y0 + cell as i32)],
                BLACK.stroke_width(1),
            ))
            .map_err(err)?;
            root.draw(&Text::new(
                n.to_string(),
                (x0 + 8, y0 + cell as i32 / 2 - 6),
                small.clone(),
            ))
            .map_err(err)?;
        }
    }
    for (k, &pr) in used.iter().enumerate() {
        let name: String = c.classes[pr].chars().take(6).collect();
        root.draw(&Text::new(name, (l + at(k) + 2, t - 18), small.clone()))
            .map_err(err)?;
    }
    root.present().map_err(err)
}

/// `<stem>.svg` and `<stem>.png`: mean accuracy (± one standard deviation as error
/// bars) against the training fraction, one line per system.
pub fn learning_curve(stem: &str, r: &Report) -> Result<Files, String> {
    let size = (640, 420);
    let mut svg = String::new();
    draw_curve(
        &SVGBackend::with_string(&mut svg, size).into_drawing_area(),
        r,
    )?;
    let png = eval_png::png(size, |root| draw_curve(root, r))?;
    Ok(both(stem, svg, png))
}

fn draw_curve<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, r: &Report) -> Res {
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!("Learning curve: accuracy of {}", r.query),
            ("sans-serif", 18),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0f64..1.05, 0.0f64..1.0)
        .map_err(err)?;
    chart
        .configure_mesh()
        .light_line_style(RGBColor(238, 238, 238))
        .x_desc("fraction of the training scenes")
        .y_desc("accuracy")
        .draw()
        .map_err(err)?;
    let colours = [BLUE, RED, GREEN, MAGENTA];
    for (s, sys) in r.systems.iter().enumerate() {
        let colour = colours[s % colours.len()];
        let points: Vec<(f64, f64, f64)> = r
            .curve
            .iter()
            .filter_map(|p| {
                mean_std(p.accuracy[s].iter().copied()).map(|(m, sd)| (p.fraction, m, sd))
            })
            .collect();
        chart
            .draw_series(LineSeries::new(
                points.iter().map(|&(x, y, _)| (x, y)),
                colour.stroke_width(2),
            ))
            .map_err(err)?
            .label(sys.name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
        chart
            .draw_series(
                points
                    .iter()
                    .map(|&(x, y, _)| Circle::new((x, y), 3, colour.filled())),
            )
            .map_err(err)?;
        chart
            .draw_series(points.iter().map(|&(x, y, sd)| {
                PathElement::new(vec![(x, (y - sd).max(0.0)), (x, (y + sd).min(1.0))], colour)
            }))
            .map_err(err)?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE)
        .border_style(BLACK)
        .position(SeriesLabelPosition::LowerRight)
        .draw()
        .map_err(err)?;
    root.present().map_err(err)
}
