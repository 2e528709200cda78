//! # superpixel — adaptive superpixels by local HEWCVT, with a SLIC baseline
//!
//! Quadtree seeding (thesis 3.3.1), the Sobel density and density-weighted CVT in the image
//! plane (3.3.2), local HEWCVT in 5D Labxy (3.9)–(3.11), connectivity post-processing, a
//! faithful SLIC baseline (Achanta et al. 2012), and the undersegmentation error (3.15),
//! boundary recall, ASA and compactness metrics.

pub mod adaptive;
pub mod connectivity;
pub mod density;
pub mod error;
pub mod lab_image;
pub mod local_hewcvt;
pub mod metrics;
pub mod physical_cvt;
pub mod quadtree;
pub mod render;
pub mod slic;

pub use adaptive::{AdaptiveParams, Mode, Superpixels, superpixels};
pub use connectivity::enforce_connectivity;
pub use error::SuperpixelError;
pub use lab_image::LabImage;
pub use metrics::{SuperpixelMetrics, evaluate, evaluate_many};
pub use slic::{SlicOutput, SlicParams, slic};
