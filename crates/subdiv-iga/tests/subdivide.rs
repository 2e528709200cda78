//! Properties of Loop subdivision and regular-patch evaluation.

use geometry::generate::{icosphere, torus};
use subdiv_iga::box_spline::regular_basis;
use subdiv_iga::irregular::IrregularPatch;
use subdiv_iga::patch::{HalfEdges, point, regular_point};
use subdiv_iga::subdivide::{limit_weight, loop_alpha, subdivide};

/// Largest relative error of eigenvalues 2–16 (indices 1…15, times `scale`) against the unit
/// sphere's l(l+1), l = ⌊√j⌋.
fn sphere_error(values: &[f64], scale: f64) -> f64 {
    (1..16)
        .map(|j| {
            let l = (j as f64).sqrt().floor();
            (values[j] * scale - l * (l + 1.0)).abs() / (l * (l + 1.0))
        })
        .fold(0.0, f64::max)
}

#[test]
fn loop_weights_are_loops() {
    assert!((loop_alpha(6) - 1.0 / 16.0).abs() < 1e-15);
    assert!((loop_alpha(3) - 3.0 / 16.0).abs() < 1e-15);
    assert!((limit_weight(6) - 1.0 / 12.0).abs() < 1e-15);
    assert!((limit_weight(3) - 0.2).abs() < 1e-15);
    // The regular limit stencil is the box splines' corner value.
    let b = regular_basis(0.0, 0.0);
    assert!((b.value[1] - limit_weight(6)).abs() < 1e-15);
}

#[test]
fn one_step_counts_and_affine_rows() {
    let m = icosphere(2);
    let r = subdivide(&m).unwrap();
    let e = 3 * m.num_faces() / 2;
    assert_eq!(r.mesh.num_vertices(), m.num_vertices() + e);
    assert_eq!(r.mesh.num_faces(), 4 * m.num_faces());
    geometry::validate::validate_closed_surface(&r.mesh).unwrap();
    // Rows of S sum to one (affine invariance), weights positive.
    for i in 0..r.matrix.rows() {
        let s: f64 = r.matrix.row(i).map(|(_, w)| w).sum();
        assert!((s - 1.0).abs() < 1e-14);
        assert!(r.matrix.row(i).all(|(_, w)| w > 0.0));
    }
    // Euler characteristic kept, and every new vertex has valence 6.
    let t = geometry::Topology::new(&r.mesh).unwrap();
    assert_eq!(t.euler_characteristic(), 2);
    assert!((m.num_vertices()..r.mesh.num_vertices()).all(|v| t.vertex_vertices.row(v).len() == 6));
}

/// The limit surface of a regular patch is the same before and after a subdivision step: each
/// of the four children reproduces its quarter of the parent at twice the scale.
#[test]
fn regular_patches_are_invariant_under_subdivision() {
    let coarse = torus(2.0, 0.7, 10, 7);
    let fine = subdivide(&coarse).unwrap().mesh;
    let (hc, hf) = (HalfEdges::new(&coarse), HalfEdges::new(&fine));
    let mut worst = 0.0f64;
    for f in 0..coarse.num_faces() {
        let net = hc.regular_net(coarse.triangles[f]).unwrap();
        // Child 0 = (P0, m01, m20): parent (u, v) = child (u, v) / 2.
        // Child 1 = (m01, P1, m12): parent = (1/2, 0) + child-u/2 (P1 − P0) + child-v/2 (P2 − P0).
        let children: [(usize, [f64; 2], [[f64; 2]; 2]); 3] = [
            (0, [0.0, 0.0], [[0.5, 0.0], [0.0, 0.5]]),
            (1, [0.5, 0.0], [[0.5, 0.0], [0.0, 0.5]]),
            (2, [0.0, 0.5], [[0.5, 0.0], [0.0, 0.5]]),
        ];
        for (k, origin, axes) in children {
            let net_f = hf.regular_net(fine.triangles[4 * f + k]).unwrap();
            for (s, t) in [(0.1, 0.2), (0.5, 0.3), (0.0, 0.0), (0.7, 0.3)] {
                let pu = origin[0] + s * axes[0][0] + t * axes[1][0];
                let pv = origin[1] + s * axes[0][1] + t * axes[1][1];
                let p = regular_point(&coarse.positions, &net, pu, pv);
                let q = regular_point(&fine.positions, &net_f, s, t);
                for c in 0..3 {
                    worst = worst.max((p[0][c] - q[0][c]).abs());
                    // Chain rule: d/ds of the child = 1/2 d/du of the parent.
                    worst = worst.max((0.5 * p[1][c] - q[1][c]).abs());
                    worst = worst.max((0.5 * p[2][c] - q[2][c]).abs());
                }
            }
        }
    }
    assert!(worst < 1e-12, "limit surface moved by {worst}");
}

#[test]
fn open_and_nonmanifold_surfaces_are_refused() {
    let mut m = icosphere(1);
    m.triangles.pop();
    let err = subdivide(&m).unwrap_err().to_string();
    assert!(err.contains("open") || err.contains("boundary"), "{err}");
}

/// Irregular patches (one vertex of valence 5 on a once-refined icosahedron) are invariant under
/// subdivision too: the corner child at the extraordinary vertex is again irregular, the two
/// others regular, and all three reproduce the parent's surface and derivatives — so the
/// repeated-subdivision evaluator agrees with the regular one and with Loop's rules.
#[test]
fn irregular_patches_are_invariant_under_subdivision() {
    let coarse = icosphere(1);
    let topo = geometry::Topology::new(&coarse).unwrap();
    let fine = subdivide(&coarse).unwrap().mesh;
    let (hc, hf) = (HalfEdges::new(&coarse), HalfEdges::new(&fine));
    let n0 = coarse.num_vertices() as u32;
    let mid = |a: u32, b: u32| n0 + topo.edge_index(a, b).unwrap();
    let eval = |h: &HalfEdges, pos: &[[f64; 3]], tri: [u32; 3], u: f64, v: f64| -> [[f64; 3]; 3] {
        let net = h.net(tri).unwrap();
        let b = IrregularPatch::new(net.len() - 6).basis(u, v).unwrap();
        point(pos, &net, &b)
    };
    let (mut worst, mut patches) = (0.0f64, 0);
    for &[a, b, c] in &coarse.triangles {
        // Rotate so that the extraordinary vertex (if any) is P0.
        let rot = [[a, b, c], [b, c, a], [c, a, b]];
        let Some(&[p0, p1, p2]) = rot.iter().find(|t| topo.vertex_vertices.row(t[0] as usize).len() != 6) else {
            continue;
        };
        patches += 1;
        let (m01, m12, m20) = (mid(p0, p1), mid(p1, p2), mid(p2, p0));
        let children: [([u32; 3], [f64; 2]); 3] =
            [([p0, m01, m20], [0.0, 0.0]), ([m01, p1, m12], [0.5, 0.0]), ([m20, m12, p2], [0.0, 0.5])];
        for (child, origin) in children {
            for (s, t) in [(0.1, 0.2), (0.02, 0.01), (0.5, 0.3), (0.7, 0.3), (1e-4, 3e-4)] {
                let (pu, pv) = (origin[0] + 0.5 * s, origin[1] + 0.5 * t);
                let p = eval(&hc, &coarse.positions, [p0, p1, p2], pu, pv);
                let q = eval(&hf, &fine.positions, child, s, t);
                for k in 0..3 {
                    worst = worst.max((p[0][k] - q[0][k]).abs());
                    worst = worst.max((0.5 * p[1][k] - q[1][k]).abs());
                    worst = worst.max((0.5 * p[2][k] - q[2][k]).abs());
                }
            }
        }
    }
    assert_eq!(patches, 60, "every face of the refined icosahedron has one vertex of valence 5");
    assert!(worst < 1e-12, "limit surface moved by {worst}");
}

/// The limit surface's area from the mass matrix matches a fine polygonal approximation (five
/// Loop steps, vertices at their limit positions) to O(h²); the LBO kills constants; both are
/// symmetric.
#[test]
fn mass_and_stiffness_of_a_limit_surface() {
    use subdiv_iga::assemble::{AssemblyParams, assemble};
    let m = icosphere(1);
    let ops = assemble(&m, &AssemblyParams::default()).unwrap();
    let (c, k) = ops.dense();
    let n = ops.n;
    let total: f64 = c.iter().sum();
    assert!((total - ops.area).abs() < 1e-12 * total);
    // Reference: refine, then push every vertex to its limit position.
    let limit_area = |mut mesh: geometry::TriMesh, steps: usize| {
        for _ in 0..steps {
            mesh = subdivide(&mesh).unwrap().mesh;
        }
        let t = geometry::Topology::new(&mesh).unwrap();
        let pos = subdiv_iga::fit::limit_positions(&mesh, &t);
        geometry::TriMesh::new(pos, mesh.triangles).area()
    };
    let (a4, a5) = (limit_area(m.clone(), 4), limit_area(m.clone(), 5));
    assert!((a5 - ops.area).abs() < (a4 - ops.area).abs(), "{a4} {a5} vs {}", ops.area);
    assert!((a5 - ops.area).abs() < 2e-3 * ops.area, "{a5} vs {}", ops.area);
    let scale = k.iter().fold(0.0f64, |s, x| s.max(x.abs()));
    for i in 0..n {
        let row: f64 = (0..n).map(|j| k[i * n + j]).sum();
        assert!(row.abs() < 1e-12 * scale, "row {i} of M sums to {row}");
        for j in 0..n {
            assert!((k[i * n + j] - k[j * n + i]).abs() < 1e-12 * scale);
            assert!((c[i * n + j] - c[j * n + i]).abs() < 1e-14);
        }
    }
}

/// On a sphere-like limit surface the LBO spectrum is the sphere's, l(l+1)/R² with multiplicity
/// 2l + 1, R from the area (the limit surface of a control icosphere is a slightly shrunk sphere).
#[test]
fn lbo_eigenvalues_of_a_sphere() {
    use subdiv_iga::assemble::{AssemblyParams, assemble};
    let m = icosphere(2);
    let ops = assemble(&m, &AssemblyParams::default()).unwrap();
    let (c, k) = ops.dense();
    let (values, vectors) = subdiv_iga::dense_eigen::generalised_eigen(&c, &k, ops.n).unwrap();
    let r2 = ops.area / (4.0 * std::f64::consts::PI);
    assert!(values[0].abs() < 1e-9, "constant mode {}", values[0]);
    for (range, l) in [(1..4, 1.0), (4..9, 2.0), (9..16, 3.0)] {
        for j in range {
            let scaled = values[j] * r2;
            let want = l * (l + 1.0);
            // Measured: 2.000022, 6.000472, 11.9872 / 12.0143 on this 162-vertex control mesh.
            assert!((scaled - want).abs() < 3e-3 * want, "λ{j} · R² = {scaled}, sphere {want}");
        }
    }
    // C-orthonormal eigenvectors.
    let n = ops.n;
    let cdot =
        |a: &[f64], b: &[f64]| -> f64 { (0..n).map(|i| a[i] * (0..n).map(|j| c[i * n + j] * b[j]).sum::<f64>()).sum() };
    assert!((cdot(&vectors[1], &vectors[1]) - 1.0).abs() < 1e-10);
    assert!(cdot(&vectors[1], &vectors[2]).abs() < 1e-10);
}

/// Projecting the matrices of the refined mesh back (C₀ = Sᵀ C₁ S) gives the coarse mesh's own
/// matrices, up to quadrature: the same limit surface, φ⁰ = Sᵀφ¹. And an icosahedron, whose
/// every face has three extraordinary vertices, is refused by the direct assembly but
/// assembled this way, with the sphere's spectrum pattern.
#[test]
fn projected_assembly_matches_direct_assembly() {
    use subdiv_iga::assemble::{AssemblyParams, assemble, assemble_any};
    // The 16-point rule: the coarse patches' single rule and the refined quarters' four differ
    // by quadrature error only (1.4e-4 with 6 points, the thesis' rule).
    let p = AssemblyParams { quadrature_points: 16, ..Default::default() };
    let m = icosphere(1);
    let direct = assemble(&m, &p).unwrap();
    let fine = subdivide(&m).unwrap();
    let f = assemble(&fine.mesh, &p).unwrap();
    let n = m.num_vertices();
    let (c1, k1) = f.dense();
    let (c0, k0) = direct.dense();
    let s = &fine.matrix;
    let n1 = fine.mesh.num_vertices();
    let mut worst: f64 = 0.0;
    let scale = k0.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    for a in 0..n {
        for b in 0..n {
            // (Sᵀ X S)_ab = Σ_ij S_ia X_ij S_jb.
            let (mut cp, mut kp) = (0.0, 0.0);
            for i in 0..n1 {
                let sia: f64 = s.row(i).filter(|&(c, _)| c as usize == a).map(|(_, w)| w).sum();
                if sia == 0.0 {
                    continue;
                }
                for j in 0..n1 {
                    let sjb: f64 = s.row(j).filter(|&(c, _)| c as usize == b).map(|(_, w)| w).sum();
                    cp += sia * c1[i * n1 + j] * sjb;
                    kp += sia * k1[i * n1 + j] * sjb;
                }
            }
            worst = worst.max((cp - c0[a * n + b]).abs() / direct.area).max((kp - k0[a * n + b]).abs() / scale);
        }
    }
    // Measured: 7.1e-8.
    assert!(worst < 1e-6, "projected vs direct differ by {worst}");
    let ico = icosphere(0);
    assert!(matches!(assemble(&ico, &p), Err(subdiv_iga::SubdivError::TwoExtraordinary { .. })));
    let ops = assemble_any(&ico, &p).unwrap();
    let (c, k) = ops.dense();
    let (values, _) = subdiv_iga::dense_eigen::generalised_eigen(&c, &k, ops.n).unwrap();
    assert!(values[0].abs() < 1e-9);
    // Twelve unknowns: the l = 1 triplet is exact in shape (λ₁ = λ₂ = λ₃).
    assert!((values[1] - values[3]).abs() < 1e-9 * values[1]);
    let r2 = ops.area / (4.0 * std::f64::consts::PI);
    assert!((values[1] * r2 - 2.0).abs() < 0.05, "{}", values[1] * r2);
}

/// The SLO on a sphere of radius R: B = ∓G/R, so Φ = 1 gives R²·LBO (eigenvalues l(l+1) at any
/// radius) and Φ = K gives LBO/R² (l(l+1)/R⁴).
#[test]
fn slo_eigenvalues_of_a_sphere() {
    use subdiv_iga::assemble::{AssemblyParams, SloWeight, assemble};
    let m = icosphere(2);
    for weight in [SloWeight::One { epsilon_rel: 1e-3 }, SloWeight::Curvature] {
        let ops = assemble(&m, &AssemblyParams { slo: Some(weight), ..Default::default() }).unwrap();
        let (c, _) = ops.dense();
        let (values, _) = subdiv_iga::dense_eigen::generalised_eigen(&c, &ops.dense_slo(), ops.n).unwrap();
        let r2 = ops.area / (4.0 * std::f64::consts::PI);
        let factor = match weight {
            SloWeight::One { .. } => 1.0,
            SloWeight::Curvature => 1.0 / (r2 * r2),
        };
        assert!(values[0].abs() < 1e-8, "{weight:?}: {}", values[0]);
        for (range, l) in [(1..4, 1.0), (4..9, 2.0)] {
            for j in range {
                let want = factor * l * (l + 1.0);
                assert!((values[j] - want).abs() < 0.01 * want, "{weight:?}: λ{j} = {}, sphere {want}", values[j]);
            }
        }
    }
}

/// The cotangent baseline reproduces the peers' figure (PEERS.md, libigl: max relative error of
/// eigenvalues 2–16 on the unit level-2 icosphere 5.6e-2 with the lumped mass), and at the same
/// number of unknowns the isogeometric LBO on the limit surface is far more accurate (its
/// eigenvalues normalised by the limit surface's area, which the control mesh shrinks; the
/// fitted geometry of the subdivision issue removes that step).
#[test]
fn cotan_baseline_on_a_sphere() {
    use subdiv_iga::assemble::{AssemblyParams, assemble};
    let m = icosphere(2);
    let n = m.num_vertices();
    let cot = subdiv_iga::cotan::cotan_laplacian(&m).unwrap();
    let k = cot.pattern.dense(&cot.stiffness);
    let c = cot.pattern.dense(&cot.mass_values());
    let (cot, _) = subdiv_iga::dense_eigen::generalised_eigen(&c, &k, n).unwrap();
    let ops = assemble(&m, &AssemblyParams::default()).unwrap();
    let (ci, ki) = ops.dense();
    let (iga, _) = subdiv_iga::dense_eigen::generalised_eigen(&ci, &ki, n).unwrap();
    let r2_iga = ops.area / (4.0 * std::f64::consts::PI);
    let (e_cot, e_iga) = (sphere_error(&cot, 1.0), sphere_error(&iga, r2_iga));
    assert!((e_cot - 5.6e-2).abs() < 1e-3, "cotan error {e_cot}");
    assert!(e_iga < e_cot / 5.0, "IGA error {e_iga} vs cotan {e_cot}");
}

/// With the fitted geometry the limit surface passes through the unit sphere's vertices, and
/// its LBO spectrum needs no normalisation: at 162 unknowns the eigenvalues 2–16 are within
/// 0.35 % of l(l+1) (measured 3.21e-3, as the research prototype's 3.211e-3), 17 times better
/// than the cotangent Laplacian's 5.6e-2.
#[test]
fn fitted_sphere_spectrum() {
    use subdiv_iga::assemble::{AssemblyParams, assemble};
    let m = icosphere(2);
    let fitted = subdiv_iga::fit::fit_limit(&m).unwrap();
    let topo = geometry::Topology::new(&fitted).unwrap();
    let back = subdiv_iga::fit::limit_positions(&fitted, &topo);
    for (a, b) in back.iter().zip(&m.positions) {
        assert!((0..3).all(|k| (a[k] - b[k]).abs() < 1e-12));
    }
    let ops = assemble(&fitted, &AssemblyParams::default()).unwrap();
    let (c, k) = ops.dense();
    let (values, _) = subdiv_iga::dense_eigen::generalised_eigen(&c, &k, ops.n).unwrap();
    let worst = sphere_error(&values, 1.0);
    assert!(worst < 3.5e-3, "worst relative error {worst}");
    assert!((ops.area - 4.0 * std::f64::consts::PI).abs() < 2e-3 * 4.0 * std::f64::consts::PI, "area {}", ops.area);
}

/// The sparse solver finds the dense solver's 16 smallest eigenpairs of the fitted level-3
/// sphere (multiplets 1, 3, 5, 7) and certifies them by inertia (also with blocks of one
/// vector); the inertia count equals the dense count of eigenvalues below every shift.
#[test]
fn sparse_eigensolver_matches_dense_and_certifies() {
    use subdiv_iga::assemble::{AssemblyParams, assemble};
    use subdiv_iga::sparse_eigen::{EigenParams, smallest_eigenpairs};
    let fitted = subdiv_iga::fit::fit_limit(&icosphere(3)).unwrap();
    let ops = assemble(&fitted, &AssemblyParams::default()).unwrap();
    let (c, k) = ops.dense();
    let (dense, _) = subdiv_iga::dense_eigen::generalised_eigen(&c, &k, ops.n).unwrap();
    let p = EigenParams { modes: 16, ..Default::default() };
    let sparse = smallest_eigenpairs(&ops.pattern, &ops.mass, &ops.stiffness, &p).unwrap();
    assert!(sparse.certified, "{} below {}", sparse.below_shift, sparse.certificate_shift);
    for j in 0..16 {
        assert!(
            (sparse.values[j] - dense[j]).abs() < 1e-9 * (1.0 + dense[j]),
            "λ{j}: {} vs {}",
            sparse.values[j],
            dense[j]
        );
        assert!(sparse.backward_errors[j] < 1e-10);
    }
    // C-orthonormal vectors.
    let n = ops.n;
    let cdot =
        |a: &[f64], b: &[f64]| -> f64 { (0..n).map(|i| a[i] * (0..n).map(|j| c[i * n + j] * b[j]).sum::<f64>()).sum() };
    assert!((cdot(&sparse.vectors[5], &sparse.vectors[5]) - 1.0).abs() < 1e-9);
    assert!(cdot(&sparse.vectors[5], &sparse.vectors[6]).abs() < 1e-9);
    let single =
        smallest_eigenpairs(&ops.pattern, &ops.mass, &ops.stiffness, &EigenParams { modes: 4, block: 1, ..p }).unwrap();
    assert!(single.certified && (single.values[3] - dense[3]).abs() < 1e-9);
    for s in [-0.5, 1.0, 2.00005, 4.0, 6.0006, 13.0, 25.0, 100.0] {
        let below = subdiv_iga::sparse_eigen::eigenvalues_below(&ops.pattern, &ops.mass, &ops.stiffness, s).unwrap();
        assert_eq!(below, dense.iter().filter(|&&l| l < s).count(), "shift {s}");
    }
}

/// Where two patches meet (a regular and an irregular one, or two irregular ones along a spoke
/// of the extraordinary vertex) their evaluations agree: the same point and the same tangent
/// plane (the limit surface is C¹ away from extraordinary vertices).
#[test]
fn patches_agree_on_shared_edges() {
    use subdiv_iga::evaluate::Evaluator;
    let m = icosphere(2);
    let topo = geometry::Topology::new(&m).unwrap();
    let ev = Evaluator::new(&m).unwrap();
    let irregular = |f: u32| m.triangles[f as usize].iter().any(|&v| topo.vertex_vertices.row(v as usize).len() != 6);
    let (mut mixed, mut both) = (0, 0);
    for (e, &[a, b]) in topo.edges.iter().enumerate() {
        let faces = topo.edge_faces.row(e);
        let (f, g) = (faces[0], faces[1]);
        match (irregular(f), irregular(g)) {
            (true, true) => both += 1,
            (false, false) => continue,
            _ => mixed += 1,
        }
        for t in [0.1, 0.37, 0.5, 0.81] {
            let bary = |face: u32| {
                let tri = m.triangles[face as usize];
                tri.map(|v| {
                    if v == a {
                        1.0 - t
                    } else if v == b {
                        t
                    } else {
                        0.0
                    }
                })
            };
            let (p, q) = (ev.point(f as usize, bary(f)).unwrap(), ev.point(g as usize, bary(g)).unwrap());
            assert!((0..3).all(|k| (p.point[k] - q.point[k]).abs() < 1e-12), "edge {e} at {t}");
            let c = geometry::vec3::dot(p.normal, q.normal);
            assert!(c > 1.0 - 1e-12, "edge {e} at {t}: normals differ, cos {c}");
        }
    }
    assert!(mixed > 0 && both > 0);
}

/// Differential geometry of the fitted limit sphere: κ₁κ₂ = K, κ₁ ≥ κ₂, outward normals, and
/// the mean curvature converges to 1 under refinement of the control icosphere (mean |H − 1|
/// over the regular patches measured 0.066, 0.039, 0.024 at levels 3–5: first order, as an
/// interpolating fit of a non-uniform mesh gives; the largest errors stay near the
/// extraordinary vertices). Towards a vertex of valence 5, K tends to a finite limit: Loop's
/// α_n makes the radial eigenvalue 5/8 − nα_n equal to the square of the subdominant one, so
/// the curvature at an extraordinary vertex is bounded (not continuous there) — the evaluation
/// must show the approach, not blow up or vanish.
#[test]
fn curvatures_of_the_limit_sphere() {
    use subdiv_iga::evaluate::Evaluator;
    let mut means = Vec::new();
    for level in 3..=5 {
        let m = icosphere(level);
        let topo = geometry::Topology::new(&m).unwrap();
        let fitted = subdiv_iga::fit::fit_limit(&m).unwrap();
        let ev = Evaluator::new(&fitted).unwrap();
        let (mut sum, mut count) = (0.0, 0);
        for f in 0..m.num_faces() {
            if m.triangles[f].iter().any(|&v| topo.vertex_vertices.row(v as usize).len() != 6) {
                continue;
            }
            for w in [[1.0 / 3.0; 3], [0.6, 0.2, 0.2], [0.2, 0.6, 0.2], [0.2, 0.2, 0.6]] {
                let p = ev.point(f, w).unwrap();
                let r = geometry::vec3::norm(p.point);
                assert!(geometry::vec3::dot(p.normal, p.point) > 0.99 * r);
                assert!((p.principal[0] * p.principal[1] - p.gaussian_curvature).abs() < 1e-9);
                assert!(p.principal[0] >= p.principal[1]);
                assert!((p.principal[0] + p.principal[1] - 2.0 * p.mean_curvature).abs() < 1e-9);
                sum += (p.mean_curvature * r - 1.0).abs();
                count += 1;
            }
        }
        means.push(sum / count as f64);
        if level == 3 {
            // Along a ray into a valence-5 vertex, K settles: ever smaller changes.
            let (f, corner) = (0..m.num_faces())
                .find_map(|f| {
                    (0..3).find(|&c| topo.vertex_vertices.row(m.triangles[f][c] as usize).len() == 5).map(|c| (f, c))
                })
                .unwrap();
            let k_at = |d: f64| {
                let mut w = [0.5 * d; 3];
                w[corner] = 1.0 - d;
                ev.point(f, w).unwrap().gaussian_curvature
            };
            let ks: Vec<f64> = [1e-1, 1e-2, 1e-3, 1e-4, 1e-5].iter().map(|&d| k_at(d)).collect();
            let steps: Vec<f64> = ks.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
            assert!(steps.windows(2).all(|s| s[1] < s[0]) && ks.iter().all(|k| k.is_finite() && *k > 0.0), "{ks:?}");
        }
    }
    assert!(means.windows(2).all(|w| w[1] < 0.75 * w[0]) && means[2] < 0.03, "mean |H − 1|: {means:?}");
}

/// Gauss–Bonnet on limit surfaces: ∫K dA = 2πχ whatever the geometry — 4π on a sphere, 0 on a
/// torus (whose ∫|K| dA is not small), −4π on the genus-2 fixture — a check of the curvature
/// formulae and of the sub-patch quadrature together. And ∫1 dA is the mass matrix's area.
#[test]
fn gauss_bonnet_on_limit_surfaces() {
    use subdiv_iga::evaluate::Evaluator;
    let tau = 2.0 * std::f64::consts::PI;
    let sphere = icosphere(2);
    let ev = Evaluator::new(&sphere).unwrap();
    let k = ev.integrate(16, 12, |_, p| p.gaussian_curvature).unwrap();
    assert!((k - 2.0 * tau).abs() < 1e-5 * tau, "sphere ∫K = {k}");
    let area = ev.integrate(16, 12, |_, _| 1.0).unwrap();
    let ops = subdiv_iga::assemble::assemble(
        &sphere,
        &subdiv_iga::assemble::AssemblyParams { quadrature_points: 16, levels: 12, slo: None },
    )
    .unwrap();
    assert!((area - ops.area).abs() < 1e-12 * area);
    let torus = geometry::generate::torus(2.0, 0.7, 24, 12);
    let ev = Evaluator::new(&torus).unwrap();
    let k = ev.integrate(16, 12, |_, p| p.gaussian_curvature).unwrap();
    let abs = ev.integrate(16, 12, |_, p| p.gaussian_curvature.abs()).unwrap();
    assert!(abs > 2.0 * tau && k.abs() < 1e-9 * abs, "torus ∫K = {k}, ∫|K| = {abs}");
    let Some(dir) = fixtures() else { return };
    let eight = geometry::io::read_mesh(&dir.join("meshes/higher_genus/eight.off")).unwrap();
    let refined = subdivide(&eight).unwrap().mesh;
    let k = Evaluator::new(&refined).unwrap().integrate(16, 12, |_, p| p.gaussian_curvature).unwrap();
    assert!((k + 2.0 * tau).abs() < 1e-4 * tau, "genus-2 ∫K = {k}");
}

/// The shared fixtures, or `None` (printed as skipped) when absent outside CI.
fn fixtures() -> Option<std::path::PathBuf> {
    let dir = std::env::var_os("CVTMESH_FIXTURES")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/fixtures"));
    if dir.is_dir() {
        Some(dir)
    } else if std::env::var("CI").as_deref() == Ok("true") {
        panic!("fixtures not found at {} (CI=true)", dir.display());
    } else {
        println!("skipped: fixtures not found");
        None
    }
}

/// At random dyadic parameters of every face (k = 3 levels deep) the evaluated limit point is
/// the limit position of the vertex three Loop steps put there, and the basis sums to one —
/// on every patch type the meshes hold (the genus-2 fixture refined once has valences 4–9;
/// without fixtures, a refined icosahedron's 5 and 6).
#[test]
fn basis_reproduces_limit_positions_at_random_parameters() {
    use rand::{Rng, SeedableRng};
    use subdiv_iga::evaluate::Evaluator;
    let base = match fixtures() {
        Some(dir) => geometry::io::read_mesh(&dir.join("meshes/higher_genus/eight.off")).unwrap(),
        None => icosphere(0),
    };
    let mesh = subdivide(&base).unwrap().mesh;
    let topo = geometry::Topology::new(&mesh).unwrap();
    let valences: std::collections::BTreeSet<usize> =
        (0..mesh.num_vertices()).map(|v| topo.vertex_vertices.row(v).len()).collect();
    assert!(valences.len() >= 2, "{valences:?}");
    let mut levels = vec![mesh.clone()];
    for _ in 0..3 {
        let next = subdivide(levels.last().unwrap()).unwrap().mesh;
        levels.push(next);
    }
    let finest = levels.last().unwrap();
    let limit = subdiv_iga::fit::limit_positions(finest, &geometry::Topology::new(finest).unwrap());
    let ev = Evaluator::new(&mesh).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let mut checked = 0;
    for f in 0..mesh.num_faces() {
        // A random lattice point (i, j) of the face at spacing 1/8, as barycentrics.
        let (i, j) = loop {
            let (i, j) = (rng.random_range(0..=8u32), rng.random_range(0..=8u32));
            if i + j <= 8 {
                break (i, j);
            }
        };
        let w = [(8 - i - j) as f64 / 8.0, i as f64 / 8.0, j as f64 / 8.0];
        // Follow the point down three levels to the corner it becomes (children of face g are
        // 4g … 4g+3: the three corners, then the middle one).
        let (mut g, mut b) = (f, w);
        for _ in 0..3 {
            let (child, nb) = if b[0] >= 0.5 {
                (0, [2.0 * b[0] - 1.0, 2.0 * b[1], 2.0 * b[2]])
            } else if b[1] >= 0.5 {
                (1, [2.0 * b[0], 2.0 * b[1] - 1.0, 2.0 * b[2]])
            } else if b[2] >= 0.5 {
                (2, [2.0 * b[0], 2.0 * b[1], 2.0 * b[2] - 1.0])
            } else {
                (3, [1.0 - 2.0 * b[2], 1.0 - 2.0 * b[0], 1.0 - 2.0 * b[1]])
            };
            g = 4 * g + child;
            b = nb;
        }
        let corner = (0..3).find(|&c| (b[c] - 1.0).abs() < 1e-12).unwrap();
        let v = finest.triangles[g][corner] as usize;
        let Some((net, basis)) = ev.basis(f, w) else { continue }; // the extraordinary vertex itself
        assert!((basis.value.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        let p = subdiv_iga::patch::point(&mesh.positions, net, &basis)[0];
        assert!((0..3).all(|k| (p[k] - limit[v][k]).abs() < 1e-10), "face {f} at {w:?}: {p:?} vs {:?}", limit[v]);
        checked += 1;
    }
    assert!(checked > mesh.num_faces() * 9 / 10);
}
