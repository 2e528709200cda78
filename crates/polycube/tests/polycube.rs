//! Properties of the polycube construction: validity, structure and a bijective map.

use geometry::generate::{icosphere, voxel_surface};
use geometry::{Grid3, TriMesh};
use mesh_seg::{Method, NormalSegParams};
use polycube::{PolycubeParams, polycube_segmentation};

/// An L-shaped solid of voxels: 8 × 8 × 3 with a 4 × 4 × 3 corner removed — an exact polycube
/// with two L-shaped (non-convex) charts.
fn l_shape() -> TriMesh {
    let mut solid = Grid3::filled([8, 8, 3], true);
    for z in 0..3 {
        for y in 4..8 {
            for x in 4..8 {
                solid.data[x + 8 * (y + 8 * z)] = false;
            }
        }
    }
    voxel_surface(&solid)
}

fn params(method: Method, lambda: f64) -> PolycubeParams {
    PolycubeParams { segmentation: NormalSegParams { method, lambda, ..Default::default() }, ..Default::default() }
}

#[test]
fn a_sphere_maps_bijectively_onto_a_cube() {
    let out = polycube_segmentation(&icosphere(3), &PolycubeParams::default()).unwrap();
    assert!(out.valid, "{:?} {:?}", out.violations, out.structure_problem);
    let st = out.structure.as_ref().unwrap();
    let m = out.mapping.as_ref().unwrap();
    assert_eq!((out.charts, out.corners.len(), st.edges.len()), (6, 8, 12));
    assert_eq!((m.flipped, m.degenerate), (0, 0));
    assert!(st.min_edge_length >= st.delta * (1.0 - 1e-9));
    assert!(m.angle.min >= 1.0 && m.angle.mean.is_finite() && m.area.mean > 0.0);
    // Every chart polygon is a quadrilateral.
    let (_, polys) = st.polygons();
    assert!(polys.iter().all(|p| p.len() == 4), "{polys:?}");
}

#[test]
fn an_l_shaped_solid_is_its_own_polycube() {
    let mesh = l_shape();
    for method in [Method::Cvt, Method::Hbecvt] {
        let out = polycube_segmentation(&mesh, &params(method, 0.001)).unwrap();
        assert!(out.valid, "{method:?}: {:?} {:?}", out.violations, out.structure_problem);
        // Eight faces: top and bottom L's, six sides; twelve corners... of which the reflex
        // edge adds two: 8 charts, 12 corners, 18 edges (V − E + F = 2).
        let st = out.structure.as_ref().unwrap();
        assert_eq!((out.charts, out.corners.len(), st.edges.len()), (8, 12, 18), "{method:?}");
        let m = out.mapping.as_ref().unwrap();
        assert_eq!((m.flipped, m.degenerate), (0, 0), "{method:?}: Tutte flipped {}", m.tutte_flipped);
        // The polycube is the solid itself: its polygons' total area is the surface's.
        let (pos, polys) = st.polygons();
        let area: f64 = polys
            .iter()
            .map(|p| {
                let mut n = [0.0f64; 3];
                for i in 0..p.len() {
                    let (a, b) = (pos[p[i] as usize], pos[p[(i + 1) % p.len()] as usize]);
                    let c = geometry::vec3::cross(a, b);
                    n = [n[0] + c[0], n[1] + c[1], n[2] + c[2]];
                }
                0.5 * geometry::vec3::norm(n)
            })
            .sum();
        assert!((area - mesh.area()).abs() < 1e-9 * mesh.area(), "{method:?}: {area} vs {}", mesh.area());
    }
}

#[test]
fn the_map_keeps_the_boundary_on_the_polycube_edges_and_repeats() {
    let mesh = icosphere(3);
    let a = polycube_segmentation(&mesh, &PolycubeParams::default()).unwrap();
    let b = polycube_segmentation(&mesh, &PolycubeParams::default()).unwrap();
    let (ma, mb) = (a.mapping.unwrap(), b.mapping.unwrap());
    assert_eq!(ma.positions, mb.positions);
    // Every vertex lies on the plane of each chart it belongs to.
    let st = a.structure.unwrap();
    for (f, tri) in mesh.triangles.iter().enumerate() {
        let c = a.chart_of_face[f] as usize;
        let axis = (a.chart_directions[c] / 2) as usize;
        for &v in tri {
            assert!((ma.positions[v as usize][axis] - st.heights[c]).abs() < 1e-12, "vertex {v} off chart {c}'s plane");
        }
    }
}

#[test]
fn higher_genus_and_open_surfaces_are_refused() {
    let torus = geometry::generate::torus(2.0, 0.6, 32, 16);
    let e = polycube_segmentation(&torus, &PolycubeParams::default()).unwrap_err().to_string();
    assert!(e.contains("genus 1"), "{e}");
    let mut open = icosphere(2);
    open.triangles.pop();
    assert!(polycube_segmentation(&open, &PolycubeParams::default()).is_err());
}

/// The inverse map undoes the forward map: points spread over every triangle, mapped to the
/// polycube and located back, land where they started; the cube's corners come back as the
/// corner vertices; points off the polycube are not located.
#[test]
fn the_inverse_map_undoes_the_map() {
    for mesh in [icosphere(3), l_shape()] {
        let out = polycube_segmentation(&mesh, &params(Method::Hbecvt, 0.001)).unwrap();
        assert!(out.valid);
        let inv = out.inverse_map(&mesh).unwrap();
        let diag = mesh.bounding_box().diagonal();
        let (queries, misses, worst) = inv.round_trip(7);
        assert_eq!((queries, misses), (7 * mesh.num_faces(), 0));
        assert!(worst < 1e-9 * diag, "round trip off by {worst}");
        let st = out.structure.as_ref().unwrap();
        for (&v, &p) in &st.corner_position {
            let sp = inv.locate(p).unwrap();
            let d: f64 = (0..3).map(|k| (sp.position[k] - mesh.positions[v as usize][k]).powi(2)).sum::<f64>().sqrt();
            assert!(d < 1e-9 * diag, "corner {v} comes back {d} away");
            assert!(
                sp.barycentric.iter().all(|&b| b >= 0.0) && (sp.barycentric.iter().sum::<f64>() - 1.0).abs() < 1e-12
            );
        }
        // The centre of the sphere's cube and a point beyond the largest height are not on it.
        if out.charts == 6 {
            let c = st.corner_position.values().fold([0.0; 3], |a, p| [a[0] + p[0], a[1] + p[1], a[2] + p[2]]);
            assert!(inv.locate(c.map(|x| x / 8.0)).is_none());
        }
        let top = st.heights.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        assert!(inv.locate([top + 1.0, top + 1.0, top + 1.0]).is_none());
    }
}

#[test]
fn the_polycube_of_a_deformed_copy_maps_back_onto_the_input() {
    let mesh = icosphere(3);
    let deform = polycube::deform::DeformParams { smoothing: 5, ..polycube::deform::DeformParams::polycube() };
    let p = PolycubeParams { deform, ..Default::default() };
    let out = polycube_segmentation(&mesh, &p).unwrap();
    assert!(out.valid, "{:?} {:?}", out.violations, out.structure_problem);
    assert_eq!((out.charts, out.corners.len()), (6, 8));
    // The copy is not the sphere (its normals were turned toward the axes) ...
    let moved = polycube::deform::deform(&mesh, &p.deform).unwrap();
    let off = moved.iter().map(|x| (x.iter().map(|v| v * v).sum::<f64>().sqrt() - 1.0).abs()).fold(0.0, f64::max);
    assert!(off > 0.05, "{off}");
    // ... but the inverse map of the input puts the polycube's corners on the input.
    let inv = out.inverse_map(&mesh).unwrap();
    for &c in out.structure.as_ref().unwrap().corner_position.values() {
        let back = inv.locate(c).unwrap();
        let r = back.position.iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!((r - 1.0).abs() < 1e-9, "{r}");
    }
}
