//! The scene picture: the capture as the camera saw it, the support plane shaded, each segment
//! tinted and outlined in its own colour with its item name and shapes, and the relations as
//! arrows (isLeftTo orange, isAbove cyan) between segment centres.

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

    /// Text in the 5x7 font scaled by `scale`, top-left at (x, y); unknown characters are
    /// skipped as blanks.
    pub fn text(&mut self, x: isize, y: isize, s: &str, scale: usize, c: [u8; 3]) {
        let mut cx = x;
        for ch in s.chars() {
            if let Some(g) = glyph(ch) {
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
}

/// Width of the legend panel right of the image.
pub const PANEL: usize = 250;

/// Draws the scene: `base` colours per pixel (None = no data), `labels` per pixel (0 none,
/// 1 plane, 2.. segments), the segment marks (numbered on the image, described in a panel on
/// the right together with `notes`) and relation arrows `(from label, to label, is_above)`.
pub fn draw_scene(
    width: usize,
    height: usize,
    base: &[Option<[u8; 3]>],
    labels: &[u32],
    marks: &[SegmentMark],
    arrows: &[(u32, u32, bool)],
    notes: &[String],
) -> Canvas {
    let full = width + PANEL;
    let mut cv = Canvas::new(full, height, [24, 24, 28]);
    for px in 0..width * height {
        if let Some(c) = base[px] {
            let o = ((px / width) * full + px % width) * 3;
            cv.rgb[o..o + 3].copy_from_slice(&c);
        }
    }
    // Plane shading, then segment tint and outline.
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
    let center = |l: u32| marks.iter().find(|m| m.label == l).map(|m| m.center);
    let scale = if width >= 480 { 2 } else { 1 };
    for &(a, b, above) in arrows {
        if let (Some(ca), Some(cb)) = (center(a), center(b)) {
            // Shorten so the heads do not hide the labels.
            let (dx, dy) = (cb[0] - ca[0], cb[1] - ca[1]);
            let len = (dx * dx + dy * dy).sqrt().max(1e-9);
            let cut = (12.0 * scale as f64).min(len * 0.3);
            let a2 = [ca[0] + dx / len * cut, ca[1] + dy / len * cut];
            let b2 = [cb[0] - dx / len * cut, cb[1] - dy / len * cut];
            let col = if above { ABOVE_COLOR } else { LEFT_COLOR };
            cv.arrow(a2, b2, 1.0 + scale as f64, col);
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
    }
    // Legend panel.
    let x0 = width as isize + 8;
    let line = 12isize;
    let mut y = 8isize;
    cv.text(x0, y, "mlnc perceive", 2, [230, 230, 230]);
    y += 22;
    cv.rect(x0, y, 10, 8, [60, 110, 255]);
    cv.text(x0 + 16, y, "support plane", 1, [140, 170, 255]);
    y += line;
    for (name, color) in [("isleftto", LEFT_COLOR), ("isabove", ABOVE_COLOR)] {
        let mid = y as f64 + 3.0;
        cv.line([x0 as f64, mid], [x0 as f64 + 10.0, mid], 2.0, color);
        cv.text(x0 + 16, y, name, 1, color);
        y += line;
    }
    y += 6;
    for m in marks {
        if y > height as isize - 2 * line {
            cv.text(x0, y, "...", 1, [200, 200, 200]);
            break;
        }
        let c = segment_color(m.label as usize - 2);
        cv.rect(x0, y, 10, 8, c);
        cv.text(x0 + 16, y, &m.text, 1, c);
        y += line;
    }
    y += 6;
    for n in notes {
        if y > height as isize - line {
            break;
        }
        cv.text(x0, y, n, 1, [200, 200, 200]);
        y += line;
    }
    cv
}
