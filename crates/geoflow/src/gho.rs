//! The GHO flows (thesis (7.5) and (7.11)) on the Loop limit surface, semi-implicit in time.
//!
//! State: control points X whose limit surface interpolates the input (so zero steps return the
//! input), in units of the mean edge length h̄ — □H scales as length⁻⁴, so Δt and T only mean
//! what the thesis means (its meshes are in voxels, h̄ ≈ 1) after this normalisation. A step,
//! with the normal speed w in the basis, nodal normals n_i = ∫φ_i n / |∫φ_i n|, the lumped
//! mass D_i = ∫φ_i, the mean curvature h = C⁻¹ b with b_i = ½ (M^L X)_i · n_i (the weak form
//! ∫φ_i H n = ½∫∇φ_i·∇x, first derivatives only) and X = diag(χ):
//!
//!   D w = −X P X h(x + Δt w n),   h(x + Δt w n) ≈ h + (Δt/2) D⁻¹ M^L w   (δH = −½Δ(δx·n)),
//!   ⇒ (D + (Δt/2) X P X D⁻¹ M^L) w = −X P X h,
//!
//! solved by BiCGSTAB; with χ outside □ only ([`crate::weight::Placement::Outside`], the
//! thesis' (7.11)) the inner X is the identity. For the rectified P ([`crate::operator`]),
//! χ ≥ 0 and no held vertices, the iteration matrix D⁻¹ X P X D⁻¹ M^L is the product of two
//! positive semi-definite matrices, D⁻¹XPXD⁻¹ and M^L, so its eigenvalues are real and ≥ 0:
//! the step is stable for any Δt. Then the speed's mean is removed (∫w dA = 0, which the
//! unweighted flow has exactly and χ breaks), X_i += Δt w_i n_i + vΔt T_i with T_i the tangent
//! part of the pull toward the area-weighted centroid of the incident faces (thesis (7.11)'s
//! regularisation), and, by default, the enclosed volume of the output mesh is restored by a
//! normal offset (a few Newton steps on V). A step is rejected — and retried at Δt/2 — if the
//! solve fails or a vertex would move more than h̄ (once Δt is down to dt/16, the step is taken
//! with those vertices' speeds cut to h̄/Δt instead); an accepted step whose limit surface then
//! cannot be assembled (a degenerate patch) is taken back and retried at Δt/2 the same way.
//! Δt grows back after three accepted steps. The flow runs for the time `steps · dt`.
//!
//! The anisotropic flow reads χ's principal curvatures off the surface regularised at scale τ,
//! X_τ = (C + τ M^L)⁻¹ C X (one implicit heat step, the regularisation of Catté et al. 1992 and
//! Clarenz, Diewald and Rumpf 2000), not off the noisy surface itself, where a crease and a
//! noise spike have curvatures of the same size. The operator P stays that of the surface
//! itself: on a flat face its rate is the noise's own curvature, which is what removes it.

use geometry::vec3::{add, cross, dot, norm, scale, sub};
use geometry::{Topology, TriMesh};
use serde::{Deserialize, Serialize};
use subdiv_iga::assemble::{AssemblyParams, Plan};

use crate::creases::{CreaseParams, crease_vertices};
use crate::discrete::{Discrete, Which};
use crate::error::{GeoflowError, invalid};
use crate::krylov::{bicgstab, cg};
use crate::operator::{Gho, LOAD_K1, LOAD_K2, LOAD_N, LOADS, Metric};
use crate::weight::{Placement, Weight, chi};

/// Once Δt is down to `dt / 2^LIMIT_AFTER`, a step that would move a vertex more than h̄ is
/// taken with those vertices' speeds cut to h̄/Δt instead of being halved again. Slivers of the
/// noisy input (SharpSphere's: lumped areas of 0.013–0.03 h̄², curvatures of 20–60/h̄)
/// otherwise hold Δt between 2e-4 and 8e-4 for thousands of steps; the flows whose Δt stays
/// above that are not touched by it.
const LIMIT_AFTER: i32 = 4;

/// Parameters of the GHO flows (thesis defaults where it gives them).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GhoParams {
    /// Steps of `dt`. The default, 20 of 0.1, runs for the thesis' time t = 2 (100 steps of
    /// 0.02 on tet meshes; 150 on hex meshes).
    pub steps: usize,
    /// The time step in h̄ units. The thesis takes 0.02; 100 steps of it barely moved the noisy
    /// cube with the flow before session 27 (19.8° → 16.1°), so the default is 0.1.
    pub dt: f64,
    /// The anisotropic weight's threshold T on |κ|, in 1/h̄ (the thesis: 0.01, in its voxel
    /// units; 0.4 tells the creases of the denoising pairs from their noise once regularised).
    pub threshold: f64,
    /// The values of χ's cases 3–5 ([`Weight`]).
    pub weight: Weight,
    /// Where χ enters the flow ([`Placement`]; the thesis: outside □).
    pub placement: Placement,
    /// Where χ's cases apply: everywhere (None, the default, as the thesis), or near the
    /// creases of the pre-filtered input, χ = 1 elsewhere ([`crate::creases`]).
    pub creases: Option<CreaseParams>,
    /// The scale τ, in h̄², of the surface χ's curvatures are read from: X_τ = (C + τM^L)⁻¹CX
    /// (0: the surface itself, as the thesis does).
    pub chi_scale: f64,
    /// The tangential speed v of (7.11) (the thesis leaves it open; 0 turns it off).
    pub tangent_speed: f64,
    /// Rectified (default) or the literal sign(K)·□.
    pub literal: bool,
    /// The rectified operator's curvature floor ε in 1/h̄ ([`crate::operator::Gho::floor`];
    /// 0: the thesis' operator). The default 0.2 gives a flat face a base rate where □ itself
    /// vanishes; with the ratio weight the creases, frozen, are not rounded by it.
    pub floor: f64,
    /// The rectified operator's curvature cap in 1/h̄ ([`crate::operator::Gho::cap`]; ∞: the
    /// thesis' operator).
    pub cap: f64,
    /// Take the input as the control mesh (the thesis; default) rather than fitting control
    /// points whose limit surface interpolates it: the fit multiplies vertex-scale noise in the
    /// control net by about 4 (the limit stencil passes the highest frequency at 1/4), the
    /// control mesh starts from its already smoother limit (Twelve at t = 2, χ outside, session
    /// 27: 7.9° against 16.6°). The fit keeps zero steps the identity.
    pub control_mesh: bool,
    /// Restore the enclosed volume after every step.
    pub volume_restore: bool,
    /// Sub-patch levels of irregular patches (the spectrum uses 10; the flow needs less).
    pub levels: u32,
    /// Gauss points per patch: 6, 12 or 16.
    pub quadrature_points: usize,
    /// How many times a step may be halved in a row before the flow gives up; Δt never goes
    /// below `dt / 2^max_halvings` (a flow taken back at the same time again and again ends
    /// with an error rather than creeping toward it).
    pub max_halvings: u32,
}

impl Default for GhoParams {
    fn default() -> Self {
        GhoParams {
            steps: 20,
            dt: 0.1,
            threshold: 0.4,
            weight: Weight::Ratio,
            placement: Placement::Both,
            creases: None,
            chi_scale: 1.0,
            tangent_speed: 1.0,
            literal: false,
            floor: 0.2,
            cap: f64::INFINITY,
            control_mesh: true,
            volume_restore: true,
            levels: 4,
            quadrature_points: 6,
            max_halvings: 10,
        }
    }
}

impl GhoParams {
    fn validate(&self) -> Result<(), GeoflowError> {
        if !(self.dt > 0.0 && self.dt.is_finite()) {
            return Err(invalid("dt", format!("{} (positive and finite)", self.dt)));
        }
        if self.steps > 1_000_000 {
            return Err(invalid("steps", format!("{} (at most 1e6)", self.steps)));
        }
        if !(self.threshold > 0.0 && self.threshold.is_finite()) {
            return Err(invalid("threshold", format!("{} (positive and finite)", self.threshold)));
        }
        if !(self.chi_scale >= 0.0 && self.chi_scale.is_finite()) {
            return Err(invalid("chi_scale", format!("{} (non-negative and finite)", self.chi_scale)));
        }
        if !(self.floor >= 0.0 && self.floor.is_finite()) {
            return Err(invalid("floor", format!("{} (non-negative and finite)", self.floor)));
        }
        if !(self.cap > 0.0) {
            return Err(invalid("cap", format!("{} (positive; infinite for none)", self.cap)));
        }
        if !(self.tangent_speed >= 0.0 && self.tangent_speed.is_finite()) {
            return Err(invalid("tangent_speed", format!("{} (non-negative and finite)", self.tangent_speed)));
        }
        if let Some(c) = &self.creases {
            c.validate()?;
        }
        Ok(())
    }
}

/// What a GHO run did.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct GhoStats {
    /// Accepted steps.
    pub steps: usize,
    /// Rejected attempts (each halved Δt).
    pub dt_halvings: usize,
    /// The smallest Δt used.
    pub dt_min: f64,
    /// The largest BiCGSTAB iteration count of an accepted step.
    pub solver_iterations_max: usize,
    /// The largest relative volume drift of one step before the restore.
    pub volume_drift_raw_max: f64,
    /// Vertices per case of χ (1–5) at the last step (anisotropic flow only; the vertices away
    /// from the creases count in case 1).
    pub chi_cases: [usize; 5],
    /// Vertices where χ's cases apply (near a crease, [`GhoParams::creases`]; all of them
    /// without; none in the isotropic flow).
    pub crease_vertices: usize,
    /// Whether the mesh was operated on a refined connectivity (patches with two extraordinary
    /// vertices).
    pub refined: bool,
    /// The input's [`crate::metrics::edge_length_spread`]; above [`GRADED`] the flow is not
    /// expected to keep the shape.
    pub edge_spread: f64,
}

/// An edge spread above which the GHO flows are not expected to keep the shape: the graded
/// meshes measured (couplingdown 52, rotor_small 37, femur 9.9) are 11–18° (mean face-normal
/// angle) from their own limit surface when clean, the other fixtures (spread 1.6–6.9) 0.7–4.2°.
pub const GRADED: f64 = 8.0;

/// Runs the isotropic (7.5) or anisotropic (7.11) flow on a closed, oriented 2-manifold for
/// the time `p.steps · p.dt`; vertices marked in `fixed` do not move.
pub fn gho_flow(
    mesh: &TriMesh,
    fixed: Option<&[bool]>,
    anisotropic: bool,
    p: &GhoParams,
) -> Result<(TriMesh, GhoStats), GeoflowError> {
    let mut run = GhoRun::new(mesh, fixed, anisotropic, p)?;
    while !run.done() {
        run.step()?;
    }
    Ok((run.output(), run.stats().clone()))
}

/// A GHO flow in progress: set up once (the fit, the assembly plan), then advanced a step at a
/// time.
pub struct GhoRun {
    ctx: Context,
    plan: Plan,
    op: Gho,
    /// The input's positions and triangles, the normalisation.
    original: TriMesh,
    h_bar: f64,
    centre: [f64; 3],
    x: Vec<[f64; 3]>,
    y: Vec<[f64; 3]>,
    stats: GhoStats,
    t: f64,
    t_end: f64,
    dt: f64,
    good: usize,
    /// The state before the last accepted step, to take it back when the limit surface it
    /// made cannot be assembled.
    before: Option<State>,
}

/// Control points, output positions, time.
type State = (Vec<[f64; 3]>, Vec<[f64; 3]>, f64);

impl GhoRun {
    /// Checks the input and sets up the flow.
    pub fn new(
        mesh: &TriMesh,
        fixed: Option<&[bool]>,
        anisotropic: bool,
        p: &GhoParams,
    ) -> Result<GhoRun, GeoflowError> {
        p.validate()?;
        geometry::validate::check_finite(&mesh.positions)?;
        let topo = Topology::new(mesh)?;
        topo.require_closed_manifold(mesh)?;
        if let Some(f) = fixed
            && f.len() != mesh.num_vertices()
        {
            return Err(invalid("fixed", format!("{} flags for {} vertices", f.len(), mesh.num_vertices())));
        }
        let n = mesh.num_vertices();
        let free: Vec<bool> = (0..n).map(|v| !fixed.is_some_and(|f| f[v])).collect();
        // Outward orientation (the literal operator's sign depends on it), unit mean edge length.
        let flip = mesh.signed_volume() < 0.0;
        let triangles: Vec<[u32; 3]> =
            if flip { mesh.triangles.iter().map(|&[a, b, c]| [a, c, b]).collect() } else { mesh.triangles.clone() };
        let h_bar = mesh.mean_edge_length();
        if !(h_bar > 0.0) {
            return Err(invalid("mesh", "all edges have zero length"));
        }
        let centre = scale(mesh.positions.iter().fold([0.0; 3], |a, &x| add(a, x)), 1.0 / n as f64);
        let unit =
            TriMesh::new(mesh.positions.iter().map(|&x| scale(sub(x, centre), 1.0 / h_bar)).collect(), triangles);
        // The thesis takes the mesh itself as the control mesh; the default fits control points
        // whose limit passes through the vertices, so that no step is no change.
        let control = if p.control_mesh { unit.clone() } else { subdiv_iga::fit::fit_limit(&unit)? };
        let plan = Plan::new(
            &control,
            &AssemblyParams { quadrature_points: p.quadrature_points, levels: p.levels, slo: None },
            true,
        )?;
        let y = unit.positions.clone();
        let near_crease = match (&p.creases, anisotropic) {
            (Some(c), true) => Some(crease_vertices(mesh, &topo, c)?),
            _ => None,
        };
        let stats = GhoStats {
            dt_min: p.dt,
            refined: plan.is_refined(),
            edge_spread: crate::metrics::edge_length_spread(mesh, &topo),
            crease_vertices: match (&near_crease, anisotropic) {
                (_, false) => 0,
                (None, true) => n,
                (Some(m), true) => m.iter().filter(|&&c| c).count(),
            },
            ..Default::default()
        };
        Ok(GhoRun {
            ctx: Context {
                v0: unit.signed_volume(),
                held: Held::new(&unit, &topo, &free),
                near_crease,
                unit,
                topo,
                free,
                anisotropic,
                p: *p,
            },
            plan,
            op: Gho { metric: if p.literal { Metric::Literal } else { Metric::Rectified }, floor: p.floor, cap: p.cap },
            original: mesh.clone(),
            h_bar,
            centre,
            x: control.positions,
            y,
            stats,
            t: 0.0,
            t_end: p.dt * p.steps as f64,
            dt: p.dt,
            good: 0,
            before: None,
        })
    }

    /// Whether the flow has run its time.
    pub fn done(&self) -> bool {
        self.t >= self.t_end * (1.0 - 1e-12)
    }

    /// The flow's time so far (h̄ units; `steps · dt` at the end).
    pub fn time(&self) -> f64 {
        self.t
    }

    /// What the run did so far.
    pub fn stats(&self) -> &GhoStats {
        &self.stats
    }

    /// One accepted step (retried at half the step until it is accepted, at most
    /// `max_halvings` times in a row).
    pub fn step(&mut self) -> Result<(), GeoflowError> {
        let p = self.ctx.p;
        let tau = if self.ctx.anisotropic { p.chi_scale } else { 0.0 };
        let mut halvings = 0;
        let mut cache: Option<(Discrete<'_>, Option<Discrete<'_>>)> = None;
        loop {
            let dt_try = self.dt.min((self.t_end - self.t).max(0.0)).max(f64::MIN_POSITIVE);
            // The operators at X (and at X_τ) are kept over the retries of one step: only a
            // take-back changes X.
            if cache.is_none() {
                let ops = match Discrete::new(&self.plan, &self.x, &self.op) {
                    Ok(ops) => ops,
                    // The last accepted step made a limit surface with a degenerate patch: it is
                    // taken back and retried at half the step, as a rejected step would be. The
                    // input's own limit surface failing is an error.
                    Err(e @ subdiv_iga::SubdivError::DegenerateLimitSurface { .. }) if self.before.is_some() => {
                        let (x, y, t) = self.before.take().unwrap_or_default();
                        let reason = format!("the step to t = {:.4} made {e}", self.t);
                        (self.x, self.y, self.t) = (x, y, t);
                        self.stats.steps -= 1;
                        self.stats.dt_halvings += 1;
                        halvings += 1;
                        trace(|| {
                            format!(
                                "step {} t {:.4} dt {:.2e}: taken back: {reason}",
                                self.stats.steps, self.t, self.dt
                            )
                        });
                        // The count in this call is not enough: a flow that degenerates at a fixed
                        // time t* is taken back once per call and creeps toward t* with ever smaller
                        // steps (seen on the brain's grey-matter boundary: hours without an error).
                        if halvings > p.max_halvings || 0.5 * self.dt < self.dt_floor() {
                            return Err(GeoflowError::Diverged { step: self.stats.steps, reason });
                        }
                        self.dt *= 0.5;
                        self.stats.dt_min = self.stats.dt_min.min(self.dt);
                        self.good = 0;
                        continue;
                    }
                    Err(e) => return Err(e.into()),
                };
                let smoothed = match regularised(&self.plan, &self.op, &self.x, &ops, tau) {
                    Ok(s) => s,
                    Err(reason) => return Err(GeoflowError::Diverged { step: self.stats.steps, reason }),
                };
                cache = Some((ops, smoothed));
            }
            let Some((ops, smoothed)) = cache.as_ref() else { continue };
            let curv = smoothed.as_ref().unwrap_or(ops);
            let limit = dt_try <= p.dt * 0.5f64.powi(LIMIT_AFTER) * (1.0 + 1e-9);
            match self.ctx.try_step(ops, curv, &self.x, &self.y, dt_try, limit) {
                Ok((x1, y1, info)) => {
                    let x0 = std::mem::replace(&mut self.x, x1);
                    let y0 = std::mem::replace(&mut self.y, y1);
                    self.before = Some((x0, y0, self.t));
                    self.t += dt_try;
                    let st = &mut self.stats;
                    st.steps += 1;
                    st.solver_iterations_max = st.solver_iterations_max.max(info.iterations);
                    st.volume_drift_raw_max = st.volume_drift_raw_max.max(info.drift.abs());
                    st.chi_cases = info.cases;
                    self.good += 1;
                    trace(|| format!("step {} t {:.4} dt {dt_try:.2e}: accepted", self.stats.steps, self.t));
                    if self.good >= 3 && self.dt < p.dt {
                        self.dt = (2.0 * self.dt).min(p.dt);
                        self.good = 0;
                    }
                    return Ok(());
                }
                Err(reason) => {
                    trace(|| format!("step {} t {:.4} dt {dt_try:.2e}: {reason}", self.stats.steps, self.t));
                    self.stats.dt_halvings += 1;
                    halvings += 1;
                    if halvings > p.max_halvings || 0.5 * dt_try < self.dt_floor() {
                        return Err(GeoflowError::Diverged { step: self.stats.steps, reason });
                    }
                    self.dt = 0.5 * dt_try;
                    self.stats.dt_min = self.stats.dt_min.min(self.dt);
                    self.good = 0;
                }
            }
        }
    }

    /// The smallest Δt the flow may take: `dt / 2^max_halvings`, except where the flow's
    /// remaining time is itself shorter.
    fn dt_floor(&self) -> f64 {
        let p = self.ctx.p;
        (p.dt * 0.5f64.powi(p.max_halvings as i32)).min(0.5 * (self.t_end - self.t)).max(f64::MIN_POSITIVE)
    }

    /// The current surface, in the input's coordinates and orientation; fixed vertices exactly
    /// where they were.
    pub fn output(&self) -> TriMesh {
        let out = self
            .y
            .iter()
            .zip(&self.original.positions)
            .zip(&self.ctx.free)
            .map(|((&q, &orig), &f)| if f { add(scale(q, self.h_bar), self.centre) } else { orig })
            .collect();
        TriMesh::new(out, self.original.triangles.clone())
    }
}

/// The operators at X_τ = (C + τM^L)⁻¹ C X, whose curvatures χ reads (None where χ reads the
/// surface itself: τ = 0). `ops` are the operators at X.
fn regularised<'a>(
    plan: &'a Plan,
    op: &Gho,
    x: &[[f64; 3]],
    ops: &Discrete<'_>,
    tau: f64,
) -> Result<Option<Discrete<'a>>, String> {
    if tau == 0.0 {
        return Ok(None);
    }
    let n = x.len();
    let (dm, ds) = (ops.diag(Which::Mass), ops.diag(Which::Stiffness));
    let diag: Vec<f64> = (0..n).map(|i| dm[i] + tau * ds[i]).collect();
    let apply = |v: &[f64], out: &mut [f64]| {
        let mut lv = vec![0.0; n];
        ops.mul(Which::Mass, v, out);
        ops.mul(Which::Stiffness, v, &mut lv);
        for (o, l) in out.iter_mut().zip(&lv) {
            *o += tau * l;
        }
    };
    let cx = ops.mul3(Which::Mass, x);
    let mut xs = x.to_vec();
    for c in 0..3 {
        let b: Vec<f64> = cx.iter().map(|p| p[c]).collect();
        let (sol, s) = cg(apply, &diag, &b, 1e-10, 2000);
        if !s.converged {
            return Err(format!("the regularised surface's solve did not converge ({:.1e})", s.relative_residual));
        }
        for (p, v) in xs.iter_mut().zip(sol) {
            p[c] = v;
        }
    }
    Discrete::new(plan, &xs, op)
        .map(Some)
        .map_err(|e| format!("the regularised surface (scale {tau}) cannot be assembled: {e}"))
}

/// A line per step attempt on stderr when `GEOFLOW_TRACE` is set (long runs, e.g. a mesher's
/// interfaces, otherwise say nothing until they end).
fn trace(line: impl FnOnce() -> String) {
    if std::env::var_os("GEOFLOW_TRACE").is_some() {
        eprintln!("geoflow: {}", line());
    }
}

struct StepInfo {
    iterations: usize,
    drift: f64,
    cases: [usize; 5],
}

/// An accepted step: the control points, the output positions, what it took.
type Accepted = (Vec<[f64; 3]>, Vec<[f64; 3]>, StepInfo);

/// What every step of one run shares.
struct Context {
    /// The input in h̄ units (outward).
    unit: TriMesh,
    topo: Topology,
    free: Vec<bool>,
    held: Held,
    /// Where χ's cases apply (None: everywhere).
    near_crease: Option<Vec<bool>>,
    anisotropic: bool,
    p: GhoParams,
    /// The enclosed volume to keep.
    v0: f64,
}

impl Context {
    fn limit(&self, x: &[[f64; 3]]) -> Vec<[f64; 3]> {
        subdiv_iga::fit::limit_positions(&TriMesh::new(x.to_vec(), self.unit.triangles.clone()), &self.topo)
    }

    fn volume(&self, y: &[[f64; 3]]) -> f64 {
        TriMesh::new(y.to_vec(), self.unit.triangles.clone()).signed_volume()
    }

    /// One attempt at the step `dt` from control points `x` (limit positions `y`); `curv` holds
    /// the curvatures χ reads (`ops` itself, or the regularised surface's operators).
    fn try_step(
        &self,
        ops: &Discrete<'_>,
        curv: &Discrete<'_>,
        x: &[[f64; 3]],
        y: &[[f64; 3]],
        dt: f64,
        limit: bool,
    ) -> Result<Accepted, String> {
        let (unit, topo, free, anisotropic, p, v0) =
            (&self.unit, &self.topo, &self.free[..], self.anisotropic, &self.p, self.v0);
        let n = x.len();
        let d = &ops.lumped;
        let load = |i: usize, k: usize| ops.loads[i * LOADS + k];
        let normals: Vec<[f64; 3]> = (0..n)
            .map(|i| {
                let v = [load(i, LOAD_N), load(i, LOAD_N + 1), load(i, LOAD_N + 2)];
                scale(v, 1.0 / norm(v).max(f64::MIN_POSITIVE))
            })
            .collect();
        // h = C⁻¹ b, b_i = ½ (M^L X)_i · n_i: the weak mean curvature ∫φ_i H n = ½∫∇φ_i·∇x needs
        // first derivatives only. The L2 projection of the pointwise H (second derivatives)
        // overshoots by an order of magnitude where a noisy limit surface has curvature spikes
        // (a valence-4 vertex of the Block pair: −64 against local means of −6) and ran away;
        // clamped to the ring's range it was stable but denoised more slowly (Twelve 8.49°
        // against 7.95° now, Fandisk 10.94° against 10.32°; docs/geoflow.md).
        let lx = ops.mul3(Which::Stiffness, x);
        let b_h: Vec<f64> = (0..n).map(|i| 0.5 * dot(lx[i], normals[i])).collect();
        let mass_diag = ops.diag(Which::Mass);
        let (h, s) = cg(|v, out| ops.mul(Which::Mass, v, out), &mass_diag, &b_h, 1e-8, 1000);
        if !s.converged {
            return Err(format!("the mean-curvature projection did not converge ({:.1e})", s.relative_residual));
        }
        let mut cases = [0usize; 5];
        // χ at every vertex (the held ones too: with Placement::Both their H is weighted by
        // their own curvatures, not hidden), and the rows: χ (times sign K for the literal
        // flow), zero where held.
        let weights: Vec<f64> = (0..n)
            .map(|i| {
                if !anisotropic {
                    return 1.0;
                }
                if self.near_crease.as_ref().is_some_and(|m| !m[i]) {
                    if free[i] {
                        cases[0] += 1;
                    }
                    return 1.0;
                }
                let kappa = |k: usize| curv.loads[i * LOADS + k] / curv.lumped[i];
                let (c, case) = chi(kappa(LOAD_K1), kappa(LOAD_K2), p.threshold, p.weight);
                if free[i] {
                    cases[case.number() - 1] += 1;
                }
                if p.literal { c } else { c.abs() }
            })
            .collect();
        let rows: Vec<f64> = (0..n)
            .map(|i| {
                if !free[i] {
                    return 0.0;
                }
                let kappa = |k: usize| curv.loads[i * LOADS + k] / curv.lumped[i];
                if p.literal { weights[i] * (kappa(LOAD_K1) * kappa(LOAD_K2)).signum() } else { weights[i] }
            })
            .collect();
        let pl = ops.diag_product(Which::Extra, Which::Stiffness);
        let inner: Vec<f64> =
            if anisotropic && p.placement == Placement::Both { weights.clone() } else { vec![1.0; n] };
        let precond: Vec<f64> = (0..n).map(|i| d[i] + 0.5 * dt * (rows[i] * inner[i] * pl[i]).max(0.0)).collect();
        let mut ph = vec![0.0; n];
        let hw: Vec<f64> = (0..n).map(|i| inner[i] * h[i]).collect();
        ops.mul(Which::Extra, &hw, &mut ph);
        let rhs: Vec<f64> = (0..n).map(|i| -rows[i] * ph[i]).collect();
        let apply = |v: &[f64], out: &mut [f64]| {
            let mut lv = vec![0.0; n];
            ops.mul(Which::Stiffness, v, &mut lv);
            // (l·c)/D: with c = 1 (χ outside) the digits of l/D exactly.
            for ((l, di), c) in lv.iter_mut().zip(d).zip(&inner) {
                *l = *l * c / di;
            }
            let mut plv = vec![0.0; n];
            ops.mul(Which::Extra, &lv, &mut plv);
            for i in 0..n {
                out[i] = d[i] * v[i] + 0.5 * dt * rows[i] * plv[i];
            }
        };
        let (mut w, s) = bicgstab(apply, &precond, &rhs, 1e-8, 1000);
        trace(|| format!("  bicgstab {}", s.iterations));
        if !s.converged || w.iter().any(|v| !v.is_finite()) {
            return Err(format!("the step's solve did not converge ({:.1e})", s.relative_residual));
        }
        // ∫ w dA = 0 over the moving vertices.
        let moving: Vec<bool> = (0..n).map(|i| rows[i] != 0.0).collect();
        let (num, den) = (0..n).filter(|&i| moving[i]).fold((0.0, 0.0), |(a, b), i| (a + d[i] * w[i], b + d[i]));
        if den > 0.0 {
            for i in (0..n).filter(|&i| moving[i]) {
                w[i] -= num / den;
            }
        }
        let max_move = w.iter().map(|v| (dt * v).abs()).fold(0.0, f64::max);
        if max_move > 1.0 && std::env::var_os("GEOFLOW_TRACE").is_some() {
            let i = (0..n).max_by(|&a, &b| w[a].abs().total_cmp(&w[b].abs())).unwrap_or(0);
            let k1 = load(i, LOAD_K1) / d[i];
            let k2 = load(i, LOAD_K2) / d[i];
            eprintln!(
                "  vertex {i}: w {:.3e} h {:.3e} D {:.3e} κ {k1:.2e} {k2:.2e} valence {} |h|max {:.2e} P·h {:.3e}",
                w[i],
                h[i],
                d[i],
                self.topo.vertex_vertices.row(i).len(),
                h.iter().fold(0.0f64, |a, x| a.max(x.abs())),
                ph[i]
            );
        }
        if limit {
            for v in w.iter_mut() {
                *v = v.clamp(-1.0 / dt, 1.0 / dt);
            }
        } else if max_move > 1.0 {
            return Err(format!("a vertex would move {max_move:.2} h̄ in one step"));
        }
        let tau = p.tangent_speed * dt;
        let tangent = if tau > 0.0 { tangential(unit, topo, y) } else { vec![[0.0; 3]; n] };
        let mut x1 = x.to_vec();
        for i in (0..n).filter(|&i| free[i]) {
            x1[i] = add(add(x1[i], scale(normals[i], dt * w[i])), scale(tangent[i], tau));
        }
        let mut y1 = self.hold(&mut x1)?;
        let drift = (self.volume(&y1) - v0) / v0.abs();
        if p.volume_restore {
            let area: f64 = (0..n).filter(|&i| free[i]).map(|i| d[i]).sum();
            for _ in 0..3 {
                let dv = v0 - self.volume(&y1);
                if area <= 0.0 || dv.abs() <= 1e-13 * v0.abs() {
                    break;
                }
                let delta = dv / area;
                for i in (0..n).filter(|&i| free[i]) {
                    x1[i] = add(x1[i], scale(normals[i], delta));
                }
                y1 = self.hold(&mut x1)?;
            }
        }
        Ok((x1, y1, StepInfo { iterations: s.iterations, drift, cases }))
    }

    /// The output of control points `x`, with the fixed vertices held where they were: their own
    /// control points are solved for so that their limit positions stay, and the positions are
    /// then set exactly. The held rows of the limit stencil, (1 − nχ_n) x_v + χ_n Σ x_w, divided
    /// by χ_n are symmetric (the held block of 3/(8β_n)·I + adjacency), so the correction is a CG
    /// solve. Jacobi passes were used before: they diverge where held vertices of valence ≤ 5
    /// neighbour each other (the diagonal 1 − nχ_n is then smaller than the ring's nχ_n) — on the
    /// brain's grey-matter boundary the held block's Jacobi radius is 1.5, and after ten steps
    /// a patch lost its tangent plane whatever Δt.
    fn hold(&self, x: &mut [[f64; 3]]) -> Result<Vec<[f64; 3]>, String> {
        let (unit, topo, held) = (&self.unit, &self.topo, &self.held);
        let mut y = self.limit(x);
        if held.vertices.is_empty() {
            return Ok(y);
        }
        let apply = |d: &[f64], out: &mut [f64]| {
            for (k, &v) in held.vertices.iter().enumerate() {
                let ring: f64 = topo
                    .vertex_vertices
                    .row(v)
                    .iter()
                    .map(|&w| held.slot[w as usize])
                    .filter(|&j| j != usize::MAX)
                    .map(|j| d[j])
                    .sum();
                out[k] = held.diag[k] * d[k] + ring;
            }
        };
        for c in 0..3 {
            let rhs: Vec<f64> =
                held.vertices.iter().zip(&held.chi).map(|(&v, &ch)| (unit.positions[v][c] - y[v][c]) / ch).collect();
            if rhs.iter().map(|r| r * r).sum::<f64>().sqrt() <= held.negligible {
                continue;
            }
            let (d, st) = cg(apply, &held.diag, &rhs, 1e-12, 2000);
            if !st.converged || d.iter().any(|v| !v.is_finite()) {
                return Err(format!("the held vertices' control points did not solve ({:.1e})", st.relative_residual));
            }
            for (k, &v) in held.vertices.iter().enumerate() {
                x[v][c] += d[k];
            }
        }
        y = self.limit(x);
        for &v in &held.vertices {
            y[v] = unit.positions[v];
        }
        Ok(y)
    }
}

/// The held vertices' rows of the limit stencil divided by χ_n (see `Context::hold`).
struct Held {
    vertices: Vec<usize>,
    /// Each vertex's index among `vertices` (usize::MAX: free).
    slot: Vec<usize>,
    chi: Vec<f64>,
    /// 3/(8β_n) = (1 − nχ_n)/χ_n.
    diag: Vec<f64>,
    /// A right-hand side this small needs no solve.
    negligible: f64,
}

impl Held {
    fn new(unit: &TriMesh, topo: &Topology, free: &[bool]) -> Held {
        let vertices: Vec<usize> = (0..free.len()).filter(|&v| !free[v]).collect();
        let mut slot = vec![usize::MAX; free.len()];
        for (k, &v) in vertices.iter().enumerate() {
            slot[v] = k;
        }
        let valence = |v: usize| topo.vertex_vertices.row(v).len();
        let chi: Vec<f64> = vertices.iter().map(|&v| subdiv_iga::subdivide::limit_weight(valence(v))).collect();
        let diag = vertices.iter().zip(&chi).map(|(&v, &c)| (1.0 - valence(v) as f64 * c) / c).collect();
        Held { vertices, slot, chi, diag, negligible: 1e-15 * unit.bounding_box().diagonal().max(1.0) }
    }
}

/// Tangent part of the pull of each vertex toward the area-weighted centroid of its faces.
fn tangential(unit: &TriMesh, topo: &Topology, y: &[[f64; 3]]) -> Vec<[f64; 3]> {
    let m = TriMesh::new(y.to_vec(), unit.triangles.clone());
    let normals = m.vertex_normals();
    (0..y.len())
        .map(|v| {
            let (mut c, mut a) = ([0.0; 3], 0.0);
            for &f in topo.vertex_faces.row(v) {
                let t = m.corners(f as usize);
                let area = 0.5 * norm(cross(sub(t[1], t[0]), sub(t[2], t[0])));
                c = add(c, scale(add(add(t[0], t[1]), t[2]), area / 3.0));
                a += area;
            }
            if a <= 0.0 {
                return [0.0; 3];
            }
            let pull = sub(scale(c, 1.0 / a), y[v]);
            let nv = normals[v];
            sub(pull, scale(nv, dot(pull, nv)))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_whose_limit_surface_degenerates_is_taken_back_and_retried() {
        let sphere = geometry::generate::icosphere(2);
        let p = GhoParams { steps: 4, ..Default::default() };
        let mut run = GhoRun::new(&sphere, None, true, &p).expect("sphere");
        run.step().expect("first step");
        let (t1, halvings) = (run.t, run.stats.dt_halvings);
        let (x_before, _, t0) = run.before.clone().expect("the state before the step is kept");
        assert_eq!(t0, 0.0);
        // As if that step had collapsed the control net to a point: every patch's tangents are
        // exactly zero.
        let c = [0.0; 3];
        run.x.iter_mut().for_each(|x| *x = c);
        run.step().expect("the collapsed step is taken back and a shorter one taken");
        assert_eq!(run.stats.steps, 1, "one step taken back, one accepted");
        assert!(run.stats.dt_halvings > halvings);
        assert!(run.t > 0.0 && run.t < t1, "a shorter step from t = 0: {} vs {t1}", run.t);
        assert!(run.x.iter().zip(&x_before).any(|(a, b)| a != b));
        // Without a step to take back, a degenerate limit surface is the error it is.
        let mut fresh = GhoRun::new(&sphere, None, true, &p).expect("sphere");
        fresh.x.iter_mut().for_each(|x| *x = c);
        assert!(matches!(
            fresh.step(),
            Err(GeoflowError::Subdiv(subdiv_iga::SubdivError::DegenerateLimitSurface { .. }))
        ));
    }

    #[test]
    fn a_flow_taken_back_at_every_step_ends_with_an_error_not_a_creep() {
        // Each call takes the last step back once and then succeeds with a shorter one: counted
        // per call, the halvings never run out, and the flow creeps on forever.
        let sphere = geometry::generate::icosphere(2);
        let p = GhoParams { steps: 4, max_halvings: 3, ..Default::default() };
        let mut run = GhoRun::new(&sphere, None, true, &p).expect("sphere");
        run.step().expect("first step");
        let mut calls = 0;
        let err = loop {
            run.x.iter_mut().for_each(|x| *x = [0.0; 3]);
            calls += 1;
            assert!(calls <= 10, "still creeping after {calls} take-backs, dt {:.3e}", run.dt);
            if let Err(e) = run.step() {
                break e;
            }
        };
        assert!(matches!(err, GeoflowError::Diverged { .. }), "{err}");
        assert!(run.dt >= p.dt * 0.5f64.powi(p.max_halvings as i32), "dt {:.3e}", run.dt);
    }

    #[test]
    fn held_vertices_keep_their_limit_positions_exactly_step_after_step() {
        // Half the noisy cube held, its corners and edges included (valences 3–6 next to each
        // other): the limit of the control points must stay on the held positions, not only the
        // output positions that are set afterwards.
        let cube = geometry::generate::noisy_cube(3);
        let fixed: Vec<bool> = cube.positions.iter().map(|p| p[2] < 0.1).collect();
        let p = GhoParams { steps: 15, ..Default::default() };
        let mut run = GhoRun::new(&cube, Some(&fixed), true, &p).expect("cube");
        while !run.done() {
            run.step().expect("step");
            let lim = run.ctx.limit(&run.x);
            let worst = (0..lim.len())
                .filter(|&v| fixed[v])
                .map(|v| norm(sub(lim[v], run.ctx.unit.positions[v])))
                .fold(0.0, f64::max);
            assert!(worst < 1e-9, "held limit positions off by {worst:.2e} h̄ at t = {}", run.t);
        }
        let out = run.output();
        assert!((0..out.positions.len()).filter(|&v| fixed[v]).all(|v| out.positions[v] == cube.positions[v]));
        assert!((0..out.positions.len()).any(|v| !fixed[v] && out.positions[v] != cube.positions[v]));
    }
}
