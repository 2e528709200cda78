//! The volumetric T-mesh: valid, strongly balanced, its hanging nodes where the subdivision
//! put them and marked, closer to the surface than the mesh it refines, and the same on any
//! thread count.

use std::collections::HashMap;

use geometry::generate::icosphere;
use hexmesh::{HexError, HexOutput, HexParams, OptimiseParams, Resolution, TMesh, TMeshParams, hex_mesh};

fn params(cells: usize, tmesh: TMeshParams) -> HexParams {
    HexParams {
        resolution: Resolution::Cells(cells),
        tmesh: Some(tmesh),
        mesher: hexmesh::Mesher::Polycube,
        ..Default::default()
    }
}

fn sphere_tmesh(p: &HexParams) -> HexOutput {
    let (_, out) = hex_mesh(&icosphere(4), &Default::default(), p).expect("hex mesh");
    out
}

/// Per node, the levels of the leaves it is a corner of: never more than one apart.
fn assert_balanced(t: &TMesh) {
    let mut range = vec![(u8::MAX, 0u8); t.mesh.positions.len()];
    for (h, &l) in t.mesh.cells.iter().zip(&t.level) {
        for &v in h {
            let r = &mut range[v as usize];
            *r = (r.0.min(l), r.1.max(l));
        }
    }
    assert!(range.iter().all(|&(lo, hi)| hi <= lo + 1), "leaves at one node two levels apart");
}

/// The volume of a trilinear hex (VTK order): its Jacobian's determinant, of degree two per
/// variable, integrated exactly by 2×2×2 Gauss points.
fn trilinear_volume(x: &[[f64; 3]; 8]) -> f64 {
    const O: [[f64; 3]; 8] = [
        [0., 0., 0.],
        [1., 0., 0.],
        [1., 1., 0.],
        [0., 1., 0.],
        [0., 0., 1.],
        [1., 0., 1.],
        [1., 1., 1.],
        [0., 1., 1.],
    ];
    let g = [0.5 - 0.5 / 3f64.sqrt(), 0.5 + 0.5 / 3f64.sqrt()];
    let mut v = 0.0;
    for &a in &g {
        for &b in &g {
            for &c in &g {
                let p = [a, b, c];
                let mut j = [[0.0; 3]; 3];
                for (i, o) in O.iter().enumerate() {
                    for d in 0..3 {
                        // ∂/∂p_d of the corner's weight Π (o ? p : 1 − p).
                        let w: f64 = (0..3)
                            .map(|k| {
                                let s = if o[k] == 1.0 { 1.0 } else { -1.0 };
                                if k == d {
                                    s
                                } else if o[k] == 1.0 {
                                    p[k]
                                } else {
                                    1.0 - p[k]
                                }
                            })
                            .product();
                        for q in 0..3 {
                            j[d][q] += w * x[i][q];
                        }
                    }
                }
                v += geometry::vec3::det3(j[0], j[1], j[2]) / 8.0;
            }
        }
    }
    v
}

#[test]
fn a_sphere_tmesh_is_valid_balanced_and_closer_to_the_surface() {
    let out = sphere_tmesh(&params(6, TMeshParams { tolerance: 0.0005, max_levels: 3, ..Default::default() }));
    let t = out.tmesh.as_ref().expect("asked for");
    let s = &t.stats;
    assert_eq!(s.quality.inverted, 0);
    assert!(s.quality.scaled_jacobian.min > 0.3, "{}", s.quality.scaled_jacobian.min);
    assert_eq!(s.per_level.iter().sum::<usize>(), t.mesh.len());
    assert!(s.per_level[1] > 0 && s.per_level[2] > 0, "{:?}", s.per_level);
    assert_eq!(t.hanging.iter().filter(|&&h| h).count(), s.hanging_nodes);
    assert!(s.hanging_nodes > 0);
    assert_balanced(t);
    // Subdividing brings the boundary to the sphere.
    assert!(s.max_distance_after < 0.5 * s.max_distance_before, "{} → {}", s.max_distance_before, s.max_distance_after);
    assert!(s.hausdorff.relative < out.hausdorff.relative, "{} vs {}", s.hausdorff.relative, out.hausdorff.relative);
    // Every boundary node on the sphere (radius 1) unless held back.
    let off = t.boundary.iter().flatten().map(|&v| (geometry::vec3::norm(t.mesh.positions[v as usize]) - 1.0).abs());
    let far = off.filter(|&d| d > 0.01).count();
    assert!(far <= s.off_surface, "{far} boundary nodes off the sphere, {} said", s.off_surface);
    assert_eq!(s.hanging_off, 0);
    // The leaves fill the base mesh's volume (no overlaps, no gaps) up to the boundary's move
    // onto the sphere.
    let volume = |m: &geometry::HexMesh| -> f64 { (0..m.len()).map(|e| trilinear_volume(&m.corners(e))).sum() };
    let (v_t, v_b) = (volume(&t.mesh), volume(&out.mesh));
    let ball = 4.0 / 3.0 * std::f64::consts::PI;
    assert!((v_t - ball).abs() < (v_b - ball).abs() + 1e-3 * ball, "T-mesh {v_t}, base {v_b}, ball {ball}");
}

#[test]
fn hanging_nodes_sit_on_their_coarse_edges_and_faces_and_are_counted() {
    // An interior leaf's hanging nodes are exactly its edges' midpoints and its faces'
    // centres: as subdivided, and after the optimisation (which moves the coarse corners).
    let none =
        OptimiseParams { untangle_passes: 0, passes: 0, tail_passes: 0, coverage_passes: 0, ..Default::default() };
    let tp = TMeshParams { tolerance: 0.0005, max_levels: 2, ..Default::default() };
    for p in [HexParams { optimise: none, ..params(6, tp) }, params(6, tp)] {
        let out = sphere_tmesh(&p);
        let t = out.tmesh.as_ref().expect("asked for");
        assert_eq!(t.stats.hanging_off, 0);
        check_hanging(t);
    }
}

fn check_hanging(t: &TMesh) {
    let q = 1e-9;
    let cell = |x: [f64; 3]| x.map(|c| (c / q).round() as i64);
    let mut at: HashMap<[i64; 3], u32> = HashMap::new();
    for (v, &x) in t.mesh.positions.iter().enumerate() {
        at.insert(cell(x), v as u32);
    }
    let on_boundary: Vec<bool> = {
        let mut b = vec![false; t.mesh.positions.len()];
        t.boundary.iter().flatten().for_each(|&v| b[v as usize] = true);
        b
    };
    const EDGES: [[usize; 2]; 12] =
        [[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4], [0, 4], [1, 5], [2, 6], [3, 7]];
    const FACES: [[usize; 4]; 6] = [[0, 1, 2, 3], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]];
    let mut checked = 0;
    for (e, h) in t.mesh.cells.iter().enumerate() {
        if h.iter().any(|&v| on_boundary[v as usize]) {
            continue;
        }
        let x = h.map(|v| t.mesh.positions[v as usize]);
        let mean = |ids: &[usize]| -> [f64; 3] {
            [0, 1, 2].map(|k| ids.iter().map(|&i| x[i][k]).sum::<f64>() / ids.len() as f64)
        };
        let found: Vec<u32> = EDGES
            .iter()
            .map(|e| mean(e))
            .chain(FACES.iter().map(|f| mean(f)))
            .filter_map(|m| {
                // The node within 1e-9 of m, whichever rounding cell it fell in.
                let c = cell(m);
                (0..27).find_map(|d| {
                    let k = [c[0] + d % 3 - 1, c[1] + (d / 3) % 3 - 1, c[2] + d / 9 - 1];
                    at.get(&k)
                        .copied()
                        .filter(|&v| geometry::vec3::norm(geometry::vec3::sub(t.mesh.positions[v as usize], m)) < q)
                })
            })
            .collect();
        assert_eq!(found.len(), t.hanging_per_hex[e] as usize, "leaf {e}");
        assert!(found.iter().all(|&v| t.hanging[v as usize]));
        checked += usize::from(!found.is_empty());
    }
    assert!(checked > 0, "some interior leaf has hanging nodes");
    assert_balanced(t);
}

#[test]
fn the_same_tmesh_on_one_and_two_threads() {
    let p = params(5, TMeshParams { tolerance: 0.001, max_levels: 2, ..Default::default() });
    let run = |threads| {
        rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| {
            let out = sphere_tmesh(&p);
            let t = out.tmesh.expect("asked for");
            (t.mesh.positions, t.mesh.cells, t.level, t.hanging)
        })
    };
    assert!(run(1) == run(2));
}

#[test]
fn bad_tmesh_parameters_are_refused() {
    let sphere = icosphere(3);
    for (tp, name) in [
        (TMeshParams { tolerance: 0.0, ..Default::default() }, "tolerance"),
        (TMeshParams { tolerance: f64::NAN, ..Default::default() }, "tolerance"),
        (TMeshParams { max_levels: 0, ..Default::default() }, "T-mesh levels"),
        (TMeshParams { max_levels: 7, ..Default::default() }, "T-mesh levels"),
        (TMeshParams { tolerance: 1e-9, max_hexes: 1000, ..Default::default() }, "tolerance"),
    ] {
        match hex_mesh(&sphere, &Default::default(), &params(4, tp)) {
            Err(HexError::InvalidParameter { name: n, .. }) => assert_eq!(n, name),
            other => panic!("{tp:?}: {:?}", other.map(|_| ())),
        }
    }
}

#[test]
fn the_torus_primitive_has_a_tmesh_too() {
    let torus = geometry::generate::torus(2.0, 0.6, 64, 32);
    let p = HexParams {
        resolution: Resolution::Hexes(2000),
        tmesh: Some(TMeshParams { tolerance: 0.001, max_levels: 2, ..Default::default() }),
        ..Default::default()
    };
    let out = hexmesh::torus_hex_mesh(&torus, &p).expect("torus");
    let t = out.tmesh.as_ref().expect("asked for");
    assert_eq!(t.stats.quality.inverted, 0);
    assert!(t.stats.per_level[1] > 0);
    assert!(t.stats.max_distance_after < t.stats.max_distance_before);
    assert_balanced(t);
}
