//! Descriptive summaries of meshes, images and volumes: what `cvtmesh mesh-info` and
//! `cvtmesh image-info` report, available to library users as plain structs.

use serde::Serialize;

use crate::error::Result;
use crate::io::{Raster, Volume};
use crate::quality::{HexQuality, Summary, TetQuality, hex_mesh_quality, tet_mesh_quality};
use crate::validate::{degenerate_faces, duplicate_faces};
use crate::{Aabb, CellMesh, Topology, TriMesh};

/// Counts and topology of a triangle surface, reported truthfully for hard inputs.
#[derive(Debug, Clone, Serialize)]
pub struct SurfaceInfo {
    /// Number of vertices (including unreferenced ones).
    pub vertices: usize,
    /// Number of triangles.
    pub faces: usize,
    /// Number of unique edges.
    pub edges: usize,
    /// Vertex-connected components.
    pub components: usize,
    /// Boundary loops.
    pub boundary_loops: usize,
    /// Boundary edges.
    pub boundary_edges: usize,
    /// χ = V − E + F over referenced vertices.
    pub euler: i64,
    /// Total genus; `null` when non-manifold or non-orientable.
    pub genus: Option<i64>,
    /// No non-manifold edge or vertex.
    pub manifold: bool,
    /// Consistently oriented as given.
    pub oriented: bool,
    /// A consistent orientation exists.
    pub orientable: bool,
    /// No boundary.
    pub closed: bool,
    /// Edges with more than two faces.
    pub nonmanifold_edges: usize,
    /// Bow-tie vertices.
    pub nonmanifold_vertices: usize,
    /// Manifold edges traversed the same way by both faces.
    pub inconsistent_edges: usize,
    /// Triangles with a repeated vertex or zero area.
    pub degenerate_faces: usize,
    /// Pairs of triangles on the same three vertices.
    pub duplicate_faces: usize,
    /// Vertices no face references.
    pub unreferenced_vertices: usize,
    /// Total area.
    pub area: f64,
    /// Enclosed volume (signed); `null` unless closed and oriented.
    pub volume: Option<f64>,
    /// Mean edge length.
    pub mean_edge_length: f64,
    /// Bounding box.
    pub bbox: Aabb,
    /// Triangle aspect ratio over [1, 10].
    pub aspect_ratio: Summary,
}

/// Summarises a surface: counts, topology, geometry. Errors only on an unindexable mesh.
pub fn surface_info(mesh: &TriMesh) -> Result<SurfaceInfo> {
    let topo = Topology::new(mesh)?;
    let closed = topo.is_closed();
    let oriented = topo.is_oriented();
    let aspect: Vec<f64> =
        (0..mesh.num_faces()).map(|f| crate::quality::triangle_aspect_ratio(&mesh.corners(f))).collect();
    Ok(SurfaceInfo {
        vertices: mesh.num_vertices(),
        faces: mesh.num_faces(),
        edges: topo.num_edges(),
        components: topo.num_components,
        boundary_loops: topo.boundary_loops.len(),
        boundary_edges: topo.boundary_edges().count(),
        euler: topo.euler_characteristic(),
        genus: topo.genus(),
        manifold: topo.is_manifold(),
        oriented,
        orientable: topo.orientable,
        closed,
        nonmanifold_edges: topo.nonmanifold_edges.len(),
        nonmanifold_vertices: topo.nonmanifold_vertices.len(),
        inconsistent_edges: topo.inconsistent_edges.len(),
        degenerate_faces: degenerate_faces(mesh).len(),
        duplicate_faces: duplicate_faces(mesh).len(),
        unreferenced_vertices: mesh.num_vertices() - topo.referenced_vertices,
        area: mesh.area(),
        volume: (closed && oriented).then(|| mesh.signed_volume()),
        mean_edge_length: mesh.mean_edge_length(),
        bbox: mesh.bounding_box(),
        aspect_ratio: Summary::of(&aspect, 1.0, 10.0, 18),
    })
}

/// Counts and quality of a mixed volume mesh.
#[derive(Debug, Clone, Serialize)]
pub struct CellMeshInfo {
    /// Number of vertices.
    pub vertices: usize,
    /// Triangles.
    pub triangles: usize,
    /// Quadrilaterals.
    pub quads: usize,
    /// Tetrahedra.
    pub tets: usize,
    /// Hexahedra.
    pub hexes: usize,
    /// Distinct labels over all elements, sorted.
    pub labels: Vec<i32>,
    /// Bounding box.
    pub bbox: Aabb,
    /// Tet quality, when there are tetrahedra.
    pub tet_quality: Option<TetQuality>,
    /// Hex quality, when there are hexahedra.
    pub hex_quality: Option<HexQuality>,
}

/// Summarises a volume mesh.
pub fn cell_mesh_info(mesh: &CellMesh) -> CellMeshInfo {
    let mut labels: Vec<i32> = [&mesh.triangle_labels, &mesh.quad_labels, &mesh.tet_labels, &mesh.hex_labels]
        .into_iter()
        .flatten()
        .copied()
        .collect();
    labels.sort_unstable();
    labels.dedup();
    CellMeshInfo {
        vertices: mesh.positions.len(),
        triangles: mesh.triangles.len(),
        quads: mesh.quads.len(),
        tets: mesh.tets.len(),
        hexes: mesh.hexes.len(),
        labels,
        bbox: Aabb::of_points(&mesh.positions),
        tet_quality: (!mesh.tets.is_empty()).then(|| tet_mesh_quality(&mesh.tet_mesh())),
        hex_quality: (!mesh.hexes.is_empty()).then(|| hex_mesh_quality(&mesh.hex_mesh())),
    }
}

/// Size and value range of an image or volume.
#[derive(Debug, Clone, Serialize)]
pub struct ImageInfo {
    /// `[w, h]` for images, `[nx, ny, nz]` for volumes.
    pub dims: Vec<usize>,
    /// Physical pixel/voxel size per axis.
    pub spacing: Vec<f64>,
    /// Physical position of the first pixel/voxel.
    pub origin: Vec<f64>,
    /// Channels (1 grey, 3 colour).
    pub channels: usize,
    /// Storage type ("u8", "u16", "f32", …).
    pub scalar: String,
    /// Minimum over all channels.
    pub min: f64,
    /// Maximum over all channels.
    pub max: f64,
    /// Mean over all channels.
    pub mean: f64,
    /// Number of distinct values when there are at most 256 (label images), else `null`.
    pub distinct_values: Option<usize>,
}

fn value_stats<'a>(values: impl Iterator<Item = &'a f64>) -> (f64, f64, f64, Option<usize>) {
    let (mut min, mut max, mut sum, mut n) = (f64::INFINITY, f64::NEG_INFINITY, 0.0, 0usize);
    let mut distinct: Vec<u64> = Vec::new();
    let mut many = false;
    for &v in values {
        min = min.min(v);
        max = max.max(v);
        sum += v;
        n += 1;
        if !many {
            let bits = v.to_bits();
            if let Err(i) = distinct.binary_search(&bits) {
                distinct.insert(i, bits);
                many = distinct.len() > 256;
            }
        }
    }
    (min, max, if n > 0 { sum / n as f64 } else { f64::NAN }, (!many).then_some(distinct.len()))
}

/// Summarises a raster image.
pub fn raster_info(img: &Raster) -> ImageInfo {
    let first = &img.channels[0];
    let (min, max, mean, distinct) = value_stats(img.channels.iter().flat_map(|c| c.data.iter()));
    ImageInfo {
        dims: first.dims.to_vec(),
        spacing: first.spacing.to_vec(),
        origin: first.origin.to_vec(),
        channels: img.channels.len(),
        scalar: if img.bit_depth == 32 { "f32".into() } else { format!("u{}", img.bit_depth) },
        min,
        max,
        mean,
        distinct_values: distinct,
    }
}

/// Summarises a volume.
pub fn volume_info(v: &Volume) -> ImageInfo {
    let (min, max, mean, distinct) = value_stats(v.grid.data.iter());
    ImageInfo {
        dims: v.grid.dims.to_vec(),
        spacing: v.grid.spacing.to_vec(),
        origin: v.grid.origin.to_vec(),
        channels: 1,
        scalar: serde_json_name(v.scalar),
        min,
        max,
        mean,
        distinct_values: distinct,
    }
}

fn serde_json_name(s: crate::io::ScalarType) -> String {
    format!("{s:?}").to_lowercase()
}
