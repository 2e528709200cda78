//! VTK legacy files (`.vtk`, `# vtk DataFile Version 2.0`–`5.1`), ASCII and BINARY.
//!
//! Reads `DATASET UNSTRUCTURED_GRID` (`POINTS`, `CELLS`, `CELL_TYPES`) and `DATASET POLYDATA`
//! (`POINTS`, `POLYGONS`, `TRIANGLE_STRIPS`; `VERTICES` and `LINES` are skipped), with
//! `POINTS` of any numeric type, cells in the classic `CELLS n size` layout or the 5.1
//! `CELLS n+1 m` + `OFFSETS` / `CONNECTIVITY` layout. Cell types: triangle (5), triangle strip
//! (6, split into triangles), polygon (7, with 3 or 4 corners), pixel (8, reordered to a quad),
//! quad (9), tetra (10), voxel (11, reordered to a hexahedron), hexahedron (12); vertices and
//! lines (1–4) are skipped; any other type is an unsupported-error naming it. Element labels
//! come from the first single-component integer array of `CELL_DATA` (a `SCALARS` or a `FIELD`
//! array, whatever its name — `label`, `material`, `MaterialIds`, `gmsh:physical` …); without
//! one every label is 0. `POINT_DATA` and other attributes are parsed only to be skipped.
//! Binary data are big-endian as the format requires; `vtkIdType` and `long` are read as
//! 64-bit. Errors give the line (ASCII) or the byte offset (BINARY).
//!
//! [`write`] writes version 3.0 ASCII, [`write_binary`] the same structure in BINARY:
//! `UNSTRUCTURED_GRID`, `POINTS n double`, classic `CELLS`, `CELL_TYPES` and
//! `CELL_DATA` with `SCALARS label int 1`, cells in [`CellMesh`] block order (triangles,
//! quads, tetrahedra, hexahedra).
//!
//! A small cursor is used here instead of the shared text tokenizer because binary blocks
//! follow text keyword lines and the cursor must jump over them.

use std::io::Write;

use crate::CellMesh;
use crate::error::{GeometryError, Location, Result};
use crate::io::text::truncate;

const FORMAT: &str = "VTK";

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum DataType {
    U8,
    I8,
    U16,
    I16,
    U32,
    I32,
    U64,
    I64,
    F32,
    F64,
}

impl DataType {
    fn parse(name: &str) -> Option<DataType> {
        Some(match name.to_ascii_lowercase().as_str() {
            "unsigned_char" | "vtktypeuint8" => DataType::U8,
            "char" | "signed_char" | "vtktypeint8" => DataType::I8,
            "unsigned_short" | "vtktypeuint16" => DataType::U16,
            "short" | "vtktypeint16" => DataType::I16,
            "unsigned_int" | "vtktypeuint32" => DataType::U32,
            "int" | "vtktypeint32" => DataType::I32,
            "unsigned_long" | "unsigned_long_long" | "vtktypeuint64" => DataType::U64,
            "long" | "long_long" | "vtkidtype" | "vtktypeint64" => DataType::I64,
            "float" | "vtktypefloat32" => DataType::F32,
            "double" | "vtktypefloat64" => DataType::F64,
            _ => return None,
        })
    }
    fn size(self) -> usize {
        match self {
            DataType::U8 | DataType::I8 => 1,
            DataType::U16 | DataType::I16 => 2,
            DataType::U32 | DataType::I32 | DataType::F32 => 4,
            DataType::U64 | DataType::I64 | DataType::F64 => 8,
        }
    }
    fn is_integer(self) -> bool {
        !matches!(self, DataType::F32 | DataType::F64)
    }
}

/// Cursor over text keyword lines and ASCII or binary data blocks.
struct Cursor<'a> {
    b: &'a [u8],
    pos: usize,
    line: usize,
    binary: bool,
}

impl<'a> Cursor<'a> {
    fn err(&self, msg: impl Into<String>) -> GeometryError {
        let loc = if self.binary { Location::Byte(self.pos as u64) } else { Location::Line(self.line) };
        GeometryError::parse(FORMAT, loc, msg)
    }

    fn skip_space(&mut self) {
        while let Some(&c) = self.b.get(self.pos) {
            if c == b'\n' {
                self.line += 1;
            } else if !c.is_ascii_whitespace() {
                break;
            }
            self.pos += 1;
        }
    }

    fn token(&mut self) -> Option<&'a str> {
        self.skip_space();
        let start = self.pos;
        while self.pos < self.b.len() && !self.b[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        (start < self.pos).then(|| std::str::from_utf8(&self.b[start..self.pos]).unwrap_or("\u{fffd}"))
    }

    fn expect(&mut self, what: &str) -> Result<&'a str> {
        self.token().ok_or_else(|| self.err(format!("unexpected end of file, expected {what}")))
    }

    fn peek(&mut self) -> Option<&'a str> {
        let (pos, line) = (self.pos, self.line);
        let t = self.token();
        (self.pos, self.line) = (pos, line);
        t
    }

    fn count(&mut self, what: &str) -> Result<usize> {
        let t = self.expect(what)?;
        t.parse::<usize>().map_err(|_| self.err(format!("expected {what}, found '{}'", truncate(t))))
    }

    fn data_type(&mut self) -> Result<DataType> {
        let t = self.expect("a data type")?;
        DataType::parse(t).ok_or_else(|| {
            if t.eq_ignore_ascii_case("bit") {
                GeometryError::Unsupported("VTK arrays of type 'bit'".into())
            } else {
                self.err(format!("unknown data type '{}'", truncate(t)))
            }
        })
    }

    /// A whole line (trimmed), advancing past it.
    fn line_text(&mut self) -> &'a str {
        let start = self.pos;
        while self.pos < self.b.len() && self.b[self.pos] != b'\n' {
            self.pos += 1;
        }
        let s = std::str::from_utf8(&self.b[start..self.pos]).unwrap_or("");
        if self.pos < self.b.len() {
            self.pos += 1;
            self.line += 1;
        }
        s.trim()
    }

    /// After a keyword line in a binary file, the data start right after its newline.
    fn start_block(&mut self) {
        if self.binary {
            let _ = self.line_text();
        }
    }

    /// `count` values of type `t`, as f64.
    fn values(&mut self, count: usize, t: DataType, what: &str) -> Result<Vec<f64>> {
        self.start_block();
        if self.binary {
            let need = count.checked_mul(t.size()).filter(|&n| n <= self.b.len() - self.pos).ok_or_else(|| {
                self.err(format!(
                    "binary {what} need {count} × {} bytes but only {} remain",
                    t.size(),
                    self.b.len() - self.pos
                ))
            })?;
            let bytes = &self.b[self.pos..self.pos + need];
            self.pos += need;
            macro_rules! dec {
                ($ty:ty) => {
                    bytes
                        .chunks_exact(std::mem::size_of::<$ty>())
                        .map(|c| {
                            let mut a = [0u8; std::mem::size_of::<$ty>()];
                            a.copy_from_slice(c);
                            <$ty>::from_be_bytes(a) as f64
                        })
                        .collect()
                };
            }
            Ok(match t {
                DataType::U8 => dec!(u8),
                DataType::I8 => dec!(i8),
                DataType::U16 => dec!(u16),
                DataType::I16 => dec!(i16),
                DataType::U32 => dec!(u32),
                DataType::I32 => dec!(i32),
                DataType::U64 => dec!(u64),
                DataType::I64 => dec!(i64),
                DataType::F32 => dec!(f32),
                DataType::F64 => dec!(f64),
            })
        } else {
            // Each ASCII value takes at least two bytes (digit and separator), which bounds
            // the allocation by the file rather than by the declared count.
            let mut out = Vec::with_capacity(count.min((self.b.len() - self.pos).div_ceil(2)));
            for _ in 0..count {
                let tok = self.expect(what)?;
                let v = tok
                    .parse::<f64>()
                    .map_err(|_| self.err(format!("expected a number in {what}, found '{}'", truncate(tok))))?;
                out.push(v);
            }
            Ok(out)
        }
    }

    /// `count` integer values (e.g. connectivity) of type `t`.
    fn ints(&mut self, count: usize, t: DataType, what: &str) -> Result<Vec<i64>> {
        let line = self.line;
        let v = self.values(count, t, what)?;
        v.into_iter()
            .map(|x| {
                if x.fract() == 0.0 && x.abs() < 9.0e15 {
                    Ok(x as i64)
                } else {
                    let loc = if self.binary { Location::Byte(self.pos as u64) } else { Location::Line(line) };
                    Err(GeometryError::parse(FORMAT, loc, format!("{what} must be integers, found {x}")))
                }
            })
            .collect()
    }
}

/// A block of cells: flat connectivity plus the start of each cell.
#[derive(Default)]
struct Cells {
    conn: Vec<i64>,
    /// `offsets[i]..offsets[i+1]` are the ids of cell i.
    offsets: Vec<usize>,
}

impl Cells {
    fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }
    fn cell(&self, i: usize) -> &[i64] {
        &self.conn[self.offsets[i]..self.offsets[i + 1]]
    }
}

/// Reads `CELLS`-like sections in either layout; the keyword has been consumed.
fn read_cells(c: &mut Cursor, keyword: &str) -> Result<Cells> {
    let a = c.count(&format!("the {keyword} count"))?;
    let b = c.count(&format!("the {keyword} size"))?;
    if c.peek().is_some_and(|t| t.eq_ignore_ascii_case("OFFSETS")) {
        // 5.1 layout: a = number of offsets (cells + 1), b = connectivity length.
        c.token();
        let t = c.data_type()?;
        let offs = c.ints(a, t, "OFFSETS")?;
        let kw = c.expect("CONNECTIVITY")?;
        if !kw.eq_ignore_ascii_case("CONNECTIVITY") {
            return Err(c.err(format!("expected CONNECTIVITY, found '{}'", truncate(kw))));
        }
        let t = c.data_type()?;
        let conn = c.ints(b, t, "CONNECTIVITY")?;
        let mut offsets = Vec::with_capacity(offs.len());
        let mut prev = 0usize;
        for (i, &o) in offs.iter().enumerate() {
            let o = usize::try_from(o).ok().filter(|&o| o >= prev && o <= conn.len() && (i > 0 || o == 0));
            let Some(o) = o else {
                return Err(
                    c.err(format!("OFFSETS[{i}] is not a non-decreasing index into CONNECTIVITY starting at 0"))
                );
            };
            offsets.push(o);
            prev = o;
        }
        if a == 0 {
            offsets.push(0);
        }
        Ok(Cells { conn, offsets })
    } else {
        let line = c.line;
        let flat = c.ints(b, DataType::I32, keyword)?;
        let mut offsets = Vec::with_capacity(a.min(flat.len()) + 1);
        let mut conn = Vec::with_capacity(flat.len());
        let mut i = 0;
        offsets.push(0);
        for cell in 0..a {
            let k = flat.get(i).and_then(|&k| usize::try_from(k).ok()).filter(|&k| k < flat.len() - i);
            let Some(k) = k else {
                let loc = if c.binary { Location::Byte(c.pos as u64) } else { Location::Line(line) };
                return Err(GeometryError::parse(
                    FORMAT,
                    loc,
                    format!("{keyword}: cell {cell} runs past the {b} declared values"),
                ));
            };
            conn.extend_from_slice(&flat[i + 1..i + 1 + k]);
            offsets.push(conn.len());
            i += 1 + k;
        }
        if i != flat.len() {
            let loc = if c.binary { Location::Byte(c.pos as u64) } else { Location::Line(line) };
            return Err(GeometryError::parse(
                FORMAT,
                loc,
                format!("{keyword}: {a} cells use {i} of the {b} declared values"),
            ));
        }
        Ok(Cells { conn, offsets })
    }
}

/// An attribute section (`POINT_DATA` / `CELL_DATA` content) or a `FIELD`, skipping what is
/// not a cell label array. Returns a label array when `want` and one is found.
fn read_attribute(c: &mut Cursor, keyword: &str, n: usize, want: bool) -> Result<Option<Vec<f64>>> {
    let upper = keyword.to_ascii_uppercase();
    match upper.as_str() {
        "SCALARS" => {
            c.expect("a SCALARS name")?;
            let t = c.data_type()?;
            // The component count is optional; it is a number if present.
            let ncomp = match c.peek() {
                Some(tok) if tok.parse::<usize>().is_ok() => c.count("a component count")?,
                _ => 1,
            };
            if c.peek().is_some_and(|t| t.eq_ignore_ascii_case("LOOKUP_TABLE")) {
                c.token();
                c.expect("a lookup table name")?;
            }
            let total = n.checked_mul(ncomp).ok_or_else(|| c.err("SCALARS size overflows"))?;
            let v = c.values(total, t, "SCALARS")?;
            Ok((want && ncomp == 1 && t.is_integer()).then_some(v))
        }
        "COLOR_SCALARS" => {
            c.expect("a COLOR_SCALARS name")?;
            let k = c.count("a component count")?;
            let total = n.checked_mul(k).ok_or_else(|| c.err("COLOR_SCALARS size overflows"))?;
            c.values(total, if c.binary { DataType::U8 } else { DataType::F32 }, "COLOR_SCALARS")?;
            Ok(None)
        }
        "LOOKUP_TABLE" => {
            c.expect("a lookup table name")?;
            let k = c.count("a lookup table size")?;
            let total = k.checked_mul(4).ok_or_else(|| c.err("LOOKUP_TABLE size overflows"))?;
            c.values(total, if c.binary { DataType::U8 } else { DataType::F32 }, "LOOKUP_TABLE")?;
            Ok(None)
        }
        "VECTORS" | "NORMALS" | "TENSORS" => {
            c.expect("a name")?;
            let t = c.data_type()?;
            let k = if upper == "TENSORS" { 9 } else { 3 };
            let total = n.checked_mul(k).ok_or_else(|| c.err("attribute size overflows"))?;
            c.values(total, t, keyword)?;
            Ok(None)
        }
        "TEXTURE_COORDINATES" => {
            c.expect("a name")?;
            let k = c.count("a dimension")?;
            let t = c.data_type()?;
            let total = n.checked_mul(k).ok_or_else(|| c.err("attribute size overflows"))?;
            c.values(total, t, keyword)?;
            Ok(None)
        }
        "FIELD" => {
            c.expect("a FIELD name")?;
            let arrays = c.count("an array count")?;
            let mut found = None;
            for _ in 0..arrays {
                skip_metadata(c);
                c.expect("an array name")?;
                let ncomp = c.count("a component count")?;
                let ntuples = c.count("a tuple count")?;
                let t = c.data_type()?;
                let total = ncomp.checked_mul(ntuples).ok_or_else(|| c.err("FIELD array size overflows"))?;
                let v = c.values(total, t, "FIELD array")?;
                if want && found.is_none() && ncomp == 1 && ntuples == n && t.is_integer() {
                    found = Some(v);
                }
            }
            skip_metadata(c);
            Ok(found)
        }
        _ => Err(c.err(format!("unknown keyword '{}'", truncate(keyword)))),
    }
}

/// VTK 5 writes `METADATA` blocks after arrays, ended by an empty line.
fn skip_metadata(c: &mut Cursor) {
    if c.peek().is_some_and(|t| t.eq_ignore_ascii_case("METADATA")) {
        c.token();
        let _ = c.line_text();
        while c.pos < c.b.len() {
            if c.line_text().is_empty() {
                break;
            }
        }
    }
}

fn cell_type_name(t: i64) -> String {
    let name = match t {
        13 => "wedge",
        14 => "pyramid",
        15 => "pentagonal prism",
        16 => "hexagonal prism",
        21 => "quadratic edge",
        22 => "quadratic triangle",
        23 => "quadratic quad",
        24 => "quadratic tetra",
        25 => "quadratic hexahedron",
        42 => "polyhedron",
        _ => "",
    };
    if name.is_empty() { format!("VTK cell type {t}") } else { format!("VTK cell type {t} ({name})") }
}

/// Parses the bytes of a file.
pub fn read(bytes: &[u8]) -> Result<CellMesh> {
    if bytes.is_empty() {
        return Err(GeometryError::parse(FORMAT, Location::File, "empty file"));
    }
    let mut c = Cursor { b: bytes, pos: 0, line: 1, binary: false };
    let first = c.line_text();
    let lower = first.to_ascii_lowercase();
    let Some(version) = lower.strip_prefix("# vtk datafile version") else {
        return Err(GeometryError::parse(FORMAT, Location::Line(1), "missing '# vtk DataFile Version' line"));
    };
    match version.trim().split('.').next().and_then(|m| m.parse::<u32>().ok()) {
        Some(1..=5) => {}
        _ => {
            return Err(GeometryError::Unsupported(format!("VTK legacy version '{}'", truncate(version.trim()))));
        }
    }
    c.line_text(); // title
    let mode = c.line_text();
    c.binary = if mode.eq_ignore_ascii_case("binary") {
        true
    } else if mode.eq_ignore_ascii_case("ascii") {
        false
    } else {
        return Err(GeometryError::parse(
            FORMAT,
            Location::Line(3),
            format!("expected ASCII or BINARY, found '{}'", truncate(mode)),
        ));
    };
    let kw = c.expect("DATASET")?;
    if !kw.eq_ignore_ascii_case("DATASET") {
        return Err(c.err(format!("expected DATASET, found '{}'", truncate(kw))));
    }
    let kind = c.expect("a dataset type")?.to_ascii_uppercase();
    let unstructured = match kind.as_str() {
        "UNSTRUCTURED_GRID" => true,
        "POLYDATA" => false,
        other => {
            return Err(GeometryError::Unsupported(format!(
                "VTK DATASET {other} (only UNSTRUCTURED_GRID and POLYDATA)"
            )));
        }
    };

    let mut points: Option<Vec<f64>> = None;
    let mut cells: Option<Cells> = None;
    let mut types: Option<(Vec<i64>, usize)> = None;
    // POLYDATA sections in CELL_DATA order: vertices, lines, polygons, strips.
    let mut poly: [Option<Cells>; 4] = [None, None, None, None];
    let mut labels: Option<Vec<f64>> = None;
    let mut cell_data: Option<usize> = None;
    // Attribute context: number of tuples and whether it is cell data.
    let mut ctx: Option<(usize, bool)> = None;

    while let Some(kw) = c.token() {
        let upper = kw.to_ascii_uppercase();
        match upper.as_str() {
            "POINTS" => {
                let n = c.count("the point count")?;
                let t = c.data_type()?;
                let total = n.checked_mul(3).ok_or_else(|| c.err("point count overflows"))?;
                points = Some(c.values(total, t, "POINTS")?);
            }
            "CELLS" if unstructured => cells = Some(read_cells(&mut c, "CELLS")?),
            "CELL_TYPES" if unstructured => {
                let line = c.line;
                let n = c.count("the cell type count")?;
                types = Some((c.ints(n, DataType::I32, "CELL_TYPES")?, line));
            }
            "VERTICES" | "LINES" | "POLYGONS" | "TRIANGLE_STRIPS" if !unstructured => {
                let slot = match upper.as_str() {
                    "VERTICES" => 0,
                    "LINES" => 1,
                    "POLYGONS" => 2,
                    _ => 3,
                };
                poly[slot] = Some(read_cells(&mut c, &upper)?);
            }
            "CELL_DATA" => {
                let n = c.count("the cell data count")?;
                cell_data = Some(n);
                ctx = Some((n, true));
            }
            "POINT_DATA" => {
                let n = c.count("the point data count")?;
                ctx = Some((n, false));
            }
            "METADATA" => {
                // Rewind one token so that the METADATA skipper sees it.
                c.pos -= kw.len();
                skip_metadata(&mut c);
            }
            "FIELD" if ctx.is_none() => {
                // Dataset-level field data: one tuple per array, nothing to keep.
                read_attribute(&mut c, kw, usize::MAX, false)?;
            }
            _ => {
                let Some((n, is_cell)) = ctx else {
                    return Err(c.err(format!("unknown or misplaced keyword '{}'", truncate(kw))));
                };
                let want = is_cell && labels.is_none();
                if let Some(v) = read_attribute(&mut c, kw, n, want)? {
                    labels = Some(v);
                }
            }
        }
    }

    let points = points.ok_or_else(|| GeometryError::parse(FORMAT, Location::File, "no POINTS section"))?;
    let np = points.len() / 3;
    let mut mesh =
        CellMesh { positions: points.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect(), ..Default::default() };

    // (cell type, ids, global cell index) for every cell.
    let mut total_cells = 0usize;
    let add = |mesh: &mut CellMesh, t: i64, ids: &[i64], global: usize| -> Result<()> {
        let mut v = Vec::with_capacity(ids.len());
        for &id in ids {
            match u32::try_from(id).ok().filter(|&i| (i as usize) < np) {
                Some(i) => v.push(i),
                None => {
                    return Err(GeometryError::parse(
                        FORMAT,
                        Location::File,
                        format!("cell {global} references point {id}, but there are {np} points"),
                    ));
                }
            }
        }
        let expect = |k: usize| -> Result<()> {
            if v.len() == k {
                Ok(())
            } else {
                Err(GeometryError::parse(
                    FORMAT,
                    Location::File,
                    format!("cell {global} ({}) has {} points, expected {k}", cell_type_name(t), v.len()),
                ))
            }
        };
        match t {
            1..=4 => {}
            5 => {
                expect(3)?;
                mesh.triangles.push([v[0], v[1], v[2]]);
                mesh.triangle_labels.push(global as i32);
            }
            6 => {
                if v.len() < 3 {
                    return Err(GeometryError::parse(
                        FORMAT,
                        Location::File,
                        format!("triangle strip {global} has {} points", v.len()),
                    ));
                }
                for k in 0..v.len() - 2 {
                    // Every other triangle of a strip is reversed to keep one orientation.
                    let tri = if k % 2 == 0 { [v[k], v[k + 1], v[k + 2]] } else { [v[k + 1], v[k], v[k + 2]] };
                    mesh.triangles.push(tri);
                    mesh.triangle_labels.push(global as i32);
                }
            }
            7 => match v.len() {
                3 => {
                    mesh.triangles.push([v[0], v[1], v[2]]);
                    mesh.triangle_labels.push(global as i32);
                }
                4 => {
                    mesh.quads.push([v[0], v[1], v[2], v[3]]);
                    mesh.quad_labels.push(global as i32);
                }
                k => {
                    return Err(GeometryError::Unsupported(format!(
                        "VTK polygon with {k} corners (cell {global}); only triangles and quads"
                    )));
                }
            },
            8 => {
                expect(4)?;
                mesh.quads.push([v[0], v[1], v[3], v[2]]);
                mesh.quad_labels.push(global as i32);
            }
            9 => {
                expect(4)?;
                mesh.quads.push([v[0], v[1], v[2], v[3]]);
                mesh.quad_labels.push(global as i32);
            }
            10 => {
                expect(4)?;
                mesh.tets.push([v[0], v[1], v[2], v[3]]);
                mesh.tet_labels.push(global as i32);
            }
            11 => {
                expect(8)?;
                mesh.hexes.push([v[0], v[1], v[3], v[2], v[4], v[5], v[7], v[6]]);
                mesh.hex_labels.push(global as i32);
            }
            12 => {
                expect(8)?;
                mesh.hexes.push([v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7]]);
                mesh.hex_labels.push(global as i32);
            }
            other => {
                return Err(GeometryError::Unsupported(format!("{} (cell {global})", cell_type_name(other))));
            }
        }
        Ok(())
    };

    if unstructured {
        let cells = cells.unwrap_or_default();
        let (types, tline) = types.unwrap_or_default();
        if types.len() != cells.len() {
            return Err(GeometryError::parse(
                FORMAT,
                Location::Line(tline),
                format!("{} CELL_TYPES for {} CELLS", types.len(), cells.len()),
            ));
        }
        for (i, &t) in types.iter().enumerate() {
            add(&mut mesh, t, cells.cell(i), i)?;
        }
        total_cells = cells.len();
    } else {
        for (slot, block) in poly.iter().enumerate() {
            let Some(block) = block else { continue };
            for i in 0..block.len() {
                let t = match slot {
                    2 => 7,
                    3 => 6,
                    _ => 1,
                };
                add(&mut mesh, t, block.cell(i), total_cells + i)?;
            }
            total_cells += block.len();
        }
    }

    if labels.as_ref().is_some_and(|l| l.len() != total_cells) {
        labels = None;
    }
    // Labels were filled with global cell indices; map them through the label array.
    let lookup = |g: &mut i32| -> Result<()> {
        let v = match &labels {
            Some(l) => l[*g as usize],
            None => 0.0,
        };
        *g = if v >= i32::MIN as f64 && v <= i32::MAX as f64 {
            v as i32
        } else {
            return Err(GeometryError::parse(
                FORMAT,
                Location::File,
                format!("cell label {v} does not fit a 32-bit integer"),
            ));
        };
        Ok(())
    };
    if total_cells > i32::MAX as usize {
        return Err(GeometryError::parse(FORMAT, Location::File, "too many cells"));
    }
    if let Some(n) = cell_data
        && n != total_cells
    {
        return Err(GeometryError::parse(FORMAT, Location::File, format!("CELL_DATA {n} for {total_cells} cells")));
    }
    for l in mesh
        .triangle_labels
        .iter_mut()
        .chain(&mut mesh.quad_labels)
        .chain(&mut mesh.tet_labels)
        .chain(&mut mesh.hex_labels)
    {
        lookup(l)?;
    }
    Ok(mesh)
}

fn cells_in_order(mesh: &CellMesh) -> impl Iterator<Item = (u8, &[u32], i32)> {
    let t = mesh.triangles.iter().zip(&mesh.triangle_labels).map(|(c, &l)| (5u8, &c[..], l));
    let q = mesh.quads.iter().zip(&mesh.quad_labels).map(|(c, &l)| (9u8, &c[..], l));
    let e = mesh.tets.iter().zip(&mesh.tet_labels).map(|(c, &l)| (10u8, &c[..], l));
    let h = mesh.hexes.iter().zip(&mesh.hex_labels).map(|(c, &l)| (12u8, &c[..], l));
    t.chain(q).chain(e).chain(h)
}

fn check_mesh(mesh: &CellMesh) -> std::io::Result<()> {
    let invalid = |m: String| std::io::Error::new(std::io::ErrorKind::InvalidInput, m);
    if mesh.triangle_labels.len() != mesh.triangles.len()
        || mesh.quad_labels.len() != mesh.quads.len()
        || mesh.tet_labels.len() != mesh.tets.len()
        || mesh.hex_labels.len() != mesh.hexes.len()
    {
        return Err(invalid("label count does not match element count".into()));
    }
    if mesh.positions.len() > i32::MAX as usize {
        return Err(invalid("more vertices than VTK's 32-bit cell indices can address".into()));
    }
    Ok(())
}

/// An integer array written after the labels: its name (one word, not `label`) and one value
/// per cell — in the file's block order: triangles, quads, tetrahedra, hexahedra — or per
/// point.
pub type IntArray<'a> = (&'a str, &'a [i32]);

fn write_impl(
    w: &mut dyn Write,
    mesh: &CellMesh,
    binary: bool,
    cell_arrays: &[IntArray],
    point_arrays: &[IntArray],
) -> std::io::Result<()> {
    check_mesh(mesh)?;
    let invalid = |m: String| std::io::Error::new(std::io::ErrorKind::InvalidInput, m);
    for (name, values, want) in cell_arrays
        .iter()
        .map(|&(n, v)| (n, v, mesh.num_cells()))
        .chain(point_arrays.iter().map(|&(n, v)| (n, v, mesh.positions.len())))
    {
        if name.is_empty() || name.chars().any(char::is_whitespace) || name == "label" {
            return Err(invalid(format!("VTK array name '{name}' must be one word other than 'label'")));
        }
        if values.len() != want {
            return Err(invalid(format!("VTK array '{name}' has {} values for {want}", values.len())));
        }
    }
    let n = mesh.num_cells();
    let size: usize = cells_in_order(mesh).map(|(_, c, _)| c.len() + 1).sum();
    writeln!(w, "# vtk DataFile Version 3.0")?;
    writeln!(w, "cvtmesh")?;
    writeln!(w, "{}", if binary { "BINARY" } else { "ASCII" })?;
    writeln!(w, "DATASET UNSTRUCTURED_GRID")?;
    writeln!(w, "POINTS {} double", mesh.positions.len())?;
    for p in &mesh.positions {
        if binary {
            for x in p {
                w.write_all(&x.to_be_bytes())?;
            }
        } else {
            writeln!(w, "{} {} {}", p[0], p[1], p[2])?;
        }
    }
    if binary {
        writeln!(w)?;
    }
    writeln!(w, "CELLS {n} {size}")?;
    for (_, c, _) in cells_in_order(mesh) {
        if binary {
            w.write_all(&(c.len() as i32).to_be_bytes())?;
            for &v in c {
                w.write_all(&(v as i32).to_be_bytes())?;
            }
        } else {
            write!(w, "{}", c.len())?;
            for v in c {
                write!(w, " {v}")?;
            }
            writeln!(w)?;
        }
    }
    if binary {
        writeln!(w)?;
    }
    writeln!(w, "CELL_TYPES {n}")?;
    for (t, _, _) in cells_in_order(mesh) {
        if binary {
            w.write_all(&(t as i32).to_be_bytes())?;
        } else {
            writeln!(w, "{t}")?;
        }
    }
    if binary {
        writeln!(w)?;
    }
    writeln!(w, "CELL_DATA {n}")?;
    writeln!(w, "SCALARS label int 1")?;
    writeln!(w, "LOOKUP_TABLE default")?;
    let labels: Vec<i32> = cells_in_order(mesh).map(|(_, _, l)| l).collect();
    write_ints(w, &labels, binary)?;
    for (name, values) in cell_arrays {
        writeln!(w, "SCALARS {name} int 1")?;
        writeln!(w, "LOOKUP_TABLE default")?;
        write_ints(w, values, binary)?;
    }
    if !point_arrays.is_empty() {
        writeln!(w, "POINT_DATA {}", mesh.positions.len())?;
        for (name, values) in point_arrays {
            writeln!(w, "SCALARS {name} int 1")?;
            writeln!(w, "LOOKUP_TABLE default")?;
            write_ints(w, values, binary)?;
        }
    }
    w.flush()
}

fn write_ints(w: &mut dyn Write, values: &[i32], binary: bool) -> std::io::Result<()> {
    for l in values {
        if binary {
            w.write_all(&l.to_be_bytes())?;
        } else {
            writeln!(w, "{l}")?;
        }
    }
    if binary {
        writeln!(w)?;
    }
    Ok(())
}

/// Writes the mesh with element labels (ASCII).
pub fn write(w: &mut dyn Write, mesh: &CellMesh) -> std::io::Result<()> {
    write_impl(w, mesh, false, &[], &[])
}

/// Writes the mesh with element labels and more integer arrays per cell (after the labels, so
/// the labels stay the first) and per point (ASCII).
pub fn write_with_arrays(
    w: &mut dyn Write,
    mesh: &CellMesh,
    cell_arrays: &[IntArray],
    point_arrays: &[IntArray],
) -> std::io::Result<()> {
    write_impl(w, mesh, false, cell_arrays, point_arrays)
}

/// Writes the mesh with element labels in legacy BINARY (big-endian).
pub fn write_binary(w: &mut dyn Write, mesh: &CellMesh) -> std::io::Result<()> {
    write_impl(w, mesh, true, &[], &[])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polydata_and_new_layout() {
        let s = b"# vtk DataFile Version 5.1\nt\nASCII\nDATASET POLYDATA\nPOINTS 4 float\n0 0 0 1 0 0 1 1 0 0 1 0\n\
POLYGONS 3 7\nOFFSETS vtktypeint64\n0 3 7\nCONNECTIVITY vtktypeint64\n0 1 2 0 1 2 3\n\
CELL_DATA 2\nFIELD FieldData 2\nnames 1 2 float\n0.5 1.5\nMaterialIds 1 2 int\n4 7\n";
        let m = read(s).expect("read");
        assert_eq!(m.triangles, vec![[0, 1, 2]]);
        assert_eq!(m.quads, vec![[0, 1, 2, 3]]);
        assert_eq!(m.triangle_labels, vec![4]);
        assert_eq!(m.quad_labels, vec![7]);
    }

    #[test]
    fn unknown_cell_type_is_unsupported() {
        let s = b"# vtk DataFile Version 2.0\nt\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 6 double\n0 0 0 1 0 0 0 1 0 0 0 1 1 0 1 0 1 1\nCELLS 1 7\n6 0 1 2 3 4 5\nCELL_TYPES 1\n13\n";
        match read(s) {
            Err(GeometryError::Unsupported(m)) => {
                assert!(m.contains("13") && m.contains("wedge"), "{m}")
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn bad_number_names_line() {
        let s = b"# vtk DataFile Version 3.0\nt\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 1 double\n0 0\nx\n";
        assert!(matches!(read(s), Err(GeometryError::Parse { location: Location::Line(7), .. })));
    }

    #[test]
    fn extra_arrays_follow_the_labels_and_read_back() {
        let m = CellMesh {
            positions: (0..8).map(|i| [(i & 1) as f64, ((i >> 1) & 1) as f64, (i >> 2) as f64]).collect(),
            hexes: vec![[0, 1, 3, 2, 4, 5, 7, 6]],
            hex_labels: vec![3],
            ..Default::default()
        };
        let mut out = Vec::new();
        let hanging = [0, 1, 0, 0, 0, 0, 0, 1];
        write_with_arrays(&mut out, &m, &[("hanging_nodes", &[2])], &[("hanging", &hanging)]).expect("write");
        let text = String::from_utf8(out.clone()).expect("utf8");
        assert!(text.contains("SCALARS hanging_nodes int 1") && text.contains("POINT_DATA 8"));
        let back = read(&out).expect("read");
        assert_eq!(back.hexes, m.hexes);
        assert_eq!(back.hex_labels, vec![3]);
        let mut sink = Vec::new();
        assert!(write_with_arrays(&mut sink, &m, &[("two words", &[1])], &[]).is_err());
        assert!(write_with_arrays(&mut sink, &m, &[], &[("short", &[1])]).is_err());
    }
}
