//! The flow's operators over the control vertices. A mesh whose patches all have at most one
//! extraordinary vertex is assembled directly; otherwise the limit surface is integrated on the
//! once-refined connectivity and the coarse operators are applied as A₀x = Sᵀ(A₁(Sx)) — exact
//! (φ⁰ = Sᵀφ¹) and much cheaper per step than forming SᵀA₁S.

use subdiv_iga::SubdivError;
use subdiv_iga::assemble::{Integrand, Operators, Plan};
use subdiv_iga::subdivide::SparseRows;

/// Which of the assembled matrices.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Which {
    /// C.
    Mass,
    /// M^L.
    Stiffness,
    /// The integrand's stiffness.
    Extra,
}

/// The operators of one step.
pub struct Discrete<'a> {
    ops: Operators,
    s: Option<&'a SparseRows>,
    /// Coarse vertices.
    pub n: usize,
    /// Lumped mass ∫φ_i (row sums of C).
    pub lumped: Vec<f64>,
    /// The integrand's loads over the coarse vertices, n × k.
    pub loads: Vec<f64>,
}

fn s_transpose(s: &SparseRows, fine: &[f64], k: usize) -> Vec<f64> {
    let mut out = vec![0.0; s.columns * k];
    for i in 0..s.rows() {
        for (a, w) in s.row(i) {
            for l in 0..k {
                out[a as usize * k + l] += w * fine[i * k + l];
            }
        }
    }
    out
}

fn s_apply(s: &SparseRows, x: &[f64]) -> Vec<f64> {
    (0..s.rows()).map(|i| s.row(i).map(|(a, w)| w * x[a as usize]).sum()).collect()
}

impl<'a> Discrete<'a> {
    /// Assembles at the control points `x`.
    pub fn new(plan: &'a Plan, x: &[[f64; 3]], extra: &dyn Integrand) -> Result<Discrete<'a>, SubdivError> {
        let ops = plan.assemble_fine(x, Some(extra))?;
        let s = plan.refinement();
        let k = extra.loads();
        let fine_lumped: Vec<f64> = (0..ops.n).map(|i| ops.pattern.row(i).map(|j| ops.mass[j]).sum()).collect();
        let (lumped, loads) = match s {
            Some(s) => (s_transpose(s, &fine_lumped, 1), s_transpose(s, &ops.loads, k)),
            None => (fine_lumped, ops.loads.clone()),
        };
        Ok(Discrete { n: x.len(), ops, s, lumped, loads })
    }

    fn values(&self, which: Which) -> &[f64] {
        match which {
            Which::Mass => &self.ops.mass,
            Which::Stiffness => &self.ops.stiffness,
            Which::Extra => &self.ops.slo,
        }
    }

    /// y = A x over the coarse vertices.
    pub fn mul(&self, which: Which, x: &[f64], y: &mut [f64]) {
        let vals = self.values(which);
        match self.s {
            None => self.ops.pattern.mul(vals, x, y),
            Some(s) => {
                let xf = s_apply(s, x);
                let mut yf = vec![0.0; xf.len()];
                self.ops.pattern.mul(vals, &xf, &mut yf);
                y.copy_from_slice(&s_transpose(s, &yf, 1));
            }
        }
    }

    /// A applied to each coordinate of the points `x`.
    pub fn mul3(&self, which: Which, x: &[[f64; 3]]) -> Vec<[f64; 3]> {
        let mut out = vec![[0.0; 3]; x.len()];
        let mut o = vec![0.0; x.len()];
        for c in 0..3 {
            let xc: Vec<f64> = x.iter().map(|p| p[c]).collect();
            self.mul(which, &xc, &mut o);
            for (r, v) in out.iter_mut().zip(&o) {
                r[c] = *v;
            }
        }
        out
    }

    /// The diagonal of A over the coarse vertices: diag(SᵀA₁S)_a = Σ_ij S_ia A_ij S_ja.
    pub fn diag(&self, which: Which) -> Vec<f64> {
        let vals = self.values(which);
        let pat = &self.ops.pattern;
        match self.s {
            None => pat.diag(vals),
            Some(s) => {
                let mut d = vec![0.0; self.n];
                for i in 0..s.rows() {
                    for k in pat.row(i) {
                        let j = pat.cols[k] as usize;
                        for (a, wa) in s.row(i) {
                            if let Some((_, wb)) = s.row(j).find(|&(b, _)| b == a) {
                                d[a as usize] += wa * vals[k] * wb;
                            }
                        }
                    }
                }
                d
            }
        }
    }

    /// diag(A D⁻¹ B) over the coarse vertices when assembled directly (A, B symmetric on one
    /// pattern); through a refinement, the cheaper diag(A)·diag(B)/D.
    pub fn diag_product(&self, a: Which, b: Which) -> Vec<f64> {
        let (va, vb) = (self.values(a), self.values(b));
        let pat = &self.ops.pattern;
        match self.s {
            None => (0..self.n)
                .map(|i| pat.row(i).map(|k| va[k] * vb[k] / self.lumped[pat.cols[k] as usize]).sum())
                .collect(),
            Some(_) => {
                let (da, db) = (self.diag(a), self.diag(b));
                (0..self.n).map(|i| da[i] * db[i] / self.lumped[i]).collect()
            }
        }
    }
}
