//! # mesh-seg — surface segmentation by CVT in derived spaces
//!
//! Will hold normal-space CVT and harmonic boundary-enhanced CVT (HBECVT) of triangle normals
//! (thesis ch. 4.1–4.2, (4.1)–(4.9)), eigen-space CVT on SLO eigenfunctions (ch. 5.1, 6.2.1) and
//! skeleton-based CVT in local coordinates (ch. 5.2), all on `cvt-core`.
//!
//! Status: created by the foundation issue; the algorithms land with the polycube and
//! subdivision issues.
