//! A plotters drawing backend over vision's RGB [`Canvas`], so `mlnc eval` writes its pictures
//! as PNG from the same drawing code as the SVG ones. Text is lettered in vision's 5x7 bitmap
//! font (lower case; plotters' own bitmap backend needs a font library to letter at all), at
//! an integer scale chosen from the requested size. Pixels only: the same picture gives the
//! same bytes.

use plotters::coord::Shift;
use plotters::prelude::{DrawingArea, IntoDrawingArea};
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendTextStyle, DrawingBackend, DrawingErrorKind,
};
use std::cell::RefCell;
use std::rc::Rc;
use vision::render::Canvas;

/// Never fails: drawing into memory.
#[derive(Debug)]
pub struct NoError;

impl std::fmt::Display for NoError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("no error")
    }
}

impl std::error::Error for NoError {}

/// A canvas that plotters draws on (shared, so the picture outlives plotters' drawing area).
pub struct CanvasBackend {
    canvas: Rc<RefCell<Canvas>>,
}

/// Draws a `width` x `height` picture with `draw` and returns it as PNG bytes.
pub fn png(
    (width, height): (u32, u32),
    draw: impl FnOnce(&DrawingArea<CanvasBackend, Shift>) -> Result<(), String>,
) -> Result<Vec<u8>, String> {
    let backend = CanvasBackend::new(width, height);
    let canvas = Rc::clone(&backend.canvas);
    draw(&backend.into_drawing_area())?;
    canvas.borrow().png_bytes()
}

type Res = Result<(), DrawingErrorKind<NoError>>;

/// Pixels per font pixel for a plotters font size (12 px text -> 1, 18 px -> 2).
fn scale(size: f64) -> usize {
    ((size / 10.0).round() as usize).max(1)
}

impl CanvasBackend {
    /// A white `width` x `height` canvas.
    pub fn new(width: u32, height: u32) -> Self {
        let canvas = Canvas::new(width as usize, height as usize, [255, 255, 255]);
        CanvasBackend {
            canvas: Rc::new(RefCell::new(canvas)),
        }
    }

    fn blend(&mut self, (x, y): BackendCoord, c: BackendColor) {
        let mut canvas = self.canvas.borrow_mut();
        let (w, h) = (canvas.width as i32, canvas.height as i32);
        if c.alpha <= 0.0 || x < 0 || y < 0 || x >= w || y >= h {
            return;
        }
        let px = y as usize * canvas.width + x as usize;
        canvas.blend(px, [c.rgb.0, c.rgb.1, c.rgb.2], c.alpha.min(1.0) as f32);
    }
}

impl DrawingBackend for CanvasBackend {
    type ErrorType = NoError;

    fn get_size(&self) -> (u32, u32) {
        let c = self.canvas.borrow();
        (c.width as u32, c.height as u32)
    }

    fn ensure_prepared(&mut self) -> Res {
        Ok(())
    }

    fn present(&mut self) -> Res {
        Ok(())
    }

    fn draw_pixel(&mut self, point: BackendCoord, color: BackendColor) -> Res {
        self.blend(point, color);
        Ok(())
    }

    fn draw_text<S: BackendTextStyle>(&mut self, text: &str, style: &S, pos: BackendCoord) -> Res {
        let color = style.color();
        let (w, h) = text_size(text, style.size());
        let dx = match style.anchor().h_pos {
            HPos::Left => 0,
            HPos::Center => -(w as i32) / 2,
            HPos::Right => -(w as i32),
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0,
            VPos::Center => -(h as i32) / 2,
            VPos::Bottom => -(h as i32),
        };
        // Letter into a mask (vision's font writes whole pixels), then copy it turned.
        let mut mask = Canvas::new(w as usize, h as usize, [0, 0, 0]);
        mask.text(0, 0, text, scale(style.size()), [255, 255, 255]);
        let turn = style.transform();
        for y in 0..h as i32 {
            for x in 0..w as i32 {
                if mask.rgb[(y as usize * mask.width + x as usize) * 3] == 0 {
                    continue;
                }
                let (tx, ty) = turn.transform(x + dx, y + dy);
                self.blend((pos.0 + tx, pos.1 + ty), color);
            }
        }
        Ok(())
    }

    fn estimate_text_size<S: BackendTextStyle>(
        &self,
        text: &str,
        style: &S,
    ) -> Result<(u32, u32), DrawingErrorKind<NoError>> {
        Ok(text_size(text, style.size()))
    }
}

/// Width and height in pixels of `text` in the bitmap font at `size`.
pub fn text_size(text: &str, size: f64) -> (u32, u32) {
    let s = scale(size);
    (Canvas::text_width(text, s).max(1) as u32, (7 * s) as u32)
}

#[cfg(test)]
mod tests {
    use super::*;
    use plotters::prelude::*;
    use plotters_backend::FontTransform;

    /// Text lands where plotters anchors it, in its colour, and a turned label is tall.
    #[test]
    fn text_is_lettered_at_its_anchor_and_turned() {
        let mut b = CanvasBackend::new(80, 80);
        let style = TextStyle::from(("sans-serif", 12).into_font()).color(&RED);
        b.draw_text("ab", &style, (10, 10)).unwrap();
        let red = |b: &CanvasBackend, x: usize, y: usize| {
            let o = (y * 80 + x) * 3;
            b.canvas.borrow().rgb[o..o + 3] == [255, 0, 0]
        };
        // `a` has its top two rows empty and a bar at row 2, columns 1-3.
        assert!(red(&b, 11, 12) && !red(&b, 11, 10), "the glyph's own rows");
        let inked = |b: &CanvasBackend| {
            let mut xs = (usize::MAX, 0);
            let mut ys = (usize::MAX, 0);
            for y in 0..80 {
                for x in 0..80 {
                    if b.canvas.borrow().rgb[(y * 80 + x) * 3 + 1] < 128 {
                        xs = (xs.0.min(x), xs.1.max(x));
                        ys = (ys.0.min(y), ys.1.max(y));
                    }
                }
            }
            (xs.1 + 1 - xs.0, ys.1 + 1 - ys.0)
        };
        assert_eq!(inked(&b), (11, 7), "two glyphs of 5 px and a gap, 7 rows");
        let mut turned = CanvasBackend::new(80, 80);
        let up = style.transform(FontTransform::Rotate270);
        turned.draw_text("ab", &up, (40, 40)).unwrap();
        assert_eq!(inked(&turned), (7, 11), "turned a quarter");
    }
}
