//! Regular 2D images and 3D volumes with physical spacing and origin.

use crate::error::{GeometryError, Result};

/// A 2D image: `dims = [width, height]`, row-major with x fastest
/// (`data[x + width * y]`), y pointing down the rows as in image files.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid2<T> {
    /// `[width, height]` in pixels.
    pub dims: [usize; 2],
    /// Physical size of a pixel along x and y.
    pub spacing: [f64; 2],
    /// Physical position of pixel (0, 0).
    pub origin: [f64; 2],
    /// Pixel values, `width × height`.
    pub data: Vec<T>,
}

impl<T: Clone> Grid2<T> {
    /// A grid filled with `value`, unit spacing, zero origin.
    pub fn filled(dims: [usize; 2], value: T) -> Self {
        Grid2 { dims, spacing: [1.0; 2], origin: [0.0; 2], data: vec![value; dims[0] * dims[1]] }
    }
}

impl<T> Grid2<T> {
    /// A grid from its data; errors when the length does not match or a dimension is zero.
    pub fn from_vec(dims: [usize; 2], data: Vec<T>) -> Result<Self> {
        if dims[0] == 0 || dims[1] == 0 {
            return Err(GeometryError::Empty("image"));
        }
        let expected = dims[0]
            .checked_mul(dims[1])
            .ok_or(GeometryError::InvalidParameter { name: "dims", message: "image too large".into() })?;
        if data.len() != expected {
            return Err(GeometryError::SizeMismatch { what: "image data", expected, got: data.len() });
        }
        Ok(Grid2 { dims, spacing: [1.0; 2], origin: [0.0; 2], data })
    }
    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.dims[0]
    }
    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.dims[1]
    }
    /// Linear index of (x, y).
    #[inline]
    pub fn index(&self, x: usize, y: usize) -> usize {
        x + self.dims[0] * y
    }
    /// Value at (x, y).
    #[inline]
    pub fn get(&self, x: usize, y: usize) -> &T {
        &self.data[self.index(x, y)]
    }
    /// Number of pixels.
    pub fn len(&self) -> usize {
        self.data.len()
    }
    /// True when there are no pixels.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }
    /// The same geometry with other values.
    pub fn map<U>(&self, f: impl FnMut(&T) -> U) -> Grid2<U> {
        Grid2 { dims: self.dims, spacing: self.spacing, origin: self.origin, data: self.data.iter().map(f).collect() }
    }
}

/// A 3D volume: `dims = [nx, ny, nz]`, x fastest (`data[x + nx * (y + ny * z)]`), as NIfTI,
/// MetaImage and INR store voxels.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid3<T> {
    /// `[nx, ny, nz]` in voxels.
    pub dims: [usize; 3],
    /// Physical voxel size along x, y, z (e.g. mm).
    pub spacing: [f64; 3],
    /// Physical position of voxel (0, 0, 0).
    pub origin: [f64; 3],
    /// Voxel values, `nx × ny × nz`.
    pub data: Vec<T>,
}

impl<T: Clone> Grid3<T> {
    /// A volume filled with `value`, unit spacing, zero origin.
    pub fn filled(dims: [usize; 3], value: T) -> Self {
        Grid3 { dims, spacing: [1.0; 3], origin: [0.0; 3], data: vec![value; dims[0] * dims[1] * dims[2]] }
    }
}

impl<T> Grid3<T> {
    /// A volume from its data; errors when the length does not match or a dimension is zero.
    pub fn from_vec(dims: [usize; 3], data: Vec<T>) -> Result<Self> {
        if dims.contains(&0) {
            return Err(GeometryError::Empty("volume"));
        }
        let expected = dims[0]
            .checked_mul(dims[1])
            .and_then(|v| v.checked_mul(dims[2]))
            .ok_or(GeometryError::InvalidParameter { name: "dims", message: "volume too large".into() })?;
        if data.len() != expected {
            return Err(GeometryError::SizeMismatch { what: "volume data", expected, got: data.len() });
        }
        Ok(Grid3 { dims, spacing: [1.0; 3], origin: [0.0; 3], data })
    }
    /// Linear index of (x, y, z).
    #[inline]
    pub fn index(&self, x: usize, y: usize, z: usize) -> usize {
        x + self.dims[0] * (y + self.dims[1] * z)
    }
    /// Value at (x, y, z).
    #[inline]
    pub fn get(&self, x: usize, y: usize, z: usize) -> &T {
        &self.data[self.index(x, y, z)]
    }
    /// Number of voxels.
    pub fn len(&self) -> usize {
        self.data.len()
    }
    /// True when there are no voxels.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }
    /// Physical centre of voxel (x, y, z).
    pub fn voxel_centre(&self, x: usize, y: usize, z: usize) -> [f64; 3] {
        [
            self.origin[0] + self.spacing[0] * x as f64,
            self.origin[1] + self.spacing[1] * y as f64,
            self.origin[2] + self.spacing[2] * z as f64,
        ]
    }
    /// The same geometry with other values.
    pub fn map<U>(&self, f: impl FnMut(&T) -> U) -> Grid3<U> {
        Grid3 { dims: self.dims, spacing: self.spacing, origin: self.origin, data: self.data.iter().map(f).collect() }
    }
}

/// Calls `f` with the index of every face neighbour of point `i` on a grid of `dims`
/// (x fastest; 4 neighbours in 2D with `dims[2] = 1`, 6 in 3D), those inside the grid only.
#[inline]
pub fn for_each_face_neighbour(dims: [usize; 3], i: usize, mut f: impl FnMut(usize)) {
    let [nx, ny, nz] = dims;
    let (x, y, z) = (i % nx, (i / nx) % ny, i / (nx * ny));
    if x > 0 {
        f(i - 1);
    }
    if x + 1 < nx {
        f(i + 1);
    }
    if y > 0 {
        f(i - nx);
    }
    if y + 1 < ny {
        f(i + nx);
    }
    if z > 0 {
        f(i - nx * ny);
    }
    if z + 1 < nz {
        f(i + nx * ny);
    }
}

#[cfg(test)]
mod face_neighbour_tests {
    use super::for_each_face_neighbour;

    #[test]
    fn corners_edges_and_interior() {
        let collect = |dims, i| {
            let mut v = Vec::new();
            for_each_face_neighbour(dims, i, |j| v.push(j));
            v.sort_unstable();
            v
        };
        assert_eq!(collect([3, 2, 1], 0), vec![1, 3]);
        assert_eq!(collect([3, 2, 1], 4), vec![1, 3, 5]);
        assert_eq!(collect([3, 3, 3], 13), vec![4, 10, 12, 14, 16, 22]);
        assert_eq!(collect([1, 1, 1], 0), Vec::<usize>::new());
    }
}
