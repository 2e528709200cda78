//! # image-seg — 2D and 3D image segmentation by HEWCVT
//!
//! Clusters the pixels of an image (or the voxels of a volume) by intensity or colour with the
//! edge term of a spatial ω-neighbourhood (thesis ch. 3.1–3.2, 7.1), all on `cvt-core`:
//! k-means, classic CVT (3.2)–(3.3), EWCVT (3.5) and HEWCVT (3.6)–(3.8), then (optionally) the
//! small-segment merge of 7.1 step 4. Metrics: SA (3.12) with Hungarian matching, Dice per
//! class, BR (3.13) with boundary precision and F-measure, SCV (3.14) over seeds.
//!
//! ```
//! use image_seg::{segment, evaluate, Method, SegParams};
//! // 32×32: bright disk on dark, salt noise.
//! let dims = [32, 32, 1];
//! let truth: Vec<u32> = (0..1024).map(|i| ((i % 32) as f64 - 16.0).hypot((i / 32) as f64 - 16.0) < 9.0).map(u32::from).collect();
//! let img: Vec<f64> = truth.iter().enumerate().map(|(i, &t)| t as f64 * 0.6 + 0.2 + if i % 7 == 0 { 0.35 } else { 0.0 }).collect();
//! let f = image_seg::features::scalar_features(&img).unwrap();
//! let p = SegParams { clusters: 2, method: Method::Hewcvt, lambda: 0.05, omega: 2, ..Default::default() };
//! let seg = segment(&f, 1, dims, &p, &cvt_core::Silent).unwrap();
//! let m = evaluate(&seg.labels, &truth, dims, 2).unwrap();
//! assert!(m.sa > 0.98, "{}", m.sa);
//! ```
//!
//! ## Scaling and neighbourhoods (what the thesis leaves open)
//! Features are normalised so that the thesis' λ values mean what they meant: grey values
//! min–max to [0, 1]; colour as CIELAB with L, a, b divided by 100 ([`features`]). The ω
//! neighbourhood is the disk (2D) or ball (3D) of radius ω, or the square/cube of half-width ω
//! — the thesis' "ω × ω square" taken as the square in which the disk of radius ω is
//! inscribed. ñ_k counts the neighbours (not the pixel itself) outside cluster k.
//!
//! Clusters are renumbered by increasing generator intensity, so label 0 is the darkest and
//! results are comparable across seeds.
//!
//! ## Departures from the thesis
//! - **Warm start** (default): EWCVT/HEWCVT start from the method's own converged λ = 0
//!   clustering (Lloyd / Lloyd then harmonic k-means, with a merge–split check that leaves the
//!   basin where two generators share the background) instead of the Voronoi cells of the
//!   random generators; the thesis' cold start lets the edge term freeze a bad first partition
//!   (one cluster swallowing the image in a quarter of the random starts on the two-class
//!   image). On the MRI slices and volumes every seed then reaches one HEWCVT labelling.
//! - **Initialisation**: greedy k-means++ by default, `InitKind::Random` for the thesis'
//!   protocol.
//! - The EWCVT energy is reported as Σ(d² + λñ), the energy its assignment descends (see
//!   cvt-core).
//! - **HEWCVT's update sums over the generator's own cluster** ([`HarmonicSum::Cluster`], the
//!   default): the thesis' algorithm step 2 ("for each cluster V_l, determine the cluster
//!   means by (3.8)") rather than (3.8)'s sum over all pixels, which lets the partial-volume
//!   pixels between two classes pull both generators (on the MRI phantom slices: mean SA 0.972
//!   against 0.956, CSF Dice 0.875 against 0.762). Its warm start ends in harmonic k-means.
//!
//! Measured results and open questions: `docs/segmentation.md`.

pub mod error;
pub mod features;
pub mod hungarian;
pub mod merge;
pub mod metrics;
pub mod render;
pub mod segment;

pub use cvt_core::HarmonicSum;
pub use error::SegError;
pub use metrics::{SegMetrics, evaluate};
pub use segment::{InitKind, Method, MultiRun, RunSummary, SegParams, Segmentation, Shape, segment, segment_runs};
