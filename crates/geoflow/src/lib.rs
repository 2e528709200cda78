//! # geoflow — feature- and volume-preserving surface smoothing
//!
//! Thesis ch. 7.3: the Giaquinta–Hildebrandt operator flow on Loop limit surfaces, isotropic
//! (7.5) and anisotropic (7.11), against the classic smoothers. Here now: the baselines that
//! run on the mesh itself — the uniform Laplacian and Taubin's λ|μ ([`umbrella`]) — and the
//! measures a smoothing is judged by ([`metrics`]: volume change, distance to a reference,
//! face-normal error, smallest angle). Still to come (the geometric-flow issue): the GHO flows,
//! cotangent mean-curvature flow, bilateral normal filtering and the `cvtmesh smooth` command.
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
//! ```

pub mod bilateral;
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
