//! The point cloud type shared by every stage.

/// A point cloud as PCL stores it: points in row-major order, optionally on a `width x height`
/// image grid (organised), with optional per-point colour, normal and integer label.
///
/// Missing measurements are points with a non-finite coordinate; every stage skips them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PointCloud {
    /// Grid width (number of points when unorganised).
    pub width: usize,
    /// Grid height (1 when unorganised).
    pub height: usize,
    /// Coordinates in metres.
    pub points: Vec<[f32; 3]>,
    /// Colour (r, g, b) per point, if the capture has one.
    pub colors: Option<Vec<[u8; 3]>>,
    /// Unit normal per point, if the capture has one.
    pub normals: Option<Vec<[f32; 3]>>,
    /// A `label` field per point, if the capture has one (ground truth in the mOSD files).
    pub labels: Option<Vec<u32>>,
    /// Sensor pose as PCD's VIEWPOINT: translation x y z, then quaternion w x y z.
    pub viewpoint: [f64; 7],
}

/// The identity sensor pose.
pub const IDENTITY_VIEWPOINT: [f64; 7] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0];

impl PointCloud {
    /// An unorganised cloud of the given points.
    pub fn from_points(points: Vec<[f32; 3]>) -> Self {
        PointCloud {
            width: points.len(),
            height: 1,
            points,
            colors: None,
            normals: None,
            labels: None,
            viewpoint: IDENTITY_VIEWPOINT,
        }
    }

    /// Number of points (valid or not).
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True when the cloud has no points at all.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// True when the points lie on a 2D image grid usable for neighbourhoods (both sides > 1).
    ///
    /// PCL calls a cloud organised whenever `height > 1`; a single column is no image, so grid
    /// algorithms require both dimensions.
    pub fn is_organized(&self) -> bool {
        self.width > 1 && self.height > 1 && self.width * self.height == self.points.len()
    }

    /// Whether point `i` has finite coordinates.
    #[inline]
    pub fn is_valid(&self, i: usize) -> bool {
        is_finite(&self.points[i])
    }

    /// Number of points with finite coordinates.
    pub fn valid_count(&self) -> usize {
        self.points.iter().filter(|p| is_finite(p)).count()
    }
}

/// Whether all three coordinates are finite.
#[inline]
pub fn is_finite(p: &[f32; 3]) -> bool {
    p[0].is_finite() && p[1].is_finite() && p[2].is_finite()
}
