//! Local HEWCVT in 5D Labxy (thesis (3.9)–(3.11)): the superpixel refinement.
//!
//! Distance of pixel i to centre k, squared:
//! D_ik = (d_c/N_c)² + ρ_i (d_s/N_s)² + 2λ ñ_k(i), with d_c the Lab distance, d_s the pixel
//! distance, N_s = √(HW/K) and ñ_k(i) the pixels of the disk of radius ω around i (i itself
//! excluded, clipped to the image) that are not in superpixel k.
//!
//! The centres start as the harmonic centres (3.11) of the initial partition (the update that
//! measures its energy yields them). Each iteration:
//! 1. **assign** — every boundary pixel (one with a 4-neighbour in another superpixel) goes to
//!    the candidate of least D: its own superpixel or one of its 4-neighbours' — unless
//!    leaving would split its superpixel (a pixel that is not simple in digital-topology terms
//!    stays), so superpixels stay 4-connected throughout. The thesis offers "all centroids of
//!    NC(P(i))", the superpixels adjacent to the pixel's own; we take the subset that touches
//!    the pixel, so a pixel never jumps to a superpixel it is not connected to (a non-touching
//!    one has ñ ≈ |N| and would rarely win anyway). The sweep is in place (Gauss–Seidel) in
//!    raster order within 32×32 blocks; the blocks go in four phases of a 2×2 colouring, so
//!    blocks of one phase are more than ω apart, their decisions are independent and run in
//!    parallel, and the result does not depend on the thread count. `sweeps` (default 3)
//!    sweeps run per centre update.
//! 2. **update** (3.11) — every pixel i weighs into the centres of NC(i) = its superpixel and
//!    the superpixels adjacent to it, with the harmonic memberships
//!    u_ik = (Σ_{l∈NC(i)} D_ik/D_il)^{-2}: Lab as Σu x/Σu, xy as Σuρ x/Σuρ. The edge counts
//!    come from a window sliding along each row (two pixels per disk row enter and leave per
//!    step, counted in a per-block array of K counters), never a walk of the disk per cluster.
//! 3. **stop** when the local harmonic energy (3.10), E = Σ_i L / Σ_{l∈NC(i)} D_il^{-1}
//!    with L the number of superpixels as the thesis writes it, changes by less than ε
//!    relatively, or at the iteration cap ([`auto_iterations`] by default). Reading L as
//!    |NC(i)| instead makes E jump up whenever a pixel's candidate set gains a far superpixel;
//!    with the constant L a larger candidate set can only lower E. The scheme is still not a
//!    proven descent of (3.10): an iteration that would raise E is undone and the run stops
//!    there (on the BSDS images: never within 6 updates; in 8 of 24 runs of 25 updates, late).
//!
//! Sums over pixels are formed per fixed block of rows and added in block order, so results do
//! not depend on the thread count.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use cvt_core::harmonic_terms;

use crate::error::{SuperpixelError, invalid};
use crate::lab_image::LabImage;

/// Parameters of the local HEWCVT; defaults are the thesis' for colour images (Table 3.4:
/// λ 0.01, ω 4), except N_c: 8 where the thesis uses 10–15. N_c trades boundary adherence for
/// compactness; 8 is the most adherent value that keeps Schick compactness above 0.4 on the
/// BSDS images at 400–800 superpixels (chosen on those images; see `docs/superpixels.md`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LocalParams {
    /// Edge weight λ ≥ 0.
    pub lambda: f64,
    /// Disk radius ω ≥ 1 of the edge term.
    pub omega: usize,
    /// Colour normaliser N_c (Lab units).
    pub nc: f64,
    /// Stop when the relative energy change is below ε.
    pub epsilon: f64,
    /// Iteration cap (rounds of sweeps, each followed by a centre update). None: enough for a
    /// boundary to cross half a typical superpixel — ⌈r/sweeps⌉ with r = ½√(pixels/K),
    /// between 3 and 11.
    pub max_iterations: Option<usize>,
    /// Assignment sweeps per centre update. A sweep moves a boundary by about one pixel, so
    /// more than one lets boundaries travel further per (costlier) update.
    pub sweeps: usize,
}

impl Default for LocalParams {
    fn default() -> Self {
        LocalParams { lambda: 0.01, omega: 4, nc: 8.0, epsilon: 1e-4, max_iterations: None, sweeps: 3 }
    }
}

/// The refined superpixels (before the connectivity step).
#[derive(Debug, Clone, Serialize)]
pub struct LocalOutput {
    /// Superpixel of each pixel, x fastest (labels of the input; some may have vanished).
    #[serde(skip)]
    pub labels: Vec<u32>,
    /// Centres (L, a, b, x, y).
    #[serde(skip)]
    pub centres: Vec<[f64; 5]>,
    /// Energy (3.10) after each assignment; entry 0 is the initial partition's.
    pub energy: Vec<f64>,
    /// Pixels that changed superpixel in each iteration.
    pub moved: Vec<usize>,
    /// Iterations done.
    pub iterations: usize,
    /// Whether the run stopped before its iteration cap (ε met, nothing moved, or a rise).
    pub converged: bool,
    /// Whether it stopped because an iteration would have raised the energy; that iteration
    /// was undone, so `energy` is non-increasing and the labels are the last accepted ones.
    pub stopped_on_rise: bool,
}

const BLOCK_ROWS: usize = 8;

struct Problem<'a> {
    img: &'a LabImage,
    rho: &'a [f64],
    k: usize,
    inv_nc2: f64,
    inv_ns2: f64,
    two_lambda: f64,
    /// Disk rows: (dy, half-width in x).
    runs: Vec<(isize, isize)>,
    /// Pixels of a whole disk without its centre (the most |N(i)| can be).
    disk: usize,
}

/// A pixel's features, gathered once per pixel rather than per candidate.
#[derive(Clone, Copy)]
struct Pixel {
    lab: [f64; 3],
    x: f64,
    y: f64,
    rho: f64,
}

impl Problem<'_> {
    /// Pixel (x, y) of the image (given by coordinates: an index division costs more than
    /// the distance).
    #[inline]
    fn pixel(&self, x: usize, y: usize) -> Pixel {
        let i = y * self.img.dims[0] + x;
        Pixel { lab: self.img.lab[i], x: x as f64, y: y as f64, rho: self.rho[i] }
    }

    #[inline]
    fn dist(&self, q: &Pixel, c: &[f64; 5], outside: f64) -> f64 {
        let p = q.lab;
        let dc = (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2);
        let ds = (q.x - c[3]).powi(2) + (q.y - c[4]).powi(2);
        dc * self.inv_nc2 + q.rho * ds * self.inv_ns2 + self.two_lambda * outside
    }
}

/// Superpixel adjacency (4-neighbour contacts), each row starting with the superpixel itself.
fn adjacency(labels: &[u32], dims: [usize; 2], k: usize) -> (Vec<u32>, Vec<u32>) {
    let [w, h] = dims;
    // Contacts as (a << 32 | b), both ways, deduplicated per band of rows (a boundary repeats
    // the same pair along its length) and then overall: the same sorted set for any threads.
    let bands: Vec<Vec<u64>> = (0..h.div_ceil(BLOCK_ROWS))
        .into_par_iter()
        .map(|band| {
            let mut pairs = Vec::new();
            for y in band * BLOCK_ROWS..((band + 1) * BLOCK_ROWS).min(h) {
                for x in 0..w {
                    let a = labels[y * w + x];
                    let mut touch = |b: u32| {
                        if a != b {
                            pairs.push((u64::from(a) << 32) | u64::from(b));
                            pairs.push((u64::from(b) << 32) | u64::from(a));
                        }
                    };
                    if x + 1 < w {
                        touch(labels[y * w + x + 1]);
                    }
                    if y + 1 < h {
                        touch(labels[(y + 1) * w + x]);
                    }
                }
            }
            pairs.sort_unstable();
            pairs.dedup();
            pairs
        })
        .collect();
    let mut pairs: Vec<u64> = bands.concat();
    pairs.par_sort_unstable();
    pairs.dedup();
    let pairs: Vec<(u32, u32)> = pairs.iter().map(|&p| ((p >> 32) as u32, p as u32)).collect();
    let mut start = vec![0u32; k + 1];
    let mut items = Vec::with_capacity(pairs.len() + k);
    let mut p = 0;
    for a in 0..k {
        items.push(a as u32);
        while p < pairs.len() && pairs[p].0 as usize == a {
            items.push(pairs[p].1);
            p += 1;
        }
        start[a + 1] = items.len() as u32;
    }
    (start, items)
}

fn check(img: &LabImage, rho: &[f64], labels: &[u32], k: usize, p: &LocalParams) -> Result<(), SuperpixelError> {
    if rho.len() != img.len() {
        return Err(SuperpixelError::SizeMismatch { what: "density", expected: img.dims, got: [rho.len(), 1] });
    }
    if labels.len() != img.len() {
        return Err(SuperpixelError::SizeMismatch {
            what: "initial labels",
            expected: img.dims,
            got: [labels.len(), 1],
        });
    }
    if k == 0 || labels.iter().any(|&l| l as usize >= k) {
        return Err(invalid("labels", format!("initial labels must lie in 0..{k}")));
    }
    if !(p.lambda >= 0.0) || !p.lambda.is_finite() {
        return Err(invalid("lambda", format!("{} (must be ≥ 0)", p.lambda)));
    }
    if p.omega == 0 || p.omega > 30 {
        return Err(invalid("omega", format!("{} (must be 1..=30)", p.omega)));
    }
    if !(p.nc > 0.0) || !p.nc.is_finite() {
        return Err(invalid("nc", format!("{} (must be positive)", p.nc)));
    }
    if !(p.epsilon >= 0.0) {
        return Err(invalid("epsilon", format!("{} (must be ≥ 0)", p.epsilon)));
    }
    Ok(())
}

/// Refines the partition `labels` (values in 0..k) of `img` with density `rho`.
pub fn local_hewcvt(
    img: &LabImage,
    rho: &[f64],
    labels: Vec<u32>,
    k: usize,
    p: &LocalParams,
) -> Result<LocalOutput, SuperpixelError> {
    check(img, rho, &labels, k, p)?;
    let [w, h] = img.dims;
    let n = w * h;
    let r = p.omega as isize;
    let runs: Vec<(isize, isize)> =
        (-r..=r).map(|dy| (dy, ((r * r - dy * dy) as f64).sqrt().floor() as isize)).collect();
    let disk = runs.iter().map(|&(_, half)| 2 * half as usize + 1).sum::<usize>() - 1;
    let prob = Problem {
        img,
        rho,
        k,
        inv_nc2: 1.0 / (p.nc * p.nc),
        inv_ns2: k as f64 / n as f64,
        two_lambda: 2.0 * p.lambda,
        runs,
        disk,
    };
    let mut labels = labels;
    let mut centres = plain_means(img, &labels, k);
    let (e0, first) = update(&prob, &labels, &centres);
    for (c, nc) in centres.iter_mut().zip(first) {
        if let Some(nc) = nc {
            *c = nc;
        }
    }
    let mut energy = vec![e0];
    let mut moved = Vec::new();
    let mut converged = false;
    let mut iterations = 0;
    let mut stopped_on_rise = false;
    let mut previous = labels.clone();
    let cap = p.max_iterations.unwrap_or_else(|| auto_iterations(n, k, p.sweeps));
    while iterations < cap {
        previous.copy_from_slice(&labels);
        let mut changed = 0;
        for _ in 0..p.sweeps.max(1) {
            changed += assign(&prob, &mut labels, &centres, p.omega);
        }
        let (e, next) = update(&prob, &labels, &centres);
        let last = *energy.last().unwrap_or(&e);
        if e > last {
            // The assignment is not a descent of (3.10); keep the lower-energy partition and stop
            // (the same sweep would be repeated).
            labels.copy_from_slice(&previous);
            stopped_on_rise = true;
            converged = true;
            break;
        }
        iterations += 1;
        moved.push(changed);
        energy.push(e);
        for (c, nc) in centres.iter_mut().zip(next) {
            if let Some(nc) = nc {
                *c = nc;
            }
        }
        if changed == 0 || (last - e).abs() < p.epsilon * last.abs() {
            converged = true;
            break;
        }
    }
    Ok(LocalOutput { labels, centres, energy, moved, iterations, converged, stopped_on_rise })
}

/// The default iteration cap: a boundary moves about a pixel per sweep and may have to cross
/// half a superpixel (r = ½√(pixels/K)); ⌈r/sweeps⌉ rounds of sweeps, between 3 and 11.
pub fn auto_iterations(pixels: usize, k: usize, sweeps: usize) -> usize {
    let r = 0.5 * (pixels as f64 / k.max(1) as f64).sqrt();
    ((r / sweeps.max(1) as f64).ceil() as usize).clamp(3, 11)
}

/// Mean (L, a, b, x, y) of each superpixel; an empty one gets the origin (it is never used).
pub(crate) fn plain_means(img: &LabImage, labels: &[u32], k: usize) -> Vec<[f64; 5]> {
    let w = img.dims[0];
    let mut s = vec![[0.0f64; 6]; k];
    for (i, &l) in labels.iter().enumerate() {
        let p = img.lab[i];
        let a = &mut s[l as usize];
        a[0] += p[0];
        a[1] += p[1];
        a[2] += p[2];
        a[3] += (i % w) as f64;
        a[4] += (i / w) as f64;
        a[5] += 1.0;
    }
    s.iter().map(|a| if a[5] > 0.0 { [0, 1, 2, 3, 4].map(|c| a[c] / a[5]) } else { [0.0; 5] }).collect()
}

/// Step 1: the boundary pixels move to their best touching superpixel, class by class.
/// Side of the blocks of the assignment sweep (at least ω + 1).
const SWEEP_BLOCK: usize = 32;

fn assign(prob: &Problem, labels: &mut [u32], centres: &[[f64; 5]], omega: usize) -> usize {
    let [w, h] = prob.img.dims;
    let b = SWEEP_BLOCK.max(omega + 1);
    let (nbx, nby) = (w.div_ceil(b), h.div_ceil(b));
    let mut changed = 0;
    // Four phases of a 2×2 colouring of the blocks: blocks of one phase are a whole block (more
    // than ω) apart, so none reads what another writes. Each block is swept in raster order on
    // a copy of itself and its ω-margin, in place (Gauss–Seidel), and its moves are applied
    // after the phase. One parallel region per phase, not one per pixel class.
    for phase in 0..4 {
        let (px, py) = (phase % 2, phase / 2);
        let blocks: Vec<[usize; 2]> = (0..nby)
            .filter(|j| j % 2 == py)
            .flat_map(|j| (0..nbx).filter(move |i| i % 2 == px).map(move |i| [i, j]))
            .collect();
        let current: &[u32] = labels;
        let moves: Vec<Vec<(u32, u32)>> = blocks
            .par_iter()
            .map(|&[bi, bj]| {
                let (x0, y0, x1, y1) = (bi * b, bj * b, ((bi + 1) * b).min(w), ((bj + 1) * b).min(h));
                let (hx0, hy0) = (x0.saturating_sub(omega), y0.saturating_sub(omega));
                let (hx1, hy1) = ((x1 + omega).min(w), (y1 + omega).min(h));
                let vw = hx1 - hx0;
                let mut view: Vec<u32> =
                    (hy0..hy1).flat_map(|y| current[y * w + hx0..y * w + hx1].iter().copied()).collect();
                let vdims = [vw, hy1 - hy0];
                let mut out = Vec::new();
                for y in y0..y1 {
                    for x in x0..x1 {
                        let at = [x - hx0, y - hy0];
                        let best = best_touching(prob, &view, vdims, at, [x, y], centres);
                        let v = &mut view[at[1] * vw + at[0]];
                        if best != *v {
                            *v = best;
                            out.push(((y * w + x) as u32, best));
                        }
                    }
                }
                out
            })
            .collect();
        for (i, l) in moves.into_iter().flatten() {
            labels[i as usize] = l;
            changed += 1;
        }
    }
    changed
}

/// The candidate of least D for image pixel `pixel` = (x, y), found at `at` in the label
/// window `labels` of size `dims`, among its superpixel and its 4-neighbours'; ties keep the
/// current superpixel, then the neighbour met first (left, right, up, down).
fn best_touching(
    prob: &Problem,
    labels: &[u32],
    dims: [usize; 2],
    at: [usize; 2],
    pixel: [usize; 2],
    centres: &[[f64; 5]],
) -> u32 {
    let [w, h] = dims;
    let (x, y) = (at[0] as isize, at[1] as isize);
    let own = labels[at[1] * w + at[0]];
    // Most pixels are inside their superpixel: four equal neighbours end it at once.
    if at[0] > 0 && at[1] > 0 && at[0] + 1 < w && at[1] + 1 < h {
        let j = at[1] * w + at[0];
        if labels[j - 1] == own && labels[j + 1] == own && labels[j - w] == own && labels[j + w] == own {
            return own;
        }
    }
    let mut cand = [own; 5];
    let mut nc = 1;
    for (dx, dy) in [(-1, 0), (1, 0), (0, -1), (0, 1)] {
        let (a, b) = (x + dx, y + dy);
        if a >= 0 && b >= 0 && (a as usize) < w && (b as usize) < h {
            let l = labels[b as usize * w + a as usize];
            if !cand[..nc].contains(&l) {
                cand[nc] = l;
                nc += 1;
            }
        }
    }
    if nc == 1 {
        return own;
    }
    // Colour and space first: the edge term can shift D by at most 2λ·|N(i)| in a rival's
    // favour, so a rival that is further than that in colour and space cannot win and the walk
    // of the disk is skipped (the result is the same).
    let q = prob.pixel(pixel[0], pixel[1]);
    let mut base = [0.0f64; 5];
    for c in 0..nc {
        base[c] = prob.dist(&q, &centres[cand[c] as usize], 0.0);
    }
    let reach = prob.two_lambda * prob.disk as f64;
    if (1..nc).all(|c| base[c] - base[0] >= reach) || !simple(labels, [w, h], x, y, own) {
        return own;
    }
    let mut inside = [0u32; 5];
    let mut total = 0u32;
    for &(dy, half) in &prob.runs {
        let b = y + dy;
        if b < 0 || b as usize >= h {
            continue;
        }
        let row = b as usize * w;
        let (lo, hi) = ((x - half).max(0) as usize, (x + half).min(w as isize - 1) as usize);
        let run = &labels[row + lo..=row + hi];
        total += run.len() as u32;
        if nc == 2 {
            for &l in run {
                inside[0] += u32::from(l == cand[0]);
                inside[1] += u32::from(l == cand[1]);
            }
        } else {
            for &l in run {
                for c in 0..5 {
                    inside[c] += u32::from(cand[c] == l);
                }
            }
        }
    }
    // The run through the centre counted i itself, in its own superpixel.
    total -= 1;
    inside[0] -= 1;
    let mut best = (own, f64::INFINITY);
    for c in 0..nc {
        let d = base[c] + prob.two_lambda * (total - inside[c]) as f64;
        // Strictly better only: the own superpixel (first) wins ties, then the first neighbour.
        if d < best.1 {
            best = (cand[c], d);
        }
    }
    best.0
}

/// Whether pixel (x, y) can leave superpixel `own` without splitting it: its 4-neighbours in
/// `own` must be joined by `own` pixels around its 8-ring (one run of the ring holds them
/// all). Removing such a pixel keeps every superpixel 4-connected (a simple point of digital
/// topology), so the sweep never creates fragments for the connectivity step to clean up.
fn simple(labels: &[u32], dims: [usize; 2], x: isize, y: isize, own: u32) -> bool {
    const RING: [(isize, isize); 8] = [(0, -1), (1, -1), (1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1)];
    let [w, h] = dims;
    let mut inside = [false; 8];
    for (r, &(dx, dy)) in RING.iter().enumerate() {
        let (a, b) = (x + dx, y + dy);
        inside[r] =
            a >= 0 && b >= 0 && (a as usize) < w && (b as usize) < h && labels[b as usize * w + a as usize] == own;
    }
    // Runs of `own` around the ring that touch an edge neighbour (even positions).
    let mut runs = 0;
    for r in 0..8 {
        if inside[r] && !inside[(r + 7) % 8] {
            let mut touches = false;
            let mut q = r;
            while inside[q % 8] && q < r + 8 {
                touches |= q % 2 == 0;
                q += 1;
            }
            runs += usize::from(touches);
        }
    }
    if inside.iter().all(|&v| v) {
        return true;
    }
    runs <= 1
}

/// The widest half-width among the disk rows.
fn p_omega(valid: &[(usize, usize)]) -> usize {
    valid.iter().map(|&(_, half)| half).max().unwrap_or(0)
}

/// One run of pixels of one superpixel along a row: its candidates NC (the superpixel and its
/// neighbours), their centres and the run's weighted sums, field by field (structure of arrays,
/// so that the loops over candidates vectorise).
#[derive(Default)]
struct Run {
    own: Option<usize>,
    nb: Vec<u32>,
    /// Centre components (L, a, b, x, y), each over the candidates.
    c: [Vec<f64>; 5],
    /// Σu L, Σu a, Σu b, Σu, Σuρ x, Σuρ y, Σuρ, each over the candidates.
    acc: [Vec<f64>; 7],
    d: Vec<f64>,
    u: Vec<f64>,
}

impl Run {
    /// Starts a run of superpixel `own` with candidates `nb`.
    fn start(&mut self, own: usize, nb: &[u32], centres: &[[f64; 5]]) {
        self.own = Some(own);
        self.nb.clear();
        self.nb.extend_from_slice(nb);
        for (f, c) in self.c.iter_mut().enumerate() {
            c.clear();
            c.extend(nb.iter().map(|&l| centres[l as usize][f]));
        }
        for a in &mut self.acc {
            a.clear();
            a.resize(nb.len(), 0.0);
        }
        self.d.resize(nb.len(), 0.0);
        self.u.resize(nb.len(), 0.0);
    }

    /// Adds the run's sums into the block's per-superpixel sums and ends the run.
    fn flush(&mut self, acc: &mut [[f64; 7]]) {
        if self.own.take().is_some() {
            for (j, &l) in self.nb.iter().enumerate() {
                let a = &mut acc[l as usize];
                for (f, s) in self.acc.iter().enumerate() {
                    a[f] += s[j];
                }
            }
        }
    }

    /// Pixel q with `size` disk pixels and `counts` of each superpixel in its disk: adds its
    /// harmonic memberships to the sums and returns S = Σ 1/D (infinite on a centre).
    #[inline]
    fn add(&mut self, prob: &Problem, q: &Pixel, size: f64, counts: &[u32]) -> f64 {
        let m = self.nb.len();
        let own = self.own.unwrap_or(usize::MAX);
        let d = &mut self.d[..m];
        // The edge term first (a gather), then the distances with no indexing.
        for (dj, &l) in d.iter_mut().zip(&self.nb) {
            let inside = counts[l as usize] - u32::from(l as usize == own);
            *dj = prob.two_lambda * (size - inside as f64);
        }
        let [cl, ca, cb, cx, cy] = &self.c;
        let (cl, ca, cb, cx, cy) = (&cl[..m], &ca[..m], &cb[..m], &cx[..m], &cy[..m]);
        let p = q.lab;
        for j in 0..m {
            let dc = (p[0] - cl[j]).powi(2) + (p[1] - ca[j]).powi(2) + (p[2] - cb[j]).powi(2);
            let ds = (q.x - cx[j]).powi(2) + (q.y - cy[j]).powi(2);
            d[j] += dc * prob.inv_nc2 + q.rho * ds * prob.inv_ns2;
        }
        let u = &mut self.u[..m];
        let s = harmonic_terms(d, u);
        let [a0, a1, a2, a3, a4, a5, a6] = &mut self.acc;
        let (a0, a1, a2, a3) = (&mut a0[..m], &mut a1[..m], &mut a2[..m], &mut a3[..m]);
        let (a4, a5, a6) = (&mut a4[..m], &mut a5[..m], &mut a6[..m]);
        for j in 0..m {
            let ul = u[j];
            let ur = ul * q.rho;
            a0[j] += ul * p[0];
            a1[j] += ul * p[1];
            a2[j] += ul * p[2];
            a3[j] += ul;
            a4[j] += ur * q.x;
            a5[j] += ur * q.y;
            a6[j] += ur;
        }
        s
    }
}

/// Step 2: the energy (3.10) of `labels` with `centres`, and the harmonic centres (3.11)
/// (None for a superpixel no pixel weighs into).
fn update(prob: &Problem, labels: &[u32], centres: &[[f64; 5]]) -> (f64, Vec<Option<[f64; 5]>>) {
    let [w, h] = prob.img.dims;
    let k = prob.k;
    let (start, items) = adjacency(labels, prob.img.dims, k);
    let blocks: Vec<(f64, Vec<[f64; 7]>)> = (0..h.div_ceil(BLOCK_ROWS))
        .into_par_iter()
        .map(|b| {
            let mut acc = vec![[0.0f64; 7]; k];
            let mut counts = vec![0u32; k];
            let mut e = 0.0;
            let mut run = Run::default();
            let mut valid: Vec<(usize, usize)> = Vec::with_capacity(prob.runs.len());
            for y in b * BLOCK_ROWS..((b + 1) * BLOCK_ROWS).min(h) {
                // The disk rows inside the image: (start of the image row, half-width).
                valid.clear();
                for &(dy, half) in &prob.runs {
                    let r = y as isize + dy;
                    if r >= 0 && (r as usize) < h {
                        valid.push((r as usize * w, half as usize));
                    }
                }
                let mut total = 0u32;
                // The window at x = 0.
                for &(row, half) in &valid {
                    for &l in &labels[row..row + (half + 1).min(w)] {
                        counts[l as usize] += 1;
                        total += 1;
                    }
                }
                // Away from the left and right borders every disk row drops one pixel and gains
                // one, so `total` stays and no bound needs testing.
                let reach = p_omega(&valid);
                for x in 0..w {
                    if x > reach && x + reach < w {
                        for &(row, half) in &valid {
                            // Inside a superpixel the pixel leaving and the one entering
                            // carry the same label; skipping them also keeps the counter
                            // updates from chaining through memory.
                            let (out, inn) = (labels[row + x - 1 - half], labels[row + x + half]);
                            if out != inn {
                                counts[out as usize] -= 1;
                                counts[inn as usize] += 1;
                            }
                        }
                    } else if x > 0 {
                        for &(row, half) in &valid {
                            if x > half {
                                counts[labels[row + x - 1 - half] as usize] -= 1;
                                total -= 1;
                            }
                            if x + half < w {
                                counts[labels[row + x + half] as usize] += 1;
                                total += 1;
                            }
                        }
                    }
                    let i = y * w + x;
                    let own = labels[i] as usize;
                    if run.own != Some(own) {
                        // A new run of one superpixel along the row: flush the last one's sums
                        // and gather this one's candidates and centres contiguously.
                        run.flush(&mut acc);
                        run.start(own, &items[start[own] as usize..start[own + 1] as usize], centres);
                    }
                    // The window holds i itself.
                    let q = Pixel { lab: prob.img.lab[i], x: x as f64, y: y as f64, rho: prob.rho[i] };
                    let s = run.add(prob, &q, (total - 1) as f64, &counts);
                    if s.is_finite() {
                        e += k as f64 / s;
                    }
                }
                run.flush(&mut acc);
                // Empty the counters for the next row.
                for &(row, half) in &valid {
                    for &l in &labels[row + w - 1 - half.min(w - 1)..row + w] {
                        counts[l as usize] -= 1;
                    }
                }
            }
            (e, acc)
        })
        .collect();
    let mut e = 0.0;
    let mut acc = vec![[0.0f64; 7]; k];
    for (be, bacc) in blocks {
        e += be;
        for (a, b) in acc.iter_mut().zip(bacc) {
            for c in 0..7 {
                a[c] += b[c];
            }
        }
    }
    let next = acc
        .iter()
        .map(|a| (a[3] > 0.0 && a[6] > 0.0).then(|| [a[0] / a[3], a[1] / a[3], a[2] / a[3], a[4] / a[6], a[5] / a[6]]))
        .collect();
    (e, next)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two colour halves split at x = 20, and a partition into vertical strips that ignores it.
    fn edge_image() -> (LabImage, Vec<u32>) {
        let (w, h) = (40, 24);
        let img = LabImage::new(
            [w, h],
            (0..w * h).map(|i| if i % w < 20 { [30.0, 5.0, 5.0] } else { [70.0, -5.0, 10.0] }).collect(),
        )
        .unwrap();
        // Four strips of width 10 with a boundary at x = 17 instead of 20.
        let cut = [0, 10, 17, 30, 40];
        let labels =
            (0..w * h).map(|i| (0..4).find(|&s| i % w >= cut[s] && i % w < cut[s + 1]).unwrap() as u32).collect();
        (img, labels)
    }

    #[test]
    fn boundaries_move_onto_the_colour_edge() {
        let (img, labels) = edge_image();
        let rho = vec![1.0; img.len()];
        let out = local_hewcvt(&img, &rho, labels, 4, &LocalParams { lambda: 0.001, omega: 2, ..Default::default() })
            .unwrap();
        let w = 40;
        for y in 0..24 {
            for x in 0..40 {
                let l = out.labels[y * w + x];
                if x < 20 {
                    assert!(l <= 1, "pixel ({x}, {y}) in {l}");
                } else {
                    assert!(l >= 2, "pixel ({x}, {y}) in {l}");
                }
            }
        }
        assert!(out.moved[0] > 0);
    }

    #[test]
    fn sliding_counts_match_a_direct_walk() {
        // The energy from the sliding window equals the energy from walking each disk.
        let (img, labels) = edge_image();
        let rho: Vec<f64> = (0..img.len()).map(|i| 0.5 + (i % 7) as f64 * 0.2).collect();
        let k = 4;
        let p = LocalParams::default();
        let r = p.omega as isize;
        let prob = Problem {
            img: &img,
            rho: &rho,
            k,
            inv_nc2: 1.0 / (p.nc * p.nc),
            inv_ns2: k as f64 / img.len() as f64,
            two_lambda: 2.0 * p.lambda,
            runs: (-r..=r).map(|dy| (dy, ((r * r - dy * dy) as f64).sqrt().floor() as isize)).collect(),
            disk: 0,
        };
        let centres = plain_means(&img, &labels, k);
        let (e, _) = update(&prob, &labels, &centres);
        let (start, items) = adjacency(&labels, img.dims, k);
        let (w, h) = (40isize, 24isize);
        let mut direct = 0.0;
        for i in 0..img.len() {
            let (x, y) = (i as isize % w, i as isize / w);
            let own = labels[i] as usize;
            let nb = &items[start[own] as usize..start[own + 1] as usize];
            let d: Vec<f64> = nb
                .iter()
                .map(|&l| {
                    let mut out = 0;
                    for dy in -r..=r {
                        for dx in -r..=r {
                            let (a, b) = (x + dx, y + dy);
                            if (dx, dy) != (0, 0)
                                && dx * dx + dy * dy <= r * r
                                && a >= 0
                                && b >= 0
                                && a < w
                                && b < h
                                && labels[(b * w + a) as usize] != l
                            {
                                out += 1;
                            }
                        }
                    }
                    prob.dist(&prob.pixel(i % img.dims[0], i / img.dims[0]), &centres[l as usize], out as f64)
                })
                .collect();
            direct += k as f64 / d.iter().map(|v| 1.0 / v).sum::<f64>();
        }
        assert!((e - direct).abs() < 1e-9 * direct, "{e} vs {direct}");
    }

    #[test]
    fn same_result_on_one_and_four_threads() {
        let (img, labels) = edge_image();
        let rho = vec![1.0; img.len()];
        let run = |t: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .unwrap()
                .install(|| local_hewcvt(&img, &rho, labels.clone(), 4, &LocalParams::default()).unwrap())
        };
        let (a, b) = (run(1), run(4));
        assert_eq!(a.labels, b.labels);
        assert_eq!(a.energy, b.energy);
    }

    #[test]
    fn rejects_bad_parameters() {
        let (img, labels) = edge_image();
        let rho = vec![1.0; img.len()];
        for p in [
            LocalParams { lambda: -1.0, ..Default::default() },
            LocalParams { omega: 0, ..Default::default() },
            LocalParams { nc: 0.0, ..Default::default() },
        ] {
            assert!(local_hewcvt(&img, &rho, labels.clone(), 4, &p).is_err());
        }
        assert!(local_hewcvt(&img, &rho, labels.clone(), 3, &LocalParams::default()).is_err());
        assert!(local_hewcvt(&img, &rho[1..], labels, 4, &LocalParams::default()).is_err());
    }
}
