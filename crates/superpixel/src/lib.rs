//! # superpixel — adaptive superpixels by local HEWCVT, with a SLIC baseline
//!
//! Will hold quadtree seeding (thesis 3.3.1), the Sobel density and density-weighted CVT in the
//! image plane (3.3.2), local HEWCVT in 5D Labxy (3.9)–(3.11), connectivity post-processing, a
//! faithful SLIC baseline (Achanta et al. 2012), and the undersegmentation error (3.15),
//! boundary recall, ASA and compactness metrics.
//!
//! Status: created by the foundation issue; the algorithms land with the superpixel issue.
