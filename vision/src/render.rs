//! The scene picture: the capture as the camera saw it, the support plane shaded, each segment
//! tinted and outlined in its own colour with its item name and shapes, and the relations as
//! arrows (isLeftTo orange, isAbove cyan) between segment centres, each drawn a little to the
//! right of its direction so that two arrows between the same items stay apart.
//!
//! The legend on the right says what the marks mean: `isAbove` is "farther back across the
//! table" (higher in the image), not stacking; `cyl circ sph pln` are the shape predicates with
//! the rule that decides them; and a list that does not fit ends in "+N more".

use crate::font::glyph;
use std::path::Path;

/// An RGB image.
#[derive(Debug, Clone)]
pub struct Canvas {
    /// Width.
    pub width: usize,
    /// Height.
    pub height: usize,
    /// Pixels, row-major RGB.
    pub rgb: Vec<u8>,
}

/// A distinct colour per segment (golden-angle hues, saturated).
pub fn segment_color(k: usize) -> [u8; 3] {
    let h = (k as f64 * 137.508 + 20.0) % 360.0;
    hsv(h, 0.85, 1.0)
}

fn hsv(h: f64, s: f64, v: f64) -> [u8; 3] {
    let c = v * s;
    let x = c * (1.0 - ((h / 60.0) % 2.0 - 1.0).abs());
    let m = v - c;
    let (r, g, b) = match (h / 60.0) as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    [
        ((r + m) * 255.0) as u8,
        ((g + m) * 255.0) as u8,
        ((b + m) * 255.0) as u8,
    ]
}

/// Colour of orange isLeftTo arrows.
pub const LEFT_COLOR: [u8; 3] = [255, 150, 20];
/// Colour of cyan isAbove arrows.
pub const ABOVE_COLOR: [u8; 3] = [40, 220, 255];

impl Canvas {
    /// A canvas filled with one colour.
    pub fn new(width: usize, height: usize, fill: [u8; 3]) -> Canvas {
        let mut rgb = Vec::with_capacity(width * height * 3);
        for _ in 0..width * height {
            rgb.extend_from_slice(&fill);
        }
        Canvas { width, height, rgb }
    }

    /// Sets a pixel (ignored outside the canvas).
    #[inline]
    pub fn put(&mut self, x: isize, y: isize, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            let o = (y as usize * self.width + x as usize) * 3;
            self.rgb[o..o + 3].copy_from_slice(&c);
        }
    }

    /// Blends a pixel towards `c` by `alpha` in 0..=1.
    #[inline]
    pub fn blend(&mut self, px: usize, c: [u8; 3], alpha: f32) {
        let o = px * 3;
        for k in 0..3 {
            let v = self.rgb[o + k] as f32 * (1.0 - alpha) + c[k] as f32 * alpha;
            self.rgb[o + k] = v as u8;
        }
    }

    /// A filled rectangle.
    pub fn rect(&mut self, x: isize, y: isize, w: usize, h: usize, c: [u8; 3]) {
        for yy in 0..h as isize {
            for xx in 0..w as isize {
                self.put(x + xx, y + yy, c);
            }
        }
    }

    /// Text in the 5x7 font scaled by `scale`, top-left at (x, y); capitals are drawn as
    /// lower case (the font has no capitals), other unknown characters as blanks.
    pub fn text(&mut self, x: isize, y: isize, s: &str, scale: usize, c: [u8; 3]) {
        let mut cx = x;
        for ch in s.chars() {
            if let Some(g) = glyph(ch.to_ascii_lowercase()) {
                for (row, bits) in g.iter().enumerate() {
                    for col in 0..5 {
                        if bits & (0x10 >> col) != 0 {
                            self.rect(
                                cx + (col * scale) as isize,
                                y + (row * scale) as isize,
                                scale,
                                scale,
                                c,
                            );
                        }
                    }
                }
            }
            cx += (6 * scale) as isize;
        }
    }

    /// Width in pixels of `s` in the font.
    pub fn text_width(s: &str, scale: usize) -> usize {
        s.chars().count() * 6 * scale
    }

    /// A label: text on a dark box.
    pub fn label(&mut self, x: isize, y: isize, s: &str, scale: usize, c: [u8; 3]) {
        let w = Self::text_width(s, scale) + 2 * scale;
        let h = 9 * scale;
        for yy in 0..h as isize {
            for xx in 0..w as isize {
                let (px, py) = (x + xx, y + yy);
                if px >= 0 && py >= 0 && (px as usize) < self.width && (py as usize) < self.height {
                    self.blend(py as usize * self.width + px as usize, [0, 0, 0], 0.7);
                }
            }
        }
        self.text(x + scale as isize, y + scale as isize, s, scale, c);
    }

    /// A thick line.
    pub fn line(&mut self, a: [f64; 2], b: [f64; 2], thick: f64, c: [u8; 3]) {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = (dx * dx + dy * dy).sqrt().max(1e-9);
        let steps = (len * 2.0).ceil() as usize + 1;
        let r = (thick / 2.0).ceil() as isize;
        for s in 0..=steps {
            let t = s as f64 / steps as f64;
            let (x, y) = (a[0] + dx * t, a[1] + dy * t);
            for oy in -r..=r {
                for ox in -r..=r {
                    if ((ox * ox + oy * oy) as f64) <= (thick / 2.0).powi(2) + 0.5 {
                        self.put(x.round() as isize + ox, y.round() as isize + oy, c);
                    }
                }
            }
        }
    }

    /// An arrow from `a` to `b` with a head at `b`.
    pub fn arrow(&mut self, a: [f64; 2], b: [f64; 2], thick: f64, c: [u8; 3]) {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = (dx * dx + dy * dy).sqrt();
        if len < 1.0 {
            return;
        }
        let (ux, uy) = (dx / len, dy / len);
        let head = (len * 0.3).min(14.0);
        self.line(a, b, thick, c);
        for s in [-1.0, 1.0] {
            let hx = b[0] - head * ux + s * head * 0.5 * uy;
            let hy = b[1] - head * uy - s * head * 0.5 * ux;
            self.line(b, [hx, hy], thick, c);
        }
    }

    /// Writes the canvas as an 8-bit RGB PNG (see [`Canvas::png_bytes`]).
    pub fn save_png(&self, path: impl AsRef<Path>) -> Result<(), String> {
        let path = path.as_ref();
        let bytes = self
            .png_bytes()
            .map_err(|e| format!("{}: {e}", path.display()))?;
        std::fs::write(path, bytes).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// Encodes the canvas as an 8-bit RGB PNG in memory, so that a caller can write it the way
    /// it writes its other outputs (all at once, or not at all).
    pub fn png_bytes(&self) -> Result<Vec<u8>, String> {
        let mut bytes = Vec::new();
        let mut enc = png::Encoder::new(&mut bytes, self.width as u32, self.height as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Fast);
        let mut w = enc.write_header().map_err(|e| e.to_string())?;
        w.write_image_data(&self.rgb).map_err(|e| e.to_string())?;
        w.finish().map_err(|e| e.to_string())?;
        Ok(bytes)
    }
}

/// What to draw for one segment.
#[derive(Debug, Clone)]
pub struct SegmentMark {
    /// Label value in the label image (2..).
    pub label: u32,
    /// Text (item name and shapes).
    pub text: String,
    /// Centre pixel.
    pub center: [f64; 2],
    /// Drawn under the number on the image (e.g. the class a model gave the segment).
    pub caption: Option<String>,
}

/// One relation arrow: from one label to another (label values as in [`SegmentMark`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Arrow {
    /// Label of the subject.
    pub from: u32,
    /// Label of the object.
    pub to: u32,
    /// `isAbove` (cyan) rather than `isLeftTo` (orange).
    pub above: bool,
}

/// What the picture shows over the capture, and the legend's text.
#[derive(Debug, Clone, Default)]
pub struct Overlay {
    /// The legend's title (`mlnc perceive` when empty).
    pub title: String,
    /// The segments, numbered on the image and listed in the legend.
    pub marks: Vec<SegmentMark>,
    /// The relation arrows.
    pub arrows: Vec<Arrow>,
    /// The shape key: one `(abbreviation, predicate, condition)` per shape predicate (see
    /// `ShapeParams::rules`), then a line on what a share is.
    pub shape_rules: Vec<(String, String, String)>,
    /// What a share is (one line, wrapped to the panel).
    pub share_meaning: String,
    /// The relations as `(subject number, relation, object number)`, in the legend's order.
    pub relations: Vec<(usize, &'static str, usize)>,
    /// Notes after the relations (e.g. why there are none).
    pub notes: Vec<String>,
}

/// Width of the legend panel right of the image.
pub const PANEL: usize = 250;

/// Characters of the scale-1 font that fit on one legend line.
pub const PANEL_COLUMNS: usize = (PANEL - 12) / 6;

/// Height of one legend line (scale-1 font) in pixels.
pub const LINE: usize = 12;

/// One line of the legend: its text, colour, top edge and an optional colour swatch or line
/// sample left of the text.
#[derive(Debug, Clone, PartialEq)]
pub struct LegendLine {
    /// The text.
    pub text: String,
    /// Its colour.
    pub color: [u8; 3],
    /// Left edge in pixels.
    pub x: isize,
    /// Top edge in pixels.
    pub y: isize,
    /// A swatch (box) or a line sample drawn left of the text, in this colour.
    pub sample: Option<Sample>,
}

/// What is drawn left of a legend line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Sample {
    /// A filled box (segments, the support plane).
    Swatch([u8; 3]),
    /// A short line (relations).
    Stroke([u8; 3]),
}

/// Greedy word wrap of `s` into lines of at most `cols` characters (a longer word is a line of
/// its own); continuation lines start with `indent`.
pub fn wrap(s: &str, cols: usize, indent: &str) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let mut cur = String::new();
    let mut words = 0;
    for w in s.split_whitespace() {
        if words > 0 && cur.chars().count() + 1 + w.chars().count() > cols {
            out.push(std::mem::take(&mut cur));
            words = 0;
        }
        if words == 0 {
            if !out.is_empty() {
                cur.push_str(indent);
            }
        } else {
            cur.push(' ');
        }
        cur.push_str(w);
        words += 1;
    }
    if words > 0 {
        out.push(cur);
    }
    out
}

/// The relation list as legend lines of at most `cols` characters: one line per subject and
/// relation (`3 isabove 1 2 5`, wrapped onto more such lines when long), each with the number of
/// relations it shows.
pub fn relation_lines(rels: &[(usize, &str, usize)], cols: usize) -> Vec<(String, usize)> {
    let mut out: Vec<(String, usize)> = Vec::new();
    let mut last: Option<(usize, &str)> = None;
    for &(a, name, b) in rels {
        let obj = b.to_string();
        let fits = out
            .last()
            .is_some_and(|(l, _)| l.chars().count() + 1 + obj.len() <= cols);
        if last == Some((a, name)) && fits {
            let (l, n) = out.last_mut().expect("a line to extend");
            l.push(' ');
            l.push_str(&obj);
            *n += 1;
        } else {
            out.push((format!("{a} {name} {obj}"), 1));
        }
        last = Some((a, name));
    }
    out
}

/// The first lines of a list that fit in `rows` lines: all of them when they fit; otherwise
/// `rows - 1` of them and a last line "+N more{what}", N being the sum of the counts (the
/// second field) of the lines left out. Returns the lines to draw and N.
pub fn fit_lines(lines: Vec<(String, usize)>, rows: usize, what: &str) -> (Vec<String>, usize) {
    if lines.len() <= rows {
        return (lines.into_iter().map(|l| l.0).collect(), 0);
    }
    if rows == 0 {
        return (Vec::new(), lines.iter().map(|l| l.1).sum());
    }
    let kept = rows - 1;
    let more: usize = lines[kept..].iter().map(|l| l.1).sum();
    let mut out: Vec<String> = lines.into_iter().take(kept).map(|l| l.0).collect();
    out.push(format!("+{more} more{what}"));
    (out, more)
}

/// Colour of the legend's plain text.
const TEXT_COLOR: [u8; 3] = [200, 200, 200];

/// Lays out the legend panel of a picture `height` pixels high whose panel starts at `x0`:
/// the title's height, then the key (plane, relations with their meaning, shapes with their
/// rule), the segments and the relations, each list cut to the room left with "+N more".
pub fn legend_layout(overlay: &Overlay, x0: isize, height: usize) -> Vec<LegendLine> {
    let mut out = Vec::new();
    let mut y = 30isize;
    let line = LINE as isize;
    let push = |out: &mut Vec<LegendLine>,
                y: &mut isize,
                text: String,
                color: [u8; 3],
                sample: Option<Sample>| {
        let x = if sample.is_some() { x0 + 16 } else { x0 };
        out.push(LegendLine {
            text,
            color,
            x,
            y: *y,
            sample,
        });
        *y += line;
    };
    push(
        &mut out,
        &mut y,
        "support plane".into(),
        [140, 170, 255],
        Some(Sample::Swatch([60, 110, 255])),
    );
    for (text, more, color) in [
        ("isleftto: left of it in the image", None, LEFT_COLOR),
        (
            "isabove: farther back on the table",
            Some("(higher in the image; not stacked)"),
            ABOVE_COLOR,
        ),
    ] {
        push(
            &mut out,
            &mut y,
            text.into(),
            color,
            Some(Sample::Stroke(color)),
        );
        if let Some(m) = more {
            let x = x0 + 16;
            out.push(LegendLine {
                text: m.into(),
                color,
                x,
                y,
                sample: None,
            });
            y += line;
        }
    }
    y += 6;
    for (abbr, pred, cond) in &overlay.shape_rules {
        let text = format!("{abbr} = {pred} if {cond}");
        for l in wrap(&text, PANEL_COLUMNS, "    ") {
            push(&mut out, &mut y, l, TEXT_COLOR, None);
        }
    }
    for l in wrap(&overlay.share_meaning, PANEL_COLUMNS, "  ") {
        push(&mut out, &mut y, l, [150, 150, 150], None);
    }
    y += 6;
    // Rows left: the segments take what they need (the relations keep at least two lines
    // when there are any), the relations and notes the rest.
    let rows_left = |y: isize| ((height as isize - y) / line).max(0) as usize;
    let rel = relation_lines(&overlay.relations, PANEL_COLUMNS);
    let reserve = (rel.len() + overlay.notes.len()).min(2);
    let seg_rows = rows_left(y).saturating_sub(reserve);
    let seg_lines = overlay
        .marks
        .iter()
        .map(|m| (m.text.clone(), 1))
        .collect::<Vec<_>>();
    let (shown, _) = fit_lines(seg_lines, seg_rows, " items");
    for (k, text) in shown.into_iter().enumerate() {
        match overlay.marks.get(k).filter(|m| m.text == text) {
            Some(m) => {
                let c = segment_color(m.label as usize - 2);
                push(&mut out, &mut y, text, c, Some(Sample::Swatch(c)));
            }
            None => push(&mut out, &mut y, text, TEXT_COLOR, None),
        }
    }
    y += 6;
    let mut rest = rel;
    rest.extend(overlay.notes.iter().map(|n| (n.clone(), 0)));
    let (shown, _) = fit_lines(rest, rows_left(y), "");
    for text in shown {
        push(&mut out, &mut y, text, TEXT_COLOR, None);
    }
    out
}

/// Draws the scene: `base` colours per pixel (None = no data), `labels` per pixel (0 none,
/// 1 plane, 2.. segments), and the overlay: segment marks (numbered on the image, described in
/// the legend panel on the right), relation arrows and the legend's key and lists.
pub fn draw_scene(
    width: usize,
    height: usize,
    base: &[Option<[u8; 3]>],
    labels: &[u32],
    overlay: &Overlay,
) -> Canvas {
    let full = width + PANEL;
    let mut cv = Canvas::new(full, height, [24, 24, 28]);
    for px in 0..width * height {
        if let Some(c) = base[px] {
            let o = ((px / width) * full + px % width) * 3;
            cv.rgb[o..o + 3].copy_from_slice(&c);
        }
    }
    shade_segments(&mut cv, width, height, labels);
    let marks = &overlay.marks;
    let center = |l: u32| marks.iter().find(|m| m.label == l).map(|m| m.center);
    let scale = if width >= 480 { 2 } else { 1 };
    let thick = 1.0 + scale as f64;
    for arrow in &overlay.arrows {
        if let (Some(ca), Some(cb)) = (center(arrow.from), center(arrow.to)) {
            // Shorten so the heads do not hide the labels, and move each arrow to the right of
            // its direction (isAbove farther than isLeftTo): arrows between the same two items,
            // in opposite directions or of the two relations, then run side by side.
            let (dx, dy) = (cb[0] - ca[0], cb[1] - ca[1]);
            let len = (dx * dx + dy * dy).sqrt().max(1e-9);
            let (ux, uy) = (dx / len, dy / len);
            let cut = (12.0 * scale as f64).min(len * 0.3);
            let off = (thick + 2.0) * if arrow.above { 2.0 } else { 1.0 };
            let (ox, oy) = (-uy * off, ux * off);
            let a2 = [ca[0] + ux * cut + ox, ca[1] + uy * cut + oy];
            let b2 = [cb[0] - ux * cut + ox, cb[1] - uy * cut + oy];
            let col = if arrow.above { ABOVE_COLOR } else { LEFT_COLOR };
            cv.arrow(a2, b2, thick, col);
        }
    }
    for m in marks {
        let num = (m.label - 1).to_string();
        let w = Canvas::text_width(&num, scale) as f64;
        let c = segment_color(m.label as usize - 2);
        cv.label(
            (m.center[0] - w / 2.0) as isize,
            (m.center[1] - 4.5 * scale as f64) as isize,
            &num,
            scale,
            c,
        );
        if let Some(caption) = &m.caption {
            let cw = Canvas::text_width(caption, 1) as f64;
            cv.label(
                (m.center[0] - cw / 2.0) as isize,
                (m.center[1] + 6.0 * scale as f64) as isize,
                caption,
                1,
                c,
            );
        }
    }
    let x0 = width as isize + 8;
    let title = if overlay.title.is_empty() {
        "mlnc perceive"
    } else {
        &overlay.title
    };
    cv.text(x0, 8, title, 2, [230, 230, 230]);
    for l in legend_layout(overlay, x0, height) {
        match l.sample {
            Some(Sample::Swatch(c)) => cv.rect(x0, l.y, 10, 8, c),
            Some(Sample::Stroke(c)) => {
                let mid = l.y as f64 + 3.0;
                cv.line([x0 as f64, mid], [x0 as f64 + 10.0, mid], 2.0, c);
            }
            None => {}
        }
        cv.text(l.x, l.y, &l.text, 1, l.color);
    }
    cv
}

/// Shades the support plane, tints each segment and outlines it in its colour.
fn shade_segments(cv: &mut Canvas, width: usize, height: usize, labels: &[u32]) {
    let full = cv.width;
    for px in 0..width * height {
        let l = labels[px];
        let cp = (px / width) * full + px % width;
        if l == 1 {
            cv.blend(cp, [60, 110, 255], 0.35);
        } else if l >= 2 {
            cv.blend(cp, segment_color(l as usize - 2), 0.45);
        }
    }
    for y in 0..height {
        for x in 0..width {
            let l = labels[y * width + x];
            if l < 2 {
                continue;
            }
            let edge = [(1isize, 0isize), (-1, 0), (0, 1), (0, -1)]
                .iter()
                .any(|&(dx, dy)| {
                    let (xx, yy) = (x as isize + dx, y as isize + dy);
                    xx < 0
                        || yy < 0
                        || xx >= width as isize
                        || yy >= height as isize
                        || labels[yy as usize * width + xx as usize] != l
                });
            if edge {
                cv.put(x as isize, y as isize, segment_color(l as usize - 2));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn relation_lines_group_by_subject_and_wrap() {
        let rels = [
            (1, "isleftto", 2),
            (1, "isleftto", 3),
            (2, "isleftto", 3),
            (1, "isabove", 2),
        ];
        let lines = relation_lines(&rels, 40);
        assert_eq!(
            lines,
            vec![
                ("1 isleftto 2 3".to_string(), 2),
                ("2 isleftto 3".to_string(), 1),
                ("1 isabove 2".to_string(), 1),
            ]
        );
        // Narrow: one object per line, the subject and relation repeated.
        let narrow = relation_lines(&rels[..2], 13);
        assert_eq!(narrow[0].0, "1 isleftto 2");
        assert_eq!(narrow[1].0, "1 isleftto 3");
    }

    #[test]
    fn fit_lines_marks_what_it_leaves_out() {
        let lines: Vec<(String, usize)> = (0..5).map(|k| (format!("l{k}"), k + 1)).collect();
        assert_eq!(fit_lines(lines.clone(), 5, "").0.len(), 5);
        let (shown, more) = fit_lines(lines.clone(), 3, "");
        assert_eq!(shown, vec!["l0", "l1", "+12 more"]);
        assert_eq!(more, 3 + 4 + 5);
        assert_eq!(fit_lines(lines, 0, "").0, Vec::<String>::new());
    }

    /// Random relation lists and room: every relation is either on a drawn line or counted in
    /// "+N more", and the lines fit the room and the width.
    #[test]
    fn every_relation_is_shown_or_counted() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
        for _ in 0..300 {
            let n = rng.random_range(0..60);
            let mut rels: Vec<(usize, &str, usize)> = (0..n)
                .map(|_| {
                    let name = if rng.random_bool(0.5) {
                        "isleftto"
                    } else {
                        "isabove"
                    };
                    (rng.random_range(1..15), name, rng.random_range(1..15))
                })
                .collect();
            rels.sort_by_key(|r| (r.1, r.0));
            let cols = rng.random_range(14..40);
            let rows = rng.random_range(0..12);
            let lines = relation_lines(&rels, cols);
            let counts: Vec<usize> = lines.iter().map(|l| l.1).collect();
            assert_eq!(counts.iter().sum::<usize>(), n);
            assert!(lines.iter().all(|l| l.0.chars().count() <= cols));
            let (shown, more) = fit_lines(lines, rows, "");
            assert!(shown.len() <= rows);
            let drawn: usize = shown
                .iter()
                .filter(|l| !l.starts_with('+'))
                .map(|l| l.split(' ').count() - 2)
                .sum();
            assert_eq!(drawn + more, n, "{shown:?}");
            if more > 0 && rows > 0 {
                assert_eq!(shown.last().unwrap(), &format!("+{more} more"));
            }
        }
    }

    /// A small scene with many relations.
    fn busy_overlay(relations: usize) -> Overlay {
        let marks: Vec<SegmentMark> = (0..6)
            .map(|k| SegmentMark {
                label: k + 2,
                text: format!("item{} cyl", k + 1),
                center: [20.0 + 25.0 * k as f64, 40.0 + 10.0 * (k % 2) as f64],
                caption: None,
            })
            .collect();
        let mut o = Overlay {
            marks,
            shape_rules: vec![(
                "cyl".into(),
                "hasCylinder".into(),
                "cyl >= 0.50 and cyl >= pln + 0.10".into(),
            )],
            share_meaning: "share = fraction of points within 6 mm of the best fit".into(),
            ..Overlay::default()
        };
        for k in 0..relations {
            let (a, b) = (k % 6, (k / 6 + k % 6 + 1) % 6);
            o.relations.push((a + 1, "isabove", b + 1));
            o.arrows.push(Arrow {
                from: a as u32 + 2,
                to: b as u32 + 2,
                above: true,
            });
        }
        o.relations.sort_by_key(|r| r.0);
        o
    }

    fn decode(path: &std::path::Path) -> (usize, Vec<u8>) {
        let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
        let mut reader = dec.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        buf.truncate(info.buffer_size());
        (info.width as usize, buf)
    }

    /// The PNG shows the "+N more" line where the layout puts it: every pixel of that text, as
    /// the font draws it, has the text's colour in the written file, and the legend says what
    /// isAbove means.
    #[test]
    fn png_legend_shows_the_marker_and_the_key() {
        let (w, h) = (160, 240);
        let base = vec![Some([90, 90, 90]); w * h];
        let labels = vec![0; w * h];
        let overlay = busy_overlay(30);
        let layout = legend_layout(&overlay, w as isize + 8, h);
        let marker = layout
            .iter()
            .find(|l| l.text.ends_with(" more"))
            .expect("30 relations do not fit in 240 pixels");
        let more: usize = marker.text[1..marker.text.len() - 5].parse().unwrap();
        let shown: usize = layout
            .iter()
            .filter(|l| l.text.contains(" isabove "))
            .map(|l| l.text.split(' ').count() - 2)
            .sum();
        assert_eq!(shown + more, 30);
        assert!(layout.iter().all(|l| l.y + LINE as isize <= h as isize));
        assert!(
            layout
                .iter()
                .any(|l| l.text.starts_with("isabove: farther back"))
        );

        let dir = std::env::temp_dir().join(format!("vision-render-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("legend.png");
        draw_scene(w, h, &base, &labels, &overlay)
            .save_png(&path)
            .unwrap();
        let (width, rgb) = decode(&path);
        assert_eq!(width, w + PANEL);
        let mut reference = Canvas::new(width, h, [0, 0, 0]);
        reference.text(marker.x, marker.y, &marker.text, 1, [255, 255, 255]);
        let mut text_pixels = 0;
        for px in 0..width * h {
            if reference.rgb[px * 3] == 255 {
                text_pixels += 1;
                assert_eq!(&rgb[px * 3..px * 3 + 3], &marker.color, "pixel {px}");
            }
        }
        assert!(
            text_pixels > 50,
            "the marker is drawn ({text_pixels} pixels)"
        );
        std::fs::remove_dir_all(&dir).ok();
    }

    /// Two arrows between the same items in opposite directions do not overlap: each runs on
    /// its own side of the line between the centres.
    #[test]
    fn opposite_arrows_run_side_by_side() {
        let (w, h) = (200, 100);
        let base = vec![Some([0, 0, 0]); w * h];
        let labels = vec![0; w * h];
        let mut o = busy_overlay(0);
        o.marks.truncate(2);
        o.marks[0].center = [30.0, 50.0];
        o.marks[1].center = [170.0, 50.0];
        o.arrows = vec![
            Arrow {
                from: 2,
                to: 3,
                above: false,
            },
            Arrow {
                from: 3,
                to: 2,
                above: true,
            },
        ];
        let cv = draw_scene(w, h, &base, &labels, &o);
        let column = |x: usize, c: [u8; 3]| -> Vec<usize> {
            (0..h)
                .filter(|&y| cv.rgb[(y * cv.width + x) * 3..][..3] == c)
                .collect()
        };
        let left = column(100, LEFT_COLOR);
        let above = column(100, ABOVE_COLOR);
        assert!(!left.is_empty() && !above.is_empty());
        // Left to right runs below the centre line (its right), right to left above it.
        assert!(left.iter().all(|&y| y > 50), "{left:?}");
        assert!(above.iter().all(|&y| y < 50), "{above:?}");
    }
}
