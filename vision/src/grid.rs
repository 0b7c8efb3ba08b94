//! The image grid every 2D stage works on: the organised cloud's own grid, or a z-buffered
//! projection of an unorganised camera-frame cloud through pinhole intrinsics.

use crate::cloud::{PointCloud, is_finite};
use crate::depth::Intrinsics;

/// No point at this pixel.
pub const EMPTY: u32 = u32::MAX;

/// A `width x height` grid of point indices.
#[derive(Debug, Clone)]
pub struct Grid {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Point index per pixel (row-major), [`EMPTY`] where there is none.
    pub index: Vec<u32>,
    /// Pixel of every point (row-major pixel index), `EMPTY` for invalid points or points that
    /// lost the z-buffer to a nearer one.
    pub pixel_of: Vec<u32>,
    /// Whether the grid is the cloud's own (organised) or a projection.
    pub projected: bool,
}

impl Grid {
    /// The grid of a cloud: its own when organised, else a projection through `intr` when at
    /// least 80% of the valid points fall in front of the camera and inside the image and they
    /// cover at least 3% of its pixels; `None` otherwise (not a camera-frame cloud, or a sparse
    /// one).
    pub fn of_cloud(cloud: &PointCloud, intr: &Intrinsics) -> Option<Grid> {
        let n = cloud.len();
        if cloud.is_organized() {
            let index = (0..n as u32)
                .map(|i| if cloud.is_valid(i as usize) { i } else { EMPTY })
                .collect::<Vec<_>>();
            let pixel_of = index.clone();
            return Some(Grid {
                width: cloud.width,
                height: cloud.height,
                index,
                pixel_of,
                projected: false,
            });
        }
        let (w, h) = (intr.width, intr.height);
        let mut index = vec![EMPTY; w * h];
        let mut pixel_of = vec![EMPTY; n];
        let mut inside = 0usize;
        let mut valid = 0usize;
        for (i, p) in cloud.points.iter().enumerate() {
            if !is_finite(p) {
                continue;
            }
            valid += 1;
            if p[2] <= 0.0 {
                continue;
            }
            let u = (intr.fx * p[0] as f64 / p[2] as f64 + intr.cx).round();
            let v = (intr.fy * p[1] as f64 / p[2] as f64 + intr.cy).round();
            if u < 0.0 || v < 0.0 || u >= w as f64 || v >= h as f64 {
                continue;
            }
            inside += 1;
            let px = v as usize * w + u as usize;
            let cur = index[px];
            if cur == EMPTY || cloud.points[cur as usize][2] > p[2] {
                if cur != EMPTY {
                    pixel_of[cur as usize] = EMPTY;
                }
                index[px] = i as u32;
                pixel_of[i] = px as u32;
            }
        }
        // Not a camera-frame cloud, or too sparse to be an image (pixel neighbourhoods would
        // not be surface neighbourhoods).
        if valid == 0 || (inside as f64) < 0.8 * valid as f64 || inside * 33 < w * h {
            return None;
        }
        // Points hidden behind a nearer one at the same pixel take that pixel's label later.
        for (i, p) in cloud.points.iter().enumerate() {
            if pixel_of[i] == EMPTY && is_finite(p) && p[2] > 0.0 {
                let u = (intr.fx * p[0] as f64 / p[2] as f64 + intr.cx).round();
                let v = (intr.fy * p[1] as f64 / p[2] as f64 + intr.cy).round();
                if u >= 0.0 && v >= 0.0 && u < w as f64 && v < h as f64 {
                    pixel_of[i] = (v as usize * w + u as usize) as u32;
                }
            }
        }
        Some(Grid {
            width: w,
            height: h,
            index,
            pixel_of,
            projected: true,
        })
    }
}
