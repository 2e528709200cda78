//! The superpixel pipeline of thesis 3.3: seeds → CVT in the image plane → local HEWCVT in
//! Labxy → connectivity.
//!
//! - **adaptive**: quadtree seeds (at ε, or at the ε whose leaf count is nearest a requested
//!   count), the Sobel density ρ in the plane CVT and in the spatial term of (3.9);
//! - **uniform**: the quadtree fully subdivided to `max_level` (the thesis' uniform mode), or a
//!   rectangular grid of the requested count, with ρ ≡ 1 throughout — so the two modes differ
//!   only in where the seeds go and how the density weighs.
//!
//! The connectivity step merges 4-connected pieces smaller than `min_size_factor` × the area of
//! the smallest seed cell (SLIC's ¼ of the mean superpixel area would erase the small
//! superpixels the adaptive mode wants near detail).

use serde::{Deserialize, Serialize};

use crate::connectivity::enforce_connectivity;
use crate::density::{DensityParams, density};
use crate::error::{SuperpixelError, invalid};
use crate::lab_image::LabImage;
use crate::local_hewcvt::{LocalParams, local_hewcvt};
use crate::physical_cvt::{LloydParams, PlaneCvt, plane_cvt};
use crate::quadtree::{Cell, QuadtreeParams, for_count, quadtree, uniform_count, uniform_level};

/// Where the seeds go.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Quadtree leaves and the Sobel density.
    #[default]
    Adaptive,
    /// A uniform quadtree level or grid, no density.
    Uniform,
}

/// Parameters of the pipeline; defaults are the thesis' for colour images (Table 3.4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AdaptiveParams {
    /// Adaptive or uniform seeds.
    pub mode: Mode,
    /// Requested number of superpixels (adaptive: ε is searched for it; uniform: a grid of
    /// it). None: the quadtree at `quadtree.epsilon` (adaptive) or at `quadtree.max_level`
    /// (uniform).
    pub count: Option<usize>,
    /// Quadtree levels, tolerance and criterion.
    pub quadtree: QuadtreeParams,
    /// The Sobel density (adaptive mode).
    pub density: DensityParams,
    /// The plane CVT.
    pub lloyd: LloydParams,
    /// The local HEWCVT.
    pub local: LocalParams,
    /// Connectivity: pieces below this × the smallest seed cell's area are merged.
    pub min_size_factor: f64,
}

impl Default for AdaptiveParams {
    fn default() -> Self {
        AdaptiveParams {
            mode: Mode::Adaptive,
            count: None,
            quadtree: QuadtreeParams::default(),
            density: DensityParams::default(),
            lloyd: LloydParams::default(),
            local: LocalParams::default(),
            min_size_factor: 0.25,
        }
    }
}

/// Intermediate results, for pictures like the thesis' Fig. 3.1 (b)–(e).
#[derive(Debug, Clone)]
pub struct Stages {
    /// The seed cells (quadtree leaves or grid cells).
    pub cells: Vec<Cell>,
    /// The density ρ (all ones in uniform mode).
    pub rho: Vec<f64>,
    /// The Voronoi diagram of the seeds (Fig. 3.1 d).
    pub initial: Vec<u32>,
    /// The plane CVT (Fig. 3.1 e).
    pub plane: PlaneCvt,
}

/// The superpixels and the diagnostics of every stage.
#[derive(Debug, Clone, Serialize)]
pub struct Superpixels {
    /// Superpixel of each pixel, 0..superpixels, x fastest; every superpixel 4-connected.
    #[serde(skip)]
    pub labels: Vec<u32>,
    /// Superpixels produced.
    pub superpixels: usize,
    /// Seeds (quadtree leaves or grid cells).
    pub seeds: usize,
    /// The quadtree ε used (searched when a count was requested); None in uniform mode.
    pub epsilon: Option<f64>,
    /// Plane CVT: Lloyd iterations and energy trace.
    pub plane_iterations: usize,
    /// Plane CVT energy after each assignment.
    pub plane_energy: Vec<f64>,
    /// Local HEWCVT iterations.
    pub iterations: usize,
    /// Local HEWCVT energy (3.10) after each assignment (entry 0: the plane CVT's partition).
    pub energy: Vec<f64>,
    /// Pixels reassigned per local HEWCVT iteration.
    pub moved: Vec<usize>,
    /// Whether the local HEWCVT stopped before its iteration cap.
    pub converged: bool,
    /// Whether it stopped at an iteration that would have raised its energy (undone).
    pub stopped_on_rise: bool,
    /// Wall-clock seconds of the stages: seeds, density, plane CVT, local HEWCVT, connectivity
    /// (diagnostics; speed is judged by the benches).
    pub stage_seconds: [f64; 5],
    /// The stages, kept when asked for.
    #[serde(skip)]
    pub stages: Option<Stages>,
}

fn check(img: &LabImage, p: &AdaptiveParams) -> Result<(), SuperpixelError> {
    if let Some(k) = p.count
        && (k == 0 || k > img.len())
    {
        return Err(invalid("count", format!("{k} superpixels for {} pixels (must be 1..={})", img.len(), img.len())));
    }
    if !(p.min_size_factor >= 0.0) || !p.min_size_factor.is_finite() {
        return Err(invalid("min-size-factor", format!("{} (must be ≥ 0)", p.min_size_factor)));
    }
    Ok(())
}

/// Adaptive (or uniform) superpixels of `img`; `keep_stages` keeps the intermediate results.
pub fn superpixels(img: &LabImage, p: &AdaptiveParams, keep_stages: bool) -> Result<Superpixels, SuperpixelError> {
    check(img, p)?;
    let mut clock = Clock::new();
    let (cells, epsilon) = match (p.mode, p.count) {
        (Mode::Adaptive, Some(k)) => {
            let (c, e) = for_count(img, &p.quadtree, k)?;
            (c, Some(e))
        }
        (Mode::Adaptive, None) => (quadtree(img, &p.quadtree)?, Some(p.quadtree.epsilon)),
        (Mode::Uniform, Some(k)) => (uniform_count(img.dims, k)?, None),
        (Mode::Uniform, None) => (uniform_level(img.dims, p.quadtree.max_level)?, None),
    };
    let t_seeds = clock.lap();
    let rho = match p.mode {
        Mode::Adaptive => density(img, &p.density)?,
        Mode::Uniform => vec![1.0; img.len()],
    };
    let t_density = clock.lap();
    let seeds: Vec<[f64; 2]> = cells.iter().map(Cell::centre).collect();
    let plane = plane_cvt(img.dims, &rho, &seeds, &p.lloyd)?;
    let initial = if keep_stages {
        let mut l = vec![0u32; img.len()];
        crate::physical_cvt::assign(img.dims, &seeds, &mut l);
        l
    } else {
        Vec::new()
    };
    let t_plane = clock.lap();
    let local = local_hewcvt(img, &rho, plane.labels.clone(), seeds.len(), &p.local)?;
    let t_local = clock.lap();
    let mut labels = local.labels;
    let smallest = cells.iter().map(Cell::area).min().unwrap_or(1);
    let min_size = (p.min_size_factor * smallest as f64).floor() as usize;
    let count = enforce_connectivity(&mut labels, img.dims, min_size)?;
    let t_conn = clock.lap();
    Ok(Superpixels {
        labels,
        superpixels: count,
        seeds: seeds.len(),
        epsilon,
        plane_iterations: plane.iterations,
        plane_energy: plane.energy.clone(),
        iterations: local.iterations,
        energy: local.energy,
        moved: local.moved,
        converged: local.converged,
        stopped_on_rise: local.stopped_on_rise,
        stage_seconds: [t_seeds, t_density, t_plane, t_local, t_conn],
        stages: keep_stages.then_some(Stages { cells, rho, initial, plane }),
    })
}

struct Clock(std::time::Instant);

impl Clock {
    fn new() -> Self {
        Clock(std::time::Instant::now())
    }
    fn lap(&mut self) -> f64 {
        let now = std::time::Instant::now();
        let s = (now - self.0).as_secs_f64();
        self.0 = now;
        s
    }
}
