//! STL (stereolithography), ASCII and binary.
//!
//! Read: binary (80-byte header, `u32` triangle count, 50-byte records; trailing bytes after
//! the declared records are ignored) and ASCII (`solid … facet normal … outer loop
//! vertex x y z … endloop endfacet … endsolid`, keywords case-insensitive, several solids in
//! one file, loops of more than three vertices fan-triangulated). A file is binary when its
//! size is exactly `84 + 50·n` for the count `n` it declares, even if it starts with `solid`
//! (some exporters write that into the binary header); otherwise ASCII when it starts with
//! `solid`, else binary. Stored normals are ignored.
//!
//! STL stores every triangle's corners separately; the reader merges corners whose positions
//! are bit-identical (with `-0.0` taken as `0.0`), so the result is an indexed mesh with the
//! vertex count of the mesh that was written. Vertices are numbered in order of first use.
//!
//! Write: [`write`] is binary (coordinates rounded to f32, which is all binary STL holds;
//! normals computed per face), [`write_ascii`] ASCII with full f64 precision.

use std::collections::HashMap;
use std::io::Write;

use crate::error::{GeometryError, Location, Result};
use crate::io::text::{Tokens, truncate};
use crate::trimesh::TriMesh;
use crate::vec3::{cross, normalize, sub};

const FORMAT: &str = "STL";
const HEADER: usize = 80;
const RECORD: usize = 50;

/// Parses ASCII or binary STL, merging coincident vertices.
pub fn read(bytes: &[u8]) -> Result<TriMesh> {
    if bytes.is_empty() {
        return Err(GeometryError::parse(FORMAT, Location::File, "empty file"));
    }
    let declared = declared_count(bytes);
    let exact_binary = declared
        .and_then(|n| (n as usize).checked_mul(RECORD))
        .and_then(|b| b.checked_add(HEADER + 4))
        .is_some_and(|len| len == bytes.len());
    let starts_solid = bytes.trim_ascii_start().get(..5).is_some_and(|s| s.eq_ignore_ascii_case(b"solid"));
    if !exact_binary && starts_solid { read_ascii(bytes) } else { read_binary(bytes) }
}

fn declared_count(bytes: &[u8]) -> Option<u32> {
    let b: [u8; 4] = bytes.get(HEADER..HEADER + 4)?.try_into().ok()?;
    Some(u32::from_le_bytes(b))
}

/// Gives each distinct position one index.
#[derive(Default)]
struct Merger {
    index: HashMap<[u64; 3], u32>,
    positions: Vec<[f64; 3]>,
}

impl Merger {
    fn vertex(&mut self, p: [f64; 3]) -> Result<u32> {
        // Adding 0.0 turns -0.0 into 0.0, which is the same point.
        let key = p.map(|c| (c + 0.0).to_bits());
        if let Some(&i) = self.index.get(&key) {
            return Ok(i);
        }
        let i = u32::try_from(self.positions.len())
            .map_err(|_| GeometryError::parse(FORMAT, Location::File, "more than u32::MAX distinct vertices"))?;
        self.index.insert(key, i);
        self.positions.push(p);
        Ok(i)
    }
}

/// Parses binary STL.
pub fn read_binary(bytes: &[u8]) -> Result<TriMesh> {
    let Some(n) = declared_count(bytes) else {
        return Err(GeometryError::parse(
            FORMAT,
            Location::Byte(bytes.len() as u64),
            format!("binary STL needs an 80-byte header and a 4-byte count; the file has {} bytes", bytes.len()),
        ));
    };
    let body = &bytes[HEADER + 4..];
    let available = body.len() / RECORD;
    if (n as usize) > available {
        let offset = HEADER + 4 + available * RECORD;
        return Err(GeometryError::parse(
            FORMAT,
            Location::Byte(offset as u64),
            format!(
                "truncated: {n} triangles declared, data for only {available} (the last record ends at byte {offset})"
            ),
        ));
    }
    let mut merger = Merger::default();
    let mut triangles = Vec::with_capacity(n as usize);
    for record in body.chunks_exact(RECORD).take(n as usize) {
        let mut tri = [0u32; 3];
        for (k, corner) in tri.iter_mut().enumerate() {
            let mut p = [0.0; 3];
            for (a, c) in p.iter_mut().enumerate() {
                let at = 12 + 12 * k + 4 * a;
                let mut b = [0u8; 4];
                b.copy_from_slice(&record[at..at + 4]);
                *c = f64::from(f32::from_le_bytes(b));
            }
            *corner = merger.vertex(p)?;
        }
        triangles.push(tri);
    }
    Ok(TriMesh::new(merger.positions, triangles))
}

/// Parses ASCII STL.
pub fn read_ascii(bytes: &[u8]) -> Result<TriMesh> {
    let mut t = Tokens::new(bytes, FORMAT, false);
    let mut merger = Merger::default();
    let mut triangles = Vec::new();
    let mut corners: Vec<u32> = Vec::new();
    if t.at_end() {
        return Err(t.error("empty file"));
    }
    while !t.at_end() {
        keyword(&mut t, "solid")?;
        let _name = t.rest_of_line();
        loop {
            let token = t.expect_token("'facet' or 'endsolid'")?;
            if token.eq_ignore_ascii_case("endsolid") {
                let _name = t.rest_of_line();
                break;
            }
            if !token.eq_ignore_ascii_case("facet") {
                return Err(t.error(format!("expected 'facet' or 'endsolid', found '{}'", truncate(token))));
            }
            keyword(&mut t, "normal")?;
            for axis in ["x", "y", "z"] {
                t.parse_f64(&format!("the normal's {axis} component"))?;
            }
            keyword(&mut t, "outer")?;
            keyword(&mut t, "loop")?;
            corners.clear();
            loop {
                let token = t.expect_token("'vertex' or 'endloop'")?;
                if token.eq_ignore_ascii_case("endloop") {
                    break;
                }
                if !token.eq_ignore_ascii_case("vertex") {
                    return Err(t.error(format!("expected 'vertex' or 'endloop', found '{}'", truncate(token))));
                }
                let mut p = [0.0; 3];
                for (c, axis) in p.iter_mut().zip(["x", "y", "z"]) {
                    *c = t.parse_f64(&format!("the vertex's {axis} coordinate"))?;
                }
                corners.push(merger.vertex(p)?);
            }
            if corners.len() < 3 {
                return Err(t.error(format!("facet has {} vertices; a facet needs at least 3", corners.len())));
            }
            for k in 1..corners.len() - 1 {
                triangles.push([corners[0], corners[k], corners[k + 1]]);
            }
            keyword(&mut t, "endfacet")?;
        }
    }
    Ok(TriMesh::new(merger.positions, triangles))
}

fn keyword(t: &mut Tokens<'_>, word: &str) -> Result<()> {
    let token = t.expect_token(&format!("'{word}'"))?;
    if token.eq_ignore_ascii_case(word) {
        Ok(())
    } else {
        Err(t.error(format!("expected '{word}', found '{}'", truncate(token))))
    }
}

fn unit_normal(mesh: &TriMesh, f: usize) -> [f64; 3] {
    let [a, b, c] = mesh.corners(f);
    let n = cross(sub(b, a), sub(c, a));
    // A degenerate face gets a zero normal, which readers accept.
    if n.iter().all(|x| *x == 0.0) { n } else { normalize(n) }
}

/// Writes binary STL (f32 coordinates, per-face normals, zero attribute bytes).
pub fn write(w: &mut dyn Write, mesh: &TriMesh) -> std::io::Result<()> {
    let n = u32::try_from(mesh.num_faces()).map_err(|_| {
        std::io::Error::new(std::io::ErrorKind::InvalidInput, "binary STL holds at most u32::MAX triangles")
    })?;
    let mut header = [b' '; HEADER];
    // Not "solid": a binary header starting with it confuses readers that sniff ASCII.
    let text = b"binary STL written by cvtmesh";
    header[..text.len()].copy_from_slice(text);
    w.write_all(&header)?;
    w.write_all(&n.to_le_bytes())?;
    for f in 0..mesh.num_faces() {
        let mut record = [0u8; RECORD];
        let normal = unit_normal(mesh, f);
        let [a, b, c] = mesh.corners(f);
        for (k, v) in [normal, a, b, c].iter().enumerate() {
            for (j, x) in v.iter().enumerate() {
                let at = 12 * k + 4 * j;
                record[at..at + 4].copy_from_slice(&(*x as f32).to_le_bytes());
            }
        }
        w.write_all(&record)?;
    }
    Ok(())
}

/// Writes ASCII STL with full f64 precision.
pub fn write_ascii(w: &mut dyn Write, mesh: &TriMesh) -> std::io::Result<()> {
    writeln!(w, "solid cvtmesh")?;
    for f in 0..mesh.num_faces() {
        let n = unit_normal(mesh, f);
        writeln!(w, "  facet normal {} {} {}\n    outer loop", n[0], n[1], n[2])?;
        for p in mesh.corners(f) {
            writeln!(w, "      vertex {} {} {}", p[0], p[1], p[2])?;
        }
        writeln!(w, "    endloop\n  endfacet")?;
    }
    writeln!(w, "endsolid cvtmesh")
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // a failing unwrap is a failing test
mod tests {
    use super::*;

    fn location(e: GeometryError) -> Location {
        e.location().unwrap_or_else(|| panic!("expected a parse error, got {e:?}"))
    }

    #[test]
    fn binary_round_trip_merges_vertices() {
        let mesh = crate::generate::icosphere(1);
        let mut out = Vec::new();
        write(&mut out, &mesh).unwrap();
        assert_eq!(out.len(), 84 + 50 * mesh.num_faces());
        let back = read(&out).unwrap();
        assert_eq!(back.num_vertices(), mesh.num_vertices());
        assert_eq!(back.num_faces(), mesh.num_faces());
        for f in 0..mesh.num_faces() {
            for (p, q) in mesh.corners(f).iter().zip(back.corners(f)) {
                for a in 0..3 {
                    assert!((p[a] - q[a]).abs() <= 1e-7 * p[a].abs().max(1.0));
                }
            }
        }
    }

    #[test]
    fn binary_starting_with_solid_is_binary() {
        let mesh = crate::generate::icosphere(0);
        let mut out = Vec::new();
        write(&mut out, &mesh).unwrap();
        out[..5].copy_from_slice(b"solid");
        assert_eq!(read(&out).unwrap().num_faces(), mesh.num_faces());
    }

    #[test]
    fn ascii_round_trip_is_exact() {
        let mesh = crate::generate::torus(2.0, 0.5, 12, 8);
        let mut out = Vec::new();
        write_ascii(&mut out, &mesh).unwrap();
        let back = read(&out).unwrap();
        assert_eq!(back.num_vertices(), mesh.num_vertices());
        for f in 0..mesh.num_faces() {
            assert_eq!(mesh.corners(f), back.corners(f));
        }
    }

    #[test]
    fn errors() {
        assert_eq!(location(read(b"").unwrap_err()), Location::File);
        assert_eq!(
            location(read(b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0\nendloop\n").unwrap_err()),
            Location::Line(5)
        );
        assert_eq!(
            location(
                read(b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0 1 0\nendloop\nendfacet\n")
                    .unwrap_err()
            ),
            Location::Line(6)
        );
        assert_eq!(location(read(b"not stl").unwrap_err()), Location::Byte(7));
        let mut b = vec![0u8; 84 + 70];
        b[80..84].copy_from_slice(&5u32.to_le_bytes());
        assert_eq!(location(read(&b).unwrap_err()), Location::Byte(134));
        b[80..84].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(read(&b).is_err());
    }
}
