//! # geoflow — feature- and volume-preserving surface smoothing
//!
//! Will hold the Giaquinta–Hildebrandt operator flow on Loop limit surfaces, isotropic (7.5) and
//! anisotropic (7.11) (thesis ch. 7.3), with the uniform Laplacian, cotangent mean-curvature,
//! Taubin and bilateral-normal smoothers as baselines behind the same interface.
//!
//! Status: created by the foundation issue; the algorithms land with the geometric flow issue.
