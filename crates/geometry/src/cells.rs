//! Volume and quad meshes with per-element labels: [`TetMesh`], [`HexMesh`], [`QuadMesh`], and
//! [`CellMesh`], the mixed container the VTK and MEDIT readers return.

use crate::error::{GeometryError, Result};
use crate::validate::{check_finite, check_index_range};

macro_rules! labelled_mesh {
    ($(#[$doc:meta])* $name:ident, $n:literal, $kind:literal) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Default, PartialEq)]
        pub struct $name {
            /// Vertex positions, `#V×3`.
            pub positions: Vec<[f64; 3]>,
            /// Elements, `#E×N` vertex indices.
            pub cells: Vec<[u32; $n]>,
            /// One label per element (material / region id), `#E`.
            pub labels: Vec<i32>,
        }

        impl $name {
            /// A mesh with every element labelled 0.
            pub fn new(positions: Vec<[f64; 3]>, cells: Vec<[u32; $n]>) -> Self {
                let labels = vec![0; cells.len()];
                $name { positions, cells, labels }
            }

            /// Number of elements.
            pub fn len(&self) -> usize {
                self.cells.len()
            }

            /// True when there are no elements.
            pub fn is_empty(&self) -> bool {
                self.cells.is_empty()
            }

            /// Corner positions of element `e`.
            pub fn corners(&self, e: usize) -> [[f64; 3]; $n] {
                self.cells[e].map(|v| self.positions[v as usize])
            }

            /// Non-empty, finite coordinates, indices in range, one label per element.
            pub fn validate_structure(&self) -> Result<()> {
                if self.cells.is_empty() {
                    return Err(GeometryError::Empty($kind));
                }
                check_finite(&self.positions)?;
                check_index_range(&self.cells, self.positions.len(), $kind)?;
                if self.labels.len() != self.cells.len() {
                    return Err(GeometryError::SizeMismatch {
                        what: "element labels",
                        expected: self.cells.len(),
                        got: self.labels.len(),
                    });
                }
                Ok(())
            }
        }
    };
}

labelled_mesh!(
    /// A tetrahedral mesh. Vertex order: positive volume when (v1−v0, v2−v0, v3−v0) is
    /// right-handed (VTK_TETRA and MEDIT convention).
    TetMesh, 4, "tetrahedron"
);
labelled_mesh!(
    /// An 8-node hexahedral mesh in VTK_HEXAHEDRON order: bottom face 0-1-2-3
    /// counter-clockwise seen from the top, then top face 4-5-6-7 above 0-1-2-3.
    HexMesh, 8, "hexahedron"
);
labelled_mesh!(
    /// A quadrilateral surface mesh, corners in cyclic order.
    QuadMesh, 4, "quadrilateral"
);

impl TetMesh {
    /// Structure checks plus every tetrahedron of positive volume.
    pub fn validate(&self) -> Result<()> {
        self.validate_structure()?;
        for e in 0..self.len() {
            let v = crate::quality::tet_signed_volume(&self.corners(e));
            if !(v > 0.0) {
                return Err(GeometryError::Inverted { element: "tetrahedron", index: e, measure: v });
            }
        }
        Ok(())
    }
}

impl HexMesh {
    /// Structure checks plus a positive Jacobian at every corner and the centre.
    pub fn validate(&self) -> Result<()> {
        self.validate_structure()?;
        for e in 0..self.len() {
            let j = crate::quality::hex_min_jacobian(&self.corners(e));
            if !(j > 0.0) {
                return Err(GeometryError::Inverted { element: "hexahedron", index: e, measure: j });
            }
        }
        Ok(())
    }
}

/// A mixed mesh as stored in VTK / MEDIT files: shared positions and a labelled block per
/// element kind. Readers return it; [`CellMesh::tet_mesh`] and friends extract one kind.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CellMesh {
    /// Vertex positions, `#V×3`.
    pub positions: Vec<[f64; 3]>,
    /// Triangles and their labels.
    pub triangles: Vec<[u32; 3]>,
    /// Labels of `triangles`.
    pub triangle_labels: Vec<i32>,
    /// Quadrilaterals.
    pub quads: Vec<[u32; 4]>,
    /// Labels of `quads`.
    pub quad_labels: Vec<i32>,
    /// Tetrahedra.
    pub tets: Vec<[u32; 4]>,
    /// Labels of `tets`.
    pub tet_labels: Vec<i32>,
    /// Hexahedra (VTK order).
    pub hexes: Vec<[u32; 8]>,
    /// Labels of `hexes`.
    pub hex_labels: Vec<i32>,
}

impl CellMesh {
    /// Total number of elements of all kinds.
    pub fn num_cells(&self) -> usize {
        self.triangles.len() + self.quads.len() + self.tets.len() + self.hexes.len()
    }

    /// Empty check, finite coordinates, index ranges and label counts of every block.
    pub fn validate_structure(&self) -> Result<()> {
        if self.num_cells() == 0 {
            return Err(GeometryError::Empty("cell mesh"));
        }
        check_finite(&self.positions)?;
        let n = self.positions.len();
        check_index_range(&self.triangles, n, "triangle")?;
        check_index_range(&self.quads, n, "quadrilateral")?;
        check_index_range(&self.tets, n, "tetrahedron")?;
        check_index_range(&self.hexes, n, "hexahedron")?;
        for (what, a, b) in [
            ("triangle labels", self.triangles.len(), self.triangle_labels.len()),
            ("quadrilateral labels", self.quads.len(), self.quad_labels.len()),
            ("tetrahedron labels", self.tets.len(), self.tet_labels.len()),
            ("hexahedron labels", self.hexes.len(), self.hex_labels.len()),
        ] {
            if a != b {
                return Err(GeometryError::SizeMismatch { what, expected: a, got: b });
            }
        }
        Ok(())
    }

    /// The tetrahedra with all positions.
    pub fn tet_mesh(&self) -> TetMesh {
        TetMesh { positions: self.positions.clone(), cells: self.tets.clone(), labels: self.tet_labels.clone() }
    }

    /// The hexahedra with all positions.
    pub fn hex_mesh(&self) -> HexMesh {
        HexMesh { positions: self.positions.clone(), cells: self.hexes.clone(), labels: self.hex_labels.clone() }
    }

    /// The triangles with all positions.
    pub fn tri_mesh(&self) -> crate::TriMesh {
        crate::TriMesh::new(self.positions.clone(), self.triangles.clone())
    }
}

impl From<TetMesh> for CellMesh {
    fn from(m: TetMesh) -> Self {
        CellMesh { positions: m.positions, tets: m.cells, tet_labels: m.labels, ..Default::default() }
    }
}
impl From<HexMesh> for CellMesh {
    fn from(m: HexMesh) -> Self {
        CellMesh { positions: m.positions, hexes: m.cells, hex_labels: m.labels, ..Default::default() }
    }
}
impl From<QuadMesh> for CellMesh {
    fn from(m: QuadMesh) -> Self {
        CellMesh { positions: m.positions, quads: m.cells, quad_labels: m.labels, ..Default::default() }
    }
}
impl From<crate::TriMesh> for CellMesh {
    fn from(m: crate::TriMesh) -> Self {
        let n = m.triangles.len();
        CellMesh { positions: m.positions, triangles: m.triangles, triangle_labels: vec![0; n], ..Default::default() }
    }
}
