//! Depth images (16-bit PNG, millimetres) and pinhole intrinsics to organised clouds.

use crate::cloud::{IDENTITY_VIEWPOINT, PointCloud};
use std::path::Path;

/// Pinhole camera intrinsics and image size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    /// Focal length in pixels, x.
    pub fx: f64,
    /// Focal length in pixels, y.
    pub fy: f64,
    /// Principal point, x.
    pub cx: f64,
    /// Principal point, y.
    pub cy: f64,
    /// Image width.
    pub width: usize,
    /// Image height.
    pub height: usize,
}

impl Default for Intrinsics {
    /// A Kinect (v1) at 640x480: fx = fy = 525, principal point at the centre.
    fn default() -> Self {
        Intrinsics {
            fx: 525.0,
            fy: 525.0,
            cx: 319.5,
            cy: 239.5,
            width: 640,
            height: 480,
        }
    }
}

/// Why an image could not be turned into a cloud.
#[derive(Debug, thiserror::Error)]
pub enum DepthError {
    /// Unreadable file.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// Wrong kind of image.
    #[error("{path}: {message}")]
    Format {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
}

/// A decoded 8- or 16-bit PNG: samples widened to u16, channel count.
pub struct Image {
    /// Width.
    pub width: usize,
    /// Height.
    pub height: usize,
    /// Channels per pixel.
    pub channels: usize,
    /// Samples, row-major, interleaved.
    pub data: Vec<u16>,
    /// Bits per sample (8 or 16).
    pub bits: u8,
}

/// The largest side of an image [`read_png`] accepts: no depth or colour camera a robot
/// carries comes near it, and a header that claims more would only make the reader allocate.
pub const MAX_IMAGE_SIDE: usize = 8192;

/// The most pixels [`read_png`] accepts (4 times a 4K frame): 256 MiB as 16-bit RGBA.
pub const MAX_IMAGE_PIXELS: usize = 1 << 25;

/// Reads a PNG (grey, grey+alpha, RGB or RGBA; 8 or 16 bits). An image larger than
/// [`MAX_IMAGE_SIDE`] on a side or [`MAX_IMAGE_PIXELS`] in all is refused from its header,
/// before its pixels are allocated.
pub fn read_png(path: impl AsRef<Path>) -> Result<Image, DepthError> {
    let path = path.as_ref();
    let name = path.display().to_string();
    let file = std::fs::File::open(path).map_err(|e| DepthError::Io {
        path: name.clone(),
        message: e.to_string(),
    })?;
    let fmt = |m: String| DepthError::Format {
        path: name.clone(),
        message: m,
    };
    let mut dec = png::Decoder::new(std::io::BufReader::new(file));
    dec.set_transformations(png::Transformations::EXPAND);
    let mut reader = dec.read_info().map_err(|e| fmt(e.to_string()))?;
    let (w, h) = (reader.info().width as usize, reader.info().height as usize);
    if w > MAX_IMAGE_SIDE || h > MAX_IMAGE_SIDE || w * h > MAX_IMAGE_PIXELS {
        return Err(fmt(format!(
            "the image is {w}x{h} pixels, larger than any depth or colour camera gives (at most \
             {MAX_IMAGE_SIDE} per side and {MAX_IMAGE_PIXELS} pixels)"
        )));
    }
    let mut buf = vec![
        0;
        reader
            .output_buffer_size()
            .ok_or_else(|| fmt("image too large".into()))?
    ];
    let info = reader
        .next_frame(&mut buf)
        .map_err(|e| fmt(e.to_string()))?;
    let channels = info.color_type.samples();
    let (w, h) = (info.width as usize, info.height as usize);
    let data = match info.bit_depth {
        png::BitDepth::Sixteen => buf[..info.buffer_size()]
            .chunks_exact(2)
            .map(|c| u16::from_be_bytes([c[0], c[1]]))
            .collect(),
        png::BitDepth::Eight => buf[..info.buffer_size()]
            .iter()
            .map(|&b| b as u16)
            .collect(),
        other => return Err(fmt(format!("unsupported bit depth {other:?}"))),
    };
    Ok(Image {
        width: w,
        height: h,
        channels,
        bits: if info.bit_depth == png::BitDepth::Sixteen {
            16
        } else {
            8
        },
        data,
    })
}

/// Back-projects a depth image (millimetres, 0 = invalid) into an organised cloud:
/// `z = d / 1000`, `x = (u - cx) z / fx`, `y = (v - cy) z / fy`. Colour from `rgb` when given
/// (same size, 8-bit).
pub fn depth_to_cloud(
    depth: &Image,
    rgb: Option<&Image>,
    intr: &Intrinsics,
    depth_scale: f64,
) -> Result<PointCloud, String> {
    if depth.bits != 16 {
        // 8 bits of millimetres would reach 25.5 cm: such an image is a picture, not depth.
        return Err(format!(
            "the depth image is {}-bit; depth PNGs are 16-bit millimetres (8 bits would end at \
             255 mm), so this looks like a colour or preview image",
            depth.bits
        ));
    }
    if depth.channels != 1 {
        return Err(format!(
            "depth image has {} channels, expected 1",
            depth.channels
        ));
    }
    if let Some(c) = rgb {
        if (c.width, c.height) != (depth.width, depth.height) || c.channels < 3 {
            return Err("colour image must be RGB of the depth image's size".into());
        }
    }
    let (w, h) = (depth.width, depth.height);
    let mut pts = Vec::with_capacity(w * h);
    for v in 0..h {
        for u in 0..w {
            let d = depth.data[v * w + u];
            if d == 0 {
                pts.push([f32::NAN; 3]);
                continue;
            }
            let z = d as f64 / depth_scale;
            pts.push([
                ((u as f64 - intr.cx) * z / intr.fx) as f32,
                ((v as f64 - intr.cy) * z / intr.fy) as f32,
                z as f32,
            ]);
        }
    }
    let colors = rgb.map(|c| {
        let sh = if c.bits == 16 { 8 } else { 0 };
        (0..w * h)
            .map(|i| {
                let o = i * c.channels;
                [
                    (c.data[o] >> sh) as u8,
                    (c.data[o + 1] >> sh) as u8,
                    (c.data[o + 2] >> sh) as u8,
                ]
            })
            .collect()
    });
    Ok(PointCloud {
        width: w,
        height: h,
        points: pts,
        colors,
        normals: None,
        labels: None,
        viewpoint: IDENTITY_VIEWPOINT,
    })
}
