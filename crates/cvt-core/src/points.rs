//! The data to cluster: `n` points of dimension `dim`, stored flat, with optional weights.

use crate::error::CvtError;

/// A borrowed view of the points: `data` is `n × dim`, row-major.
///
/// - `weights` (`n`): per-point mass ρ_i; multiplies a point's energy and its pull on centroids.
/// - `dim_weights` (`dim`): per-dimension scale w_j in d² = Σ_j w_j (x_j − c_j)², e.g. the
///   density ρ on x, y of the superpixel distance, or a colour/space balance.
#[derive(Debug, Clone, Copy)]
pub struct Points<'a> {
    data: &'a [f64],
    dim: usize,
    weights: Option<&'a [f64]>,
    dim_weights: Option<&'a [f64]>,
}

impl<'a> Points<'a> {
    /// Validated points: the shape must hold whole points and every value must be finite.
    pub fn new(data: &'a [f64], dim: usize) -> Result<Self, CvtError> {
        if dim == 0 || !data.len().is_multiple_of(dim) {
            return Err(CvtError::BadShape { len: data.len(), dim });
        }
        if data.is_empty() {
            return Err(CvtError::Empty);
        }
        if let Some(i) = data.iter().position(|v| !v.is_finite()) {
            return Err(CvtError::NonFinite { index: i / dim, what: "coordinate" });
        }
        Ok(Points { data, dim, weights: None, dim_weights: None })
    }

    /// With per-point weights (finite, non-negative, one per point).
    pub fn with_weights(mut self, w: &'a [f64]) -> Result<Self, CvtError> {
        if w.len() != self.len() {
            return Err(CvtError::SizeMismatch { what: "point weights", expected: self.len(), got: w.len() });
        }
        if let Some(i) = w.iter().position(|v| !v.is_finite()) {
            return Err(CvtError::NonFinite { index: i, what: "weight" });
        }
        if let Some(i) = w.iter().position(|&v| v < 0.0) {
            return Err(CvtError::NegativeWeight { what: "point weight", index: i });
        }
        self.weights = Some(w);
        Ok(self)
    }

    /// With per-dimension weights (finite, non-negative, one per dimension).
    pub fn with_dim_weights(mut self, w: &'a [f64]) -> Result<Self, CvtError> {
        if w.len() != self.dim {
            return Err(CvtError::SizeMismatch { what: "dimension weights", expected: self.dim, got: w.len() });
        }
        if let Some(i) = w.iter().position(|v| !v.is_finite() || *v < 0.0) {
            return Err(CvtError::NegativeWeight { what: "dimension weight", index: i });
        }
        self.dim_weights = Some(w);
        Ok(self)
    }

    /// Number of points.
    #[inline]
    pub fn len(&self) -> usize {
        self.data.len() / self.dim
    }

    /// Always false for a validated view (kept for API symmetry with slices).
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Dimension.
    #[inline]
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Point `i`.
    #[inline]
    pub fn point(&self, i: usize) -> &'a [f64] {
        &self.data[i * self.dim..(i + 1) * self.dim]
    }

    /// Weight of point `i` (1 without weights).
    #[inline]
    pub fn weight(&self, i: usize) -> f64 {
        self.weights.map_or(1.0, |w| w[i])
    }

    /// The per-dimension weights, if any.
    #[inline]
    pub fn dim_weights(&self) -> Option<&'a [f64]> {
        self.dim_weights
    }

    /// The flat data.
    #[inline]
    pub fn data(&self) -> &'a [f64] {
        self.data
    }
}
