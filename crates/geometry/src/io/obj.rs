//! Wavefront OBJ, read through the `obj-rs` crate.
//!
//! Read: everything `obj-rs` accepts of the polygonal subset — `v`, `vt`, `vn`, `vp`, `f`/`fo`
//! with `i`, `i/t`, `i//n`, `i/t/n` corners and negative (relative) indices, `p`, `l`, `g`, `o`,
//! `s`, `mg`, `usemtl`, `mtllib`, `#` comments, `\` line continuations. Polygons are
//! fan-triangulated; points and lines are dropped. Per-vertex colours `v x y z r g b`
//! (floats 0–1, the MeshLab/Blender extension) are read by [`read_coloured`]; materials are
//! not resolved on reading (that would need the `.mtl` file), so per-face colours are not.
//!
//! **Precision:** `obj-rs` stores positions as `f32`, so coordinates read from OBJ keep about
//! seven significant digits (relative error ≤ 6e-8) even though the writer prints full f64.
//! Use PLY (binary `double`) where exact round trips matter.
//!
//! A short pre-pass runs before `obj-rs`: it rejects invalid UTF-8 and the free-form
//! curve/surface statements (`cstype`, `curv`, `surf`, …), on which `obj-rs` 0.7 panics
//! (`unimplemented!`), drops render attributes (`bevel`, `lod`, …; same reason, and they do not
//! affect geometry), and takes the colour off `v` lines with six values, which `obj-rs`
//! refuses. It keeps the line structure, so the line of an `obj-rs` error is recovered from how
//! far `obj-rs` had read. NaN coordinates pass here; [`crate::io::read_mesh`] rejects them.
//!
//! Write: `v x y z` with full f64 precision (plus ` r g b` in 0–1 for per-vertex colours),
//! faces `f a b c` 1-based; per-face colours as `mtllib` + one `newmtl`/`Kd` material per
//! distinct colour ([`write_mtl`]) + `usemtl` before each run of faces of one colour.

use std::collections::BTreeSet;
use std::io::{BufRead, Read, Write};
use std::path::Path;

use crate::error::{GeometryError, Location, Result};
use crate::io::{Colours, atomic};
use crate::trimesh::TriMesh;

const FORMAT: &str = "OBJ";

/// Statements on which obj-rs 0.7.4 panics: free-form geometry, refused with an error.
const FREE_FORM: &[&str] =
    &["cstype", "deg", "bmat", "step", "curv", "curv2", "surf", "parm", "trim", "hole", "scrv", "sp", "end", "con"];
/// Statements on which obj-rs 0.7.4 panics that only affect rendering: dropped.
const RENDER_ATTRIBUTES: &[&str] =
    &["bevel", "c_interp", "d_interp", "lod", "shadow_obj", "trace_obj", "ctech", "stech"];

/// Parses OBJ bytes (polygons fan-triangulated, f32 precision).
pub fn read(bytes: &[u8]) -> Result<TriMesh> {
    read_coloured(bytes).map(|(mesh, _)| mesh)
}

/// Parses OBJ bytes with their per-vertex colours (when every `v` line has `r g b`), else
/// [`Colours::None`].
pub fn read_coloured(bytes: &[u8]) -> Result<(TriMesh, Colours)> {
    if bytes.iter().all(u8::is_ascii_whitespace) {
        return Err(GeometryError::parse(FORMAT, Location::File, "empty file"));
    }
    let (clean, colours) = prepass(bytes)?;
    let mut reader = Counting { rest: clean.as_bytes(), consumed: 0 };
    let raw = obj::raw::parse_obj(&mut reader).map_err(|e| {
        // obj-rs reads line by line and fails on the line it has just read: the line of the
        // last consumed byte.
        let consumed = &clean.as_bytes()[..reader.consumed];
        let line = 1 + consumed.iter().take(consumed.len().saturating_sub(1)).filter(|&&b| b == b'\n').count();
        GeometryError::parse(FORMAT, Location::Line(line), obj_message(&e))
    })?;
    let positions: Vec<[f64; 3]> =
        raw.positions.iter().map(|&(x, y, z, _w)| [f64::from(x), f64::from(y), f64::from(z)]).collect();
    let mut triangles = Vec::with_capacity(raw.polygons.len());
    for polygon in &raw.polygons {
        let corners: Vec<usize> = match polygon {
            obj::raw::object::Polygon::P(v) => v.clone(),
            obj::raw::object::Polygon::PT(v) | obj::raw::object::Polygon::PN(v) => v.iter().map(|c| c.0).collect(),
            obj::raw::object::Polygon::PTN(v) => v.iter().map(|c| c.0).collect(),
        };
        let corners: Vec<u32> = corners
            .into_iter()
            .map(|i| {
                u32::try_from(i).map_err(|_| {
                    GeometryError::parse(FORMAT, Location::File, format!("vertex index {i} exceeds the u32 range"))
                })
            })
            .collect::<Result<_>>()?;
        // obj-rs insists on at least three corners per face.
        for k in 1..corners.len().saturating_sub(1) {
            triangles.push([corners[0], corners[k], corners[k + 1]]);
        }
    }
    let colours = match colours {
        Some(c) if c.len() == positions.len() && !c.is_empty() => Colours::PerVertex(c),
        _ => Colours::None,
    };
    Ok((TriMesh::new(positions, triangles), colours))
}

fn obj_message(e: &obj::ObjError) -> String {
    match e {
        obj::ObjError::Load(l) if *l.kind() == obj::LoadErrorKind::IndexOutOfRange => {
            format!("a face or line refers to a vertex, texture coordinate or normal that does not exist ({l})")
        }
        obj::ObjError::ParseFloat(p) => format!("bad number ({p})"),
        obj::ObjError::ParseInt(p) => format!("bad index or integer ({p})"),
        other => other.to_string(),
    }
}

/// A `BufRead` over bytes that counts how much has been consumed.
struct Counting<'a> {
    rest: &'a [u8],
    consumed: usize,
}

impl Read for Counting<'_> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.rest.read(buf)?;
        self.consumed += n;
        Ok(n)
    }
}

impl BufRead for Counting<'_> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        Ok(self.rest)
    }

    fn consume(&mut self, amt: usize) {
        let amt = amt.min(self.rest.len());
        self.rest = &self.rest[amt..];
        self.consumed += amt;
    }
}

/// The pre-pass of the module doc. Returns text with the same number of lines (a continued
/// statement is joined onto its first line and its other lines left empty) and, when every
/// `v` statement carries a colour, the colours.
fn prepass(bytes: &[u8]) -> Result<(String, Option<Vec<[u8; 3]>>)> {
    let mut out = String::with_capacity(bytes.len());
    let mut colours: Vec<[u8; 3]> = Vec::new();
    let mut all_coloured = true;
    let mut lines = bytes.split(|&b| b == b'\n').enumerate().peekable();
    while let Some((i, raw)) = lines.next() {
        let line_no = i + 1;
        let err = |m: String| GeometryError::parse(FORMAT, Location::Line(line_no), m);
        let mut statement = strip(raw).map_err(|()| err("invalid UTF-8".into()))?.to_string();
        let mut extra_lines = 0;
        // Mirrors obj-rs: a line ending in `\` (after the comment is cut) continues on the next.
        // Joined in place: re-copying the statement per line would be quadratic.
        while statement.ends_with('\\') {
            statement.pop();
            statement.push(' ');
            let Some((_, next)) = lines.next() else {
                return Err(err("line continuation '\\' at the end of the file".into()));
            };
            extra_lines += 1;
            statement.push_str(
                strip(next).map_err(|()| {
                    GeometryError::parse(FORMAT, Location::Line(line_no + extra_lines), "invalid UTF-8")
                })?,
            );
        }
        let words: Vec<&str> = statement.split_whitespace().collect();
        match words.as_slice() {
            [keyword, ..] if FREE_FORM.contains(keyword) => {
                return Err(err(format!(
                    "free-form curve/surface statement '{keyword}' is not supported (only polygons)"
                )));
            }
            [keyword, ..] if RENDER_ATTRIBUTES.contains(keyword) => {}
            ["v", x, y, z, r, g, b] => {
                let mut rgb = [0u8; 3];
                for (c, value) in rgb.iter_mut().zip([r, g, b]) {
                    let v: f64 = value
                        .parse()
                        .map_err(|_| err(format!("bad vertex colour value '{}'", crate::io::text::truncate(value))))?;
                    // `as` saturates; NaN becomes 0.
                    *c = (v * 255.0).round().clamp(0.0, 255.0) as u8;
                }
                colours.push(rgb);
                out.push_str(&format!("v {x} {y} {z}"));
            }
            ["v", ..] => {
                all_coloured = false;
                out.push_str(&statement);
            }
            _ => out.push_str(&statement),
        }
        for _ in 0..=extra_lines {
            out.push('\n');
        }
    }
    Ok((out, all_coloured.then_some(colours)))
}

/// A physical line as obj-rs sees it: UTF-8, without `\r` and without the `#` comment.
fn strip(raw: &[u8]) -> std::result::Result<&str, ()> {
    let s = std::str::from_utf8(raw).map_err(|_| ())?;
    let s = s.strip_suffix('\r').unwrap_or(s);
    Ok(s.split('#').next().unwrap_or(""))
}

fn material_name(c: [u8; 3]) -> String {
    format!("colour_{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

/// Writes OBJ; per-vertex colours as `v x y z r g b`, per-face colours through `usemtl` of the
/// materials of [`write_mtl`], referenced by `mtllib mtl_name` when a name is given.
pub fn write(w: &mut dyn Write, mesh: &TriMesh, colours: &Colours, mtl_name: Option<&str>) -> std::io::Result<()> {
    writeln!(w, "# written by cvtmesh: {} vertices, {} triangles", mesh.num_vertices(), mesh.num_faces())?;
    let face_colours = match colours {
        Colours::PerFace(c) => Some(c.as_slice()),
        _ => None,
    };
    if let (Some(_), Some(name)) = (face_colours, mtl_name) {
        writeln!(w, "mtllib {name}")?;
    }
    for (v, p) in mesh.positions.iter().enumerate() {
        write!(w, "v {} {} {}", p[0], p[1], p[2])?;
        if let Colours::PerVertex(c) = colours {
            let c = c.get(v).copied().unwrap_or_default();
            write!(w, " {} {} {}", f64::from(c[0]) / 255.0, f64::from(c[1]) / 255.0, f64::from(c[2]) / 255.0)?;
        }
        writeln!(w)?;
    }
    let mut current = None;
    for (f, tri) in mesh.triangles.iter().enumerate() {
        if let Some(c) = face_colours.map(|c| c.get(f).copied().unwrap_or_default())
            && current != Some(c)
        {
            writeln!(w, "usemtl {}", material_name(c))?;
            current = Some(c);
        }
        writeln!(w, "f {} {} {}", u64::from(tri[0]) + 1, u64::from(tri[1]) + 1, u64::from(tri[2]) + 1)?;
    }
    Ok(())
}

/// Writes the material library of per-face colours: one `newmtl colour_RRGGBB` with `Kd` per
/// distinct colour.
pub fn write_mtl(w: &mut dyn Write, face_colours: &[[u8; 3]]) -> std::io::Result<()> {
    writeln!(w, "# written by cvtmesh")?;
    let distinct: BTreeSet<[u8; 3]> = face_colours.iter().copied().collect();
    for c in distinct {
        let [r, g, b] = c.map(|x| f64::from(x) / 255.0);
        writeln!(w, "newmtl {}\nKd {r} {g} {b}\n", material_name(c))?;
    }
    Ok(())
}

/// Writes OBJ (and, for per-face colours, the sibling `.mtl` with the same stem), each
/// atomically.
pub fn write_file(path: &Path, mesh: &TriMesh, colours: &Colours) -> Result<()> {
    if let Colours::PerFace(c) = colours {
        let mtl_path = path.with_extension("mtl");
        let mtl_name = mtl_path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        if mtl_name.contains(char::is_whitespace) {
            return Err(GeometryError::Unsupported(format!(
                "an OBJ material library name cannot contain spaces: '{mtl_name}'"
            )));
        }
        atomic::write_atomic(&mtl_path, |w| write_mtl(w, c))?;
        atomic::write_atomic(path, |w| write(w, mesh, colours, Some(&mtl_name)))
    } else {
        atomic::write_atomic(path, |w| write(w, mesh, colours, None))
    }
}

/// Writes polygons (each a vertex loop, at least three vertices) as OBJ, atomically: the
/// faces of a polycube, say, which triangles would hide.
pub fn write_polygons(path: &Path, positions: &[[f64; 3]], polygons: &[Vec<u32>]) -> Result<()> {
    if let Some((i, p)) =
        polygons.iter().enumerate().find(|(_, p)| p.len() < 3 || p.iter().any(|&v| v as usize >= positions.len()))
    {
        return Err(GeometryError::InvalidParameter {
            name: "polygon",
            message: format!("polygon {i} has {} vertices or an index out of range", p.len()),
        });
    }
    atomic::write_atomic(path, |w| {
        writeln!(w, "# written by cvtmesh: {} vertices, {} polygons", positions.len(), polygons.len())?;
        for p in positions {
            writeln!(w, "v {} {} {}", p[0], p[1], p[2])?;
        }
        for poly in polygons {
            write!(w, "f")?;
            for &v in poly {
                write!(w, " {}", u64::from(v) + 1)?;
            }
            writeln!(w)?;
        }
        Ok(())
    })
}

/// Writes polylines (OBJ `l` elements, e.g. feature lines) over `positions`, atomically.
pub fn write_polylines(path: &Path, positions: &[[f64; 3]], lines: &[Vec<u32>]) -> Result<()> {
    if let Some((i, l)) =
        lines.iter().enumerate().find(|(_, l)| l.len() < 2 || l.iter().any(|&v| v as usize >= positions.len()))
    {
        return Err(GeometryError::InvalidParameter {
            name: "polyline",
            message: format!("line {i} has {} vertices or an index out of range", l.len()),
        });
    }
    atomic::write_atomic(path, |w| {
        writeln!(w, "# written by cvtmesh: {} vertices, {} lines", positions.len(), lines.len())?;
        for p in positions {
            writeln!(w, "v {} {} {}", p[0], p[1], p[2])?;
        }
        for line in lines {
            write!(w, "l")?;
            for &v in line {
                write!(w, " {}", u64::from(v) + 1)?;
            }
            writeln!(w)?;
        }
        Ok(())
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // a failing unwrap is a failing test
mod tests {
    use super::*;

    fn line_of(e: GeometryError) -> usize {
        match e.location() {
            Some(Location::Line(l)) => l,
            _ => panic!("expected a parse error with a line, got {e:?}"),
        }
    }

    #[test]
    fn polygons_negative_indices_and_corner_forms() {
        let text = "# quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3/1/1 4/1/1\nf -4//1 -3//1 \\\n -2//1\nl 1 2\n";
        let m = read(text.as_bytes()).unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 1, 2]]);
    }

    #[test]
    fn errors_name_the_line() {
        assert_eq!(line_of(read(b"v 0 0 0\nv 1 0 zero\nv 0 1 0\nf 1 2 3\n").unwrap_err()), 2);
        assert_eq!(line_of(read(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7").unwrap_err()), 4);
        assert_eq!(line_of(read(b"v 0 0 0\r\n\r\nv 1 0 0 \\\n\nwhat 1\n").unwrap_err()), 5);
        assert_eq!(line_of(read(b"v 0 0 0\ncurv 0 1 1 2\n").unwrap_err()), 2);
        assert_eq!(line_of(read(b"v 0 0 0\ndeg 3\n").unwrap_err()), 2);
        assert_eq!(line_of(read(b"v 0 0 0\n\xff\n").unwrap_err()), 2);
        assert_eq!(line_of(read(b"v 0 0 0 \\").unwrap_err()), 1);
        assert!(matches!(read(b"").unwrap_err(), GeometryError::Parse { location: Location::File, .. }));
    }

    #[test]
    fn colours_round_trip() {
        let mesh = crate::generate::icosphere(1);
        let c = Colours::PerVertex((0..mesh.num_vertices()).map(|i| [i as u8, 255, 0]).collect());
        let mut out = Vec::new();
        write(&mut out, &mesh, &c, None).unwrap();
        let (back, bc) = read_coloured(&out).unwrap();
        assert_eq!(bc, c);
        assert_eq!(back.triangles, mesh.triangles);

        let fc: Vec<[u8; 3]> = (0..mesh.num_faces()).map(|f| [(f / 7) as u8, 0, 9]).collect();
        let mut out = Vec::new();
        write(&mut out, &mesh, &Colours::PerFace(fc.clone()), Some("m.mtl")).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert!(text.contains("mtllib m.mtl\n"));
        assert_eq!(text.matches("usemtl ").count(), mesh.num_faces().div_ceil(7));
        assert_eq!(read(text.as_bytes()).unwrap().triangles, mesh.triangles);
        let mut mtl = Vec::new();
        write_mtl(&mut mtl, &fc).unwrap();
        assert_eq!(String::from_utf8(mtl).unwrap().matches("newmtl ").count(), mesh.num_faces().div_ceil(7));
    }
}
