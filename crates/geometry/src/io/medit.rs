//! MEDIT ASCII meshes (`.mesh`, as written by CGAL, MMG, Gmsh, TetGen).
//!
//! Reads `MeshVersionFormatted` 1–4, `Dimension` 2 (z = 0) or 3, `Vertices` (coordinates and a
//! reference), `Triangles`, `Quadrilaterals`, `Tetrahedra`, `Hexahedra` (1-based vertex
//! indices and a reference, which becomes the element label), and `End`. Known sections that
//! hold nothing we keep — `Edges`, `Corners`, `Ridges`, `Required*`, `Normals`, `Tangents`,
//! `NormalAtVertices`, `TangentAtVertices`, `NormalAtTriangleVertices`, … — are skipped by
//! their declared count and record width. Keywords are matched case-insensitively; `#` starts
//! a comment. `Prisms` / `Pentahedra` / `Pyramids` with elements, and any unknown keyword,
//! are errors (a silently dropped element kind would lose volume). Binary `.meshb` content is
//! recognised and rejected as unsupported.
//!
//! Hexahedra: MEDIT lists the corners as the bottom face 1-2-3-4 and then the top face 5-6-7-8
//! with vertex 5 above 1 — the VTK_HEXAHEDRON order (meshio and ultimaille read MEDIT
//! hexahedra this way, ultimaille's `hex_medit2geogram = {0,1,3,2,4,5,7,6}` being the map from
//! that cyclic order to geogram's lexicographic one), so no reordering is needed. A test checks
//! that a unit cube listed this way has scaled Jacobian 1.
//!
//! The writer emits `MeshVersionFormatted 2` (double precision), `Dimension 3`, vertices
//! with reference 0 and each element block with its labels as references.

use std::io::Write;

use crate::CellMesh;
use crate::error::{GeometryError, Location, Result};
use crate::io::text::{Tokens, truncate};

const FORMAT: &str = "MEDIT";

/// Reads `count` elements of `N` 1-based vertex indices plus a reference.
fn elements<const N: usize>(t: &mut Tokens, nverts: Option<usize>, what: &str) -> Result<(Vec<[u32; N]>, Vec<i32>)> {
    let count: usize = t.parse(&format!("the number of {what}"))?;
    // At least 2 bytes per number: the declared count cannot reserve more than the file holds.
    let cap = count.min(t.rest().len() / (2 * (N + 1)) + 1);
    let mut cells = Vec::with_capacity(cap);
    let mut refs = Vec::with_capacity(cap);
    for _ in 0..count {
        let mut c = [0u32; N];
        for v in &mut c {
            let i: i64 = t.parse(&format!("a vertex index of the {what}"))?;
            let line = t.line();
            let bound = nverts.map_or(u32::MAX as i64, |n| n as i64);
            if i < 1 || i > bound {
                return Err(GeometryError::parse(
                    FORMAT,
                    Location::Line(line),
                    match nverts {
                        Some(n) => format!("{what}: vertex index {i} is outside 1..={n}"),
                        None => format!("{what}: vertex index {i} is not a valid 1-based index"),
                    },
                ));
            }
            *v = (i - 1) as u32;
        }
        let r = reference(t, what)?;
        cells.push(c);
        refs.push(r);
    }
    Ok((cells, refs))
}

fn reference(t: &mut Tokens, what: &str) -> Result<i32> {
    let tok = t.expect_token(&format!("the reference of a {what} element"))?;
    // Some writers print references as reals ("1.0").
    tok.parse::<i32>()
        .ok()
        .or_else(|| {
            tok.parse::<f64>().ok().filter(|f| f.fract() == 0.0 && f.abs() <= i32::MAX as f64).map(|f| f as i32)
        })
        .ok_or_else(|| t.error(format!("expected an integer reference for {what}, found '{}'", truncate(tok))))
}

/// Skips `count × width` tokens of a section we do not keep.
fn skip(t: &mut Tokens, width: usize, what: &str) -> Result<()> {
    let count: usize = t.parse(&format!("the number of {what}"))?;
    let total = count.checked_mul(width).ok_or_else(|| t.error(format!("{what} count overflows")))?;
    for _ in 0..total {
        t.expect_token(&format!("{what} data"))?;
    }
    Ok(())
}

/// Parses the bytes of a file.
pub fn read(bytes: &[u8]) -> Result<CellMesh> {
    if bytes.is_empty() {
        return Err(GeometryError::parse(FORMAT, Location::File, "empty file"));
    }
    // A .meshb file starts with the 32-bit integer 1 (the byte-order code), never with text.
    if bytes.len() >= 4 && (bytes[..4] == [1, 0, 0, 0] || bytes[..4] == [0, 0, 0, 1]) {
        return Err(GeometryError::Unsupported("binary MEDIT (.meshb); convert to ASCII .mesh".into()));
    }
    let mut t = Tokens::new(bytes, FORMAT, true);
    let mut mesh = CellMesh::default();
    let mut dim = 3usize;
    let mut nverts: Option<usize> = None;
    let mut seen_version = false;
    while let Some(kw) = t.next_token() {
        let line = t.line();
        match kw.to_ascii_lowercase().as_str() {
            "meshversionformatted" => {
                let v: u32 = t.parse("the mesh version")?;
                if !(1..=4).contains(&v) {
                    return Err(GeometryError::Unsupported(format!("MEDIT MeshVersionFormatted {v}")));
                }
                seen_version = true;
            }
            "dimension" => {
                dim = t.parse("the dimension")?;
                if dim != 2 && dim != 3 {
                    return Err(GeometryError::parse(
                        FORMAT,
                        Location::Line(line),
                        format!("Dimension {dim} (expected 2 or 3)"),
                    ));
                }
            }
            "vertices" => {
                let count: usize = t.parse("the number of vertices")?;
                if count > u32::MAX as usize {
                    return Err(t.error("more vertices than 32-bit indices can address"));
                }
                let cap = count.min(t.rest().len() / (2 * (dim + 1)) + 1);
                let mut positions = Vec::with_capacity(cap);
                for _ in 0..count {
                    let mut p = [0.0; 3];
                    for x in p.iter_mut().take(dim) {
                        *x = t.parse_f64("a vertex coordinate")?;
                    }
                    reference(&mut t, "vertex")?;
                    positions.push(p);
                }
                mesh.positions = positions;
                nverts = Some(count);
            }
            "triangles" => {
                let (c, r) = elements::<3>(&mut t, nverts, "Triangles")?;
                mesh.triangles.extend(c);
                mesh.triangle_labels.extend(r);
            }
            "quadrilaterals" => {
                let (c, r) = elements::<4>(&mut t, nverts, "Quadrilaterals")?;
                mesh.quads.extend(c);
                mesh.quad_labels.extend(r);
            }
            "tetrahedra" => {
                let (c, r) = elements::<4>(&mut t, nverts, "Tetrahedra")?;
                mesh.tets.extend(c);
                mesh.tet_labels.extend(r);
            }
            "hexahedra" => {
                // MEDIT order = VTK order (see the module docs).
                let (c, r) = elements::<8>(&mut t, nverts, "Hexahedra")?;
                mesh.hexes.extend(c);
                mesh.hex_labels.extend(r);
            }
            "prisms" | "pentahedra" | "pyramids" => {
                let count: usize = t.parse("an element count")?;
                if count > 0 {
                    return Err(GeometryError::Unsupported(format!(
                        "MEDIT {kw} (line {line}); only triangles, quadrilaterals, tetrahedra and hexahedra"
                    )));
                }
            }
            "edges" => skip(&mut t, 3, kw)?,
            "corners"
            | "ridges"
            | "requiredvertices"
            | "requirededges"
            | "requiredtriangles"
            | "requiredquadrilaterals"
            | "requiredtetrahedra"
            | "requiredhexahedra" => skip(&mut t, 1, kw)?,
            "normals" | "tangents" => skip(&mut t, dim, kw)?,
            "normalatvertices" | "tangentatvertices" => skip(&mut t, 2, kw)?,
            "normalattrianglevertices" | "normalatquadrilateralvertices" | "tangentatedges" => skip(&mut t, 3, kw)?,
            "identifier" | "geometry" => {
                // Followed by a (quoted) string on the rest of the line.
                t.rest_of_line();
            }
            "end" => break,
            _ => {
                return Err(GeometryError::parse(
                    FORMAT,
                    Location::Line(line),
                    format!("unknown keyword '{}'", truncate(kw)),
                ));
            }
        }
    }
    if !seen_version {
        return Err(GeometryError::parse(FORMAT, Location::Line(1), "missing MeshVersionFormatted"));
    }
    Ok(mesh)
}

fn block<const N: usize>(w: &mut dyn Write, name: &str, cells: &[[u32; N]], labels: &[i32]) -> std::io::Result<()> {
    if cells.is_empty() {
        return Ok(());
    }
    writeln!(w, "\n{name}\n{}", cells.len())?;
    for (c, l) in cells.iter().zip(labels) {
        for v in c {
            write!(w, "{} ", u64::from(*v) + 1)?;
        }
        writeln!(w, "{l}")?;
    }
    Ok(())
}

/// Writes the mesh with element labels.
pub fn write(w: &mut dyn Write, mesh: &CellMesh) -> std::io::Result<()> {
    if mesh.triangle_labels.len() != mesh.triangles.len()
        || mesh.quad_labels.len() != mesh.quads.len()
        || mesh.tet_labels.len() != mesh.tets.len()
        || mesh.hex_labels.len() != mesh.hexes.len()
    {
        return Err(std::io::Error::new(std::io::ErrorKind::InvalidInput, "label count does not match element count"));
    }
    writeln!(w, "MeshVersionFormatted 2\n\nDimension 3\n\nVertices\n{}", mesh.positions.len())?;
    for p in &mesh.positions {
        writeln!(w, "{} {} {} 0", p[0], p[1], p[2])?;
    }
    block(w, "Triangles", &mesh.triangles, &mesh.triangle_labels)?;
    block(w, "Quadrilaterals", &mesh.quads, &mesh.quad_labels)?;
    block(w, "Tetrahedra", &mesh.tets, &mesh.tet_labels)?;
    block(w, "Hexahedra", &mesh.hexes, &mesh.hex_labels)?;
    writeln!(w, "\nEnd")?;
    w.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_cube_hex_has_positive_jacobian() {
        let s = b"MeshVersionFormatted 1\nDimension 3\nVertices\n8\n\
0 0 0 1\n1 0 0 1\n1 1 0 1\n0 1 0 1\n0 0 1 1\n1 0 1 1\n1 1 1 1\n0 1 1 1\n\
# a comment\nCorners\n2\n1\n2\nEdges\n1\n1 2 0\nHexahedra\n1\n1 2 3 4 5 6 7 8 5\nEnd\n";
        let m = read(s).expect("read");
        assert_eq!(m.hex_labels, vec![5]);
        let j = crate::quality::hex_scaled_jacobian(&m.hex_mesh().corners(0));
        assert!((j - 1.0).abs() < 1e-12, "scaled Jacobian {j}");
        m.hex_mesh().validate().expect("valid hex");
    }

    #[test]
    fn errors_name_lines() {
        let s = b"MeshVersionFormatted 1\nDimension 3\nVertices\n1\n0 0 0 0\nTetrahedra\n1\n1 2 1 1 0\nEnd\n";
        assert!(matches!(read(s), Err(GeometryError::Parse { location: Location::Line(8), .. })));
        let s = b"MeshVersionFormatted 1\nDimension 3\nFoo\n";
        assert!(matches!(read(s), Err(GeometryError::Parse { location: Location::Line(3), .. })));
        assert!(matches!(read(&[1, 0, 0, 0, 2, 0, 0, 0]), Err(GeometryError::Unsupported(_))));
    }

    #[test]
    fn dimension_two() {
        let s = b"MeshVersionFormatted 2\nDimension\n2\nVertices\n3\n0 0 1\n1 0 1\n0 1 1\nTriangles\n1\n1 2 3 9\nEnd";
        let m = read(s).expect("read");
        assert_eq!(m.positions[1], [1.0, 0.0, 0.0]);
        assert_eq!(m.triangle_labels, vec![9]);
    }
}
