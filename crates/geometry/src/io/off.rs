//! Object File Format (OFF), ASCII.
//!
//! Read: the header keyword `OFF` with the optional prefixes `ST`, `C`, `N` (`COFF`, `NOFF`,
//! `CNOFF`, `STCNOFF`, …; the extra per-vertex values those add are skipped), the counts
//! `nv nf ne` on the header line or the next one, a missing header (file starting with the
//! counts), `#` comments anywhere, one vertex and one face per line. A face is
//! `n i0 … i(n-1)` followed by optional colour values (integers 0–255 or floats 0–1), which
//! are ignored. Polygons are fan-triangulated. Binary OFF, `4OFF` and `nOFF` are refused.
//!
//! Write: `OFF` (or `COFF` with per-vertex colours as `x y z r g b 255`), coordinates with full
//! f64 precision (Rust's shortest round-trip formatting), per-face colours as `3 a b c r g b`.

use std::io::Write;

use crate::error::Result;
use crate::io::Colours;
use crate::io::text::{Tokens, truncate};
use crate::trimesh::TriMesh;

const FORMAT: &str = "OFF";

/// Parses OFF bytes (polygons fan-triangulated; colours and normals ignored).
pub fn read(bytes: &[u8]) -> Result<TriMesh> {
    let mut t = Tokens::new(bytes, FORMAT, true);
    if t.at_end() {
        return Err(t.error("empty file"));
    }
    let first = t.expect_token("the OFF header")?;
    let nv = if first.parse::<u64>().is_ok() {
        // Some writers omit the header keyword and start with the counts.
        parse_count(first, &t, "the vertex count")?
    } else {
        check_header(first, &t)?;
        let token = t.expect_token("the vertex count")?;
        if token.eq_ignore_ascii_case("BINARY") {
            return Err(t.error("binary OFF is not supported; convert it to ASCII OFF or PLY"));
        }
        parse_count(token, &t, "the vertex count")?
    };
    let nf: u64 = t.parse("face count")?;
    let _ne: u64 = t.parse("edge count")?;

    // Every vertex line holds at least "0 0 0\n": bound the reservation by what the rest of
    // the input could hold, so a huge declared count cannot exhaust memory.
    let cap = |declared: u64, rest: usize, min_bytes: usize| declared.min((rest / min_bytes) as u64) as usize;
    let mut positions = Vec::with_capacity(cap(nv, t.rest().len(), 6));
    for v in 0..nv {
        let mut p = [0.0; 3];
        for (k, c) in p.iter_mut().enumerate() {
            let axis = ["x", "y", "z"][k];
            *c = coordinate(&mut t, v, nv, axis)?;
        }
        skip_numeric_rest(&mut t, "vertex", v)?;
        positions.push(p);
    }

    let mut triangles = Vec::with_capacity(cap(nf, t.rest().len(), 8));
    for f in 0..nf {
        if t.at_end() {
            return Err(t.error(format!("file ends after {f} of {nf} declared faces")));
        }
        let line = t.line();
        let n: u64 = t.parse("face vertex count")?;
        if n < 3 {
            return Err(crate::GeometryError::parse(
                FORMAT,
                crate::Location::Line(line),
                format!("face {f} has {n} vertices; a face needs at least 3"),
            ));
        }
        let first = index(&mut t, f)?;
        let mut prev = index(&mut t, f)?;
        // n may be absurd; each index consumes a token, so the loop ends at the input's end.
        for _ in 2..n {
            let next = index(&mut t, f)?;
            triangles.push([first, prev, next]);
            prev = next;
        }
        skip_numeric_rest(&mut t, "face", f)?;
    }
    Ok(TriMesh::new(positions, triangles))
}

fn check_header(token: &str, t: &Tokens<'_>) -> Result<()> {
    let Some(prefix) = token.strip_suffix("OFF") else {
        return Err(t.error(format!("expected the header 'OFF', found '{}'", truncate(token))));
    };
    let mut rest = prefix;
    for part in ["ST", "C", "N"] {
        rest = rest.strip_prefix(part).unwrap_or(rest);
    }
    match rest {
        "" => Ok(()),
        "4" | "n" | "4n" => Err(t.error(format!("'{token}' (vertices of other than 3 dimensions) is not supported"))),
        _ => Err(t.error(format!("expected the header 'OFF', found '{}'", truncate(token)))),
    }
}

fn parse_count(token: &str, t: &Tokens<'_>, what: &str) -> Result<u64> {
    token.parse::<u64>().map_err(|_| t.error(format!("expected {what}, found '{}'", truncate(token))))
}

fn coordinate(t: &mut Tokens<'_>, v: u64, nv: u64, axis: &str) -> Result<f64> {
    if t.at_end() {
        return Err(t.error(format!("file ends after {v} of {nv} declared vertices")));
    }
    let token = t.expect_token("a coordinate")?;
    token
        .parse::<f64>()
        .map_err(|_| t.error(format!("vertex {v}: expected the {axis} coordinate, found '{}'", truncate(token))))
}

fn index(t: &mut Tokens<'_>, f: u64) -> Result<u32> {
    let token = t.expect_token(&format!("a vertex index of face {f}"))?;
    match token.parse::<i64>() {
        Ok(i) if i < 0 => Err(t.error(format!("face {f}: negative vertex index {i}"))),
        Ok(i) => u32::try_from(i).map_err(|_| t.error(format!("face {f}: vertex index {i} exceeds the u32 range"))),
        Err(_) if token.bytes().all(|b| b.is_ascii_digit()) => {
            Err(t.error(format!("face {f}: vertex index {} exceeds the u32 range", truncate(token))))
        }
        Err(_) => Err(t.error(format!("face {f}: expected a vertex index, found '{}'", truncate(token)))),
    }
}

/// Skips the optional values after a vertex or face (colours, normals, texture coordinates),
/// insisting they are numbers so that a shifted or corrupt line is not silently accepted.
fn skip_numeric_rest(t: &mut Tokens<'_>, what: &str, i: u64) -> Result<()> {
    let line = t.line();
    let rest = t.rest_of_line();
    let rest = rest.split('#').next().unwrap_or("");
    for token in rest.split_whitespace() {
        if token.parse::<f64>().is_err() {
            return Err(crate::GeometryError::parse(
                FORMAT,
                crate::Location::Line(line),
                format!("{what} {i}: expected a number (colour or extra value), found '{}'", truncate(token)),
            ));
        }
    }
    Ok(())
}

/// Writes OFF; per-vertex colours make it `COFF`, per-face colours follow each face.
pub fn write(w: &mut dyn Write, mesh: &TriMesh, colours: &Colours) -> std::io::Result<()> {
    let vertex_colours = match colours {
        Colours::PerVertex(c) => Some(c.as_slice()),
        _ => None,
    };
    let face_colours = match colours {
        Colours::PerFace(c) => Some(c.as_slice()),
        _ => None,
    };
    writeln!(w, "{}", if vertex_colours.is_some() { "COFF" } else { "OFF" })?;
    writeln!(w, "{} {} 0", mesh.num_vertices(), mesh.num_faces())?;
    for (v, p) in mesh.positions.iter().enumerate() {
        write!(w, "{} {} {}", p[0], p[1], p[2])?;
        if let Some(c) = vertex_colours.and_then(|c| c.get(v)) {
            write!(w, " {} {} {} 255", c[0], c[1], c[2])?;
        }
        writeln!(w)?;
    }
    for (f, tri) in mesh.triangles.iter().enumerate() {
        write!(w, "3 {} {} {}", tri[0], tri[1], tri[2])?;
        if let Some(c) = face_colours.and_then(|c| c.get(f)) {
            write!(w, " {} {} {}", c[0], c[1], c[2])?;
        }
        writeln!(w)?;
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // a failing unwrap is a failing test
mod tests {
    use super::*;
    use crate::{GeometryError, Location};

    fn line_of(e: GeometryError) -> usize {
        match e.location() {
            Some(Location::Line(l)) => l,
            _ => panic!("expected a parse error with a line, got {e:?}"),
        }
    }

    #[test]
    fn reads_quads_comments_and_colours() {
        let text = "# a square\nOFF 4 1 0\n0 0 0\n1 0 0 # corner\n1 1 0\n0 1 0\n4 0 1 2 3 255 0 0\n";
        let m = read(text.as_bytes()).unwrap();
        assert_eq!(m.num_vertices(), 4);
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    }

    #[test]
    fn reads_coff_and_headerless() {
        let m = read(b"COFF\n3 1 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n0 1 0 0 0 255 255\n3 0 1 2\n").unwrap();
        assert_eq!(m.num_faces(), 1);
        let m = read(b"3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").unwrap();
        assert_eq!(m.num_faces(), 1);
    }

    #[test]
    fn errors_name_the_line() {
        assert_eq!(line_of(read(b"OFF\n3 1 0\n0 0 0\n1 0 0\n").unwrap_err()), 5);
        assert_eq!(line_of(read(b"OFF\n3 1 0\n0 0 0\n1 x 0\n0 1 0\n3 0 1 2\n").unwrap_err()), 4);
        assert_eq!(line_of(read(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n").unwrap_err()), 6);
        assert_eq!(line_of(read(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 4294967296 2\n").unwrap_err()), 6);
        assert_eq!(line_of(read(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 99999999999999999999999 2\n").unwrap_err()), 6);
        assert_eq!(line_of(read(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n").unwrap_err()), 6);
        assert!(read(b"").is_err());
        assert!(read(b"OFF BINARY\n").is_err());
        assert!(read(b"4OFF\n1 0 0\n0 0 0 0\n").is_err());
    }

    #[test]
    fn huge_counts_do_not_allocate() {
        assert!(read(b"OFF\n18446744073709551615 18446744073709551615 0\n0 0 0\n").is_err());
        assert!(read(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4294967295 0 1 2\n").is_err());
    }

    #[test]
    fn colours_are_written() {
        let mesh = crate::generate::icosphere(0);
        let mut out = Vec::new();
        write(&mut out, &mesh, &Colours::PerFace(vec![[1, 2, 3]; mesh.num_faces()])).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert!(text.lines().nth(2 + mesh.num_vertices()).unwrap().ends_with(" 1 2 3"));
        assert_eq!(read(text.as_bytes()).unwrap(), mesh);
        let mut out = Vec::new();
        write(&mut out, &mesh, &Colours::PerVertex(vec![[9, 8, 7]; mesh.num_vertices()])).unwrap();
        assert!(out.starts_with(b"COFF\n"));
        assert_eq!(read(&out).unwrap(), mesh);
    }
}
