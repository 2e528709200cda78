//! # superpixel — adaptive superpixels by local HEWCVT, with a SLIC baseline
//!
//! The thesis' adaptive superpixels (ch. 3.3) in four stages, each its own module:
//! 1. [`quadtree`] — seeds at the leaf centres of a quadtree that splits where the colour
//!    varies by more than ε (3.3.1), or at the ε that gives a requested count;
//! 2. [`density`] — ρ from the Sobel gradient magnitude, and [`physical_cvt`] — a
//!    ρ-weighted CVT (Lloyd) in the image plane from those seeds (3.3.2);
//! 3. [`local_hewcvt`] — boundary pixels move between touching superpixels by the 5D
//!    edge-weighted distance (3.9), centres by the harmonic update (3.11);
//! 4. [`connectivity`] — SLIC's post-processing (every superpixel one 4-connected region).
//!
//! [`adaptive::superpixels`] runs them (or the uniform variant); [`slic()`] is a faithful SLIC
//! (Achanta et al. 2012) to compare against; [`metrics`] holds UE (3.15), the
//! Neubert–Protzel UE, boundary recall, ASA and compactness, with the definitions of the
//! benchmark the peers were measured with; [`render`] draws overlays and the stages.
//!
//! ```
//! use superpixel::{AdaptiveParams, LabImage, evaluate, superpixels};
//! // 96×64: a dark left half and a bright textured right half.
//! let (w, h) = (96, 64);
//! let rgb: Vec<[f64; 3]> = (0..w * h)
//!     .map(|i| if i % w < 48 { [0.2, 0.2, 0.3] } else { [0.8, 0.6 + 0.2 * ((i % 7) as f64 / 7.0), 0.3] })
//!     .collect();
//! let img = LabImage::from_srgb([w, h], &rgb).unwrap();
//! let out = superpixels(&img, &AdaptiveParams { count: Some(40), ..Default::default() }, false).unwrap();
//! let truth: Vec<u32> = (0..w * h).map(|i| u32::from(i % w >= 48)).collect();
//! let m = evaluate(&out.labels, &truth, [w, h], 2).unwrap();
//! assert!(m.br > 0.95, "the halves' edge is a superpixel boundary: BR {}", m.br);
//! assert!(out.energy.windows(2).all(|e| e[1] <= e[0]));
//! ```
//!
//! Colours are CIELAB in its own units (ε, N_c and SLIC's m are stated in them). Results,
//! tables against the peers and what departs from the thesis: `docs/superpixels.md`.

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
