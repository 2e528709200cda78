//! # geoflow — feature- and volume-preserving surface smoothing
//!
//! Thesis ch. 7.3: the Giaquinta–Hildebrandt operator flows on Loop limit surfaces, isotropic
//! (7.5) and anisotropic (7.11) ([`gho`]: the operator in weak form, [`operator`]; the weight χ,
//! [`weight`]; the step's operators, [`discrete`]; the solvers, [`krylov`]), against the
//! classic smoothers — uniform Laplacian and Taubin λ|μ ([`umbrella`]), implicit cotangent
//! mean-curvature flow ([`mcf`]), bilateral normal filtering ([`bilateral`]) — all through one
//! entry, [`smooth`], and judged by [`metrics`] (volume change, distance to a reference,
//! face-normal error, smallest angle). docs/geoflow.md has the method and the measurements.
//!
//! ```
//! use geoflow::metrics::Metrics;
//! use geoflow::umbrella::{UmbrellaParams, laplacian, taubin};
//! let clean = geometry::generate::icosphere(3);
//! let mut noisy = clean.clone();
//! geometry::generate::add_normal_noise(&mut noisy, 0.2, 1);
//! let p = UmbrellaParams::default();
//! let (lap, tau) = (laplacian(&noisy, None, &p).unwrap(), taubin(&noisy, None, &p).unwrap());
//! let (ml, mt) = (Metrics::of(&noisy, &lap, Some(&clean)), Metrics::of(&noisy, &tau, Some(&clean)));
//! // Both remove noise; the Laplacian shrinks the sphere, Taubin hardly.
//! let before = Metrics::of(&noisy, &noisy, Some(&clean)).normal_error_deg.unwrap();
//! assert!(ml.normal_error_deg.unwrap() < before && mt.normal_error_deg.unwrap() < before);
//! assert!(ml.volume_change_rel.unwrap() < -0.02 && mt.volume_change_rel.unwrap().abs() < 0.01);
//! // The anisotropic GHO flow keeps the volume (restored every step) and removes noise too.
//! let mut p = geoflow::SmoothParams { flow: geoflow::Flow::GhoAniso, ..Default::default() };
//! p.gho.threshold = 1.0;
//! p.gho.steps = 20;
//! let g = Metrics::of(&noisy, &geoflow::smooth(&noisy, None, &p).unwrap().mesh, Some(&clean));
//! assert!(g.volume_change_rel.unwrap().abs() < 1e-6 && g.normal_error_deg.unwrap() < before);
//! ```

pub mod bilateral;
pub mod creases;
pub mod discrete;
pub mod error;
pub mod gho;
pub mod krylov;
pub mod mcf;
pub mod metrics;
pub mod operator;
pub mod smooth;
pub mod umbrella;
pub mod weight;

pub use error::GeoflowError;
pub use smooth::{Flow, SmoothParams, Smoothed, smooth};
