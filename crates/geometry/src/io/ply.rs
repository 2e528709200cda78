//! Polygon File Format (PLY, Stanford), hand-written.
//!
//! Read: `ascii`, `binary_little_endian` and `binary_big_endian` 1.0; any elements and
//! properties in any order (unknown ones are skipped in every encoding, lists included);
//! scalar types `char uchar short ushort int uint float double` and their sized aliases
//! `int8 … float64`; faces from the list property `vertex_indices` (or `vertex_index`) with
//! any count and index type, polygons fan-triangulated; `comment` and `obj_info` lines.
//! Colours: `red green blue` (also `r g b` or `diffuse_*`) on the vertex or face element, as
//! integers 0–255 or floats 0–1, returned by [`read_coloured`].
//! Errors name the header or ASCII-body line, or the byte offset in a binary body.
//!
//! Write: [`write`] is binary little-endian, [`write_ascii`] ASCII. Positions are stored as
//! `double` so a binary round trip is exact; indices as `list uchar uint`; colours as `uchar`.

use std::io::Write;

use crate::error::{GeometryError, Location, Result};
use crate::io::Colours;
use crate::io::text::{Tokens, truncate};
use crate::trimesh::TriMesh;

const FORMAT: &str = "PLY";

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn from_name(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn is_float(self) -> bool {
        matches!(self, Scalar::F32 | Scalar::F64)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Debug, Clone)]
struct Property {
    name: String,
    kind: Kind,
}

#[derive(Debug, Clone)]
struct Element {
    name: String,
    count: u64,
    props: Vec<Property>,
    /// Header line of the `element` statement, for errors about its properties.
    line: usize,
}

impl Element {
    fn find(&self, names: &[&str]) -> Option<usize> {
        names.iter().find_map(|n| self.props.iter().position(|p| p.name == *n))
    }

    fn scalar(&self, names: &[&str]) -> Option<(usize, Scalar)> {
        let i = self.find(names)?;
        match self.props[i].kind {
            Kind::Scalar(s) => Some((i, s)),
            Kind::List { .. } => None,
        }
    }

    fn colour(&self) -> Option<[(usize, Scalar); 3]> {
        Some([
            self.scalar(&["red", "r", "diffuse_red"])?,
            self.scalar(&["green", "g", "diffuse_green"])?,
            self.scalar(&["blue", "b", "diffuse_blue"])?,
        ])
    }

    /// Smallest number of bytes (binary) or tokens (ASCII) one item can occupy.
    fn min_item_size(&self) -> usize {
        self.props
            .iter()
            .map(|p| match p.kind {
                Kind::Scalar(s) => s.size(),
                Kind::List { count, .. } => count.size(),
            })
            .sum::<usize>()
            .max(1)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Encoding {
    Ascii,
    Little,
    Big,
}

struct Header {
    encoding: Encoding,
    elements: Vec<Element>,
}

/// Parses PLY bytes (polygons fan-triangulated; colours dropped).
pub fn read(bytes: &[u8]) -> Result<TriMesh> {
    read_coloured(bytes).map(|(mesh, _)| mesh)
}

/// Parses PLY bytes with their colours: per-vertex when the vertex element has
/// `red green blue`, else per-face (one colour per triangle, repeated over a fan-triangulated
/// polygon) when the face element has them, else [`Colours::None`].
pub fn read_coloured(bytes: &[u8]) -> Result<(TriMesh, Colours)> {
    read_with_scalars(bytes).map(|(mesh, colours, _)| (mesh, colours))
}

/// A named per-vertex property: one value per vertex.
pub type VertexScalar = (String, Vec<f64>);

/// Parses PLY bytes with their colours and every other scalar property of the vertex element
/// (name, one value per vertex), in header order.
pub fn read_with_scalars(bytes: &[u8]) -> Result<(TriMesh, Colours, Vec<VertexScalar>)> {
    if bytes.is_empty() {
        return Err(GeometryError::parse(FORMAT, Location::File, "empty file"));
    }
    let mut t = Tokens::new(bytes, FORMAT, false);
    let header = parse_header(&mut t, bytes.len())?;
    let body_start = t.offset();
    let mut out = Collected::default();
    match header.encoding {
        Encoding::Ascii => {
            let mut src = AsciiSource { t };
            read_body(&mut src, &header, &mut out)?;
        }
        enc => {
            let mut src = BinarySource { bytes, pos: body_start, big: enc == Encoding::Big };
            read_body(&mut src, &header, &mut out)?;
        }
    }
    if !out.saw_vertex {
        return Err(GeometryError::parse(FORMAT, Location::File, "no 'vertex' element"));
    }
    if !out.saw_face {
        return Err(GeometryError::parse(FORMAT, Location::File, "no 'face' element"));
    }
    let colours = if let Some(c) = out.vertex_colours {
        Colours::PerVertex(c)
    } else if let Some(c) = out.face_colours {
        Colours::PerFace(c)
    } else {
        Colours::None
    };
    Ok((TriMesh::new(out.positions, out.triangles), colours, out.vertex_scalars))
}

fn parse_header(t: &mut Tokens<'_>, len: usize) -> Result<Header> {
    let magic = t.rest_of_line().trim();
    if magic != "ply" {
        return Err(GeometryError::parse(
            FORMAT,
            Location::Line(1),
            format!("expected 'ply' on the first line, found '{}'", truncate(magic)),
        ));
    }
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        if t.offset() >= len {
            return Err(t.error("header ends without 'end_header'"));
        }
        let line = t.line();
        let err = |m: String| GeometryError::parse(FORMAT, Location::Line(line), m);
        let text = t.rest_of_line();
        let words: Vec<&str> = text.split_whitespace().collect();
        match words.as_slice() {
            [] => {}
            ["comment" | "obj_info", ..] => {}
            ["format", enc, _version] => {
                encoding = Some(match *enc {
                    "ascii" => Encoding::Ascii,
                    "binary_little_endian" => Encoding::Little,
                    "binary_big_endian" => Encoding::Big,
                    other => return Err(err(format!("unknown format '{}'", truncate(other)))),
                });
            }
            ["element", name, count] => {
                let count = count
                    .parse::<u64>()
                    .map_err(|_| err(format!("element '{}': bad count '{}'", truncate(name), truncate(count))))?;
                elements.push(Element { name: name.to_string(), count, props: Vec::new(), line });
            }
            ["property", rest @ ..] => {
                let Some(element) = elements.last_mut() else {
                    return Err(err("'property' before any 'element'".into()));
                };
                let ty = |name: &str| {
                    Scalar::from_name(name).ok_or_else(|| err(format!("unknown property type '{}'", truncate(name))))
                };
                let property = match rest {
                    ["list", count, item, name] => {
                        Property { name: name.to_string(), kind: Kind::List { count: ty(count)?, item: ty(item)? } }
                    }
                    [scalar, name] => Property { name: name.to_string(), kind: Kind::Scalar(ty(scalar)?) },
                    _ => return Err(err(format!("malformed property line '{}'", truncate(text)))),
                };
                if matches!(property.kind, Kind::List { count: Scalar::F32 | Scalar::F64, .. }) {
                    return Err(err(format!("list '{}' has a floating-point count type", truncate(&property.name))));
                }
                element.props.push(property);
            }
            ["end_header"] => break,
            _ => return Err(err(format!("unexpected header line '{}'", truncate(text)))),
        }
    }
    let encoding = encoding.ok_or_else(|| t.error("header has no 'format' line"))?;
    for e in &elements {
        if e.name == "vertex" {
            for axis in ["x", "y", "z"] {
                if e.scalar(&[axis]).is_none() {
                    return Err(GeometryError::parse(
                        FORMAT,
                        Location::Line(e.line),
                        format!("element 'vertex' has no scalar property '{axis}'"),
                    ));
                }
            }
        }
        if e.name == "face"
            && !matches!(e.find(&["vertex_indices", "vertex_index"]).map(|i| e.props[i].kind), Some(Kind::List { .. }))
        {
            return Err(GeometryError::parse(
                FORMAT,
                Location::Line(e.line),
                "element 'face' has no list property 'vertex_indices' (or 'vertex_index')",
            ));
        }
    }
    Ok(Header { encoding, elements })
}

/// A body encoding: values come out as f64 (exact for every PLY scalar type but 64-bit
/// integers, which PLY does not have).
trait Source {
    fn value(&mut self, ty: Scalar, what: &dyn Fn() -> String) -> Result<f64>;
    /// Skips `n` scalars of one type without looking at them.
    fn skip(&mut self, ty: Scalar, n: u64, what: &dyn Fn() -> String) -> Result<()>;
    /// Bytes (binary) or bytes as an upper bound on tokens (ASCII) left.
    fn remaining(&self) -> usize;
    /// Skips a whole element of fixed-size items in one step, when the encoding allows.
    fn skip_fixed(&mut self, item_bytes: usize, count: u64, what: &dyn Fn() -> String) -> Result<bool>;
    fn error_here(&self, message: String) -> GeometryError;
}

struct AsciiSource<'a> {
    t: Tokens<'a>,
}

impl Source for AsciiSource<'_> {
    fn value(&mut self, ty: Scalar, what: &dyn Fn() -> String) -> Result<f64> {
        if self.t.at_end() {
            return Err(self.t.error(format!("unexpected end of file reading {}", what())));
        }
        let token = self.t.expect_token("a value")?;
        let v = if ty.is_float() {
            token.parse::<f64>().ok()
        } else {
            // Integers must be integers; in range for their declared type.
            token.parse::<i64>().ok().filter(|&i| integer_in_range(ty, i)).map(|i| i as f64)
        };
        v.ok_or_else(|| self.t.error(format!("{}: expected a {ty:?} value, found '{}'", what(), truncate(token))))
    }

    fn skip(&mut self, ty: Scalar, n: u64, what: &dyn Fn() -> String) -> Result<()> {
        for _ in 0..n {
            self.value(ty, what)?;
        }
        Ok(())
    }

    fn remaining(&self) -> usize {
        self.t.rest().len()
    }

    fn skip_fixed(&mut self, _item_bytes: usize, _count: u64, _what: &dyn Fn() -> String) -> Result<bool> {
        Ok(false)
    }

    fn error_here(&self, message: String) -> GeometryError {
        self.t.error(message)
    }
}

fn integer_in_range(ty: Scalar, i: i64) -> bool {
    let (lo, hi): (i64, i64) = match ty {
        Scalar::I8 => (i8::MIN.into(), i8::MAX.into()),
        Scalar::U8 => (0, u8::MAX.into()),
        Scalar::I16 => (i16::MIN.into(), i16::MAX.into()),
        Scalar::U16 => (0, u16::MAX.into()),
        Scalar::I32 => (i32::MIN.into(), i32::MAX.into()),
        Scalar::U32 => (0, u32::MAX.into()),
        Scalar::F32 | Scalar::F64 => return true,
    };
    (lo..=hi).contains(&i)
}

struct BinarySource<'a> {
    bytes: &'a [u8],
    pos: usize,
    big: bool,
}

impl BinarySource<'_> {
    fn take<const N: usize>(&mut self, what: &dyn Fn() -> String) -> Result<[u8; N]> {
        let end = self.pos.checked_add(N).filter(|&e| e <= self.bytes.len());
        let Some(end) = end else {
            return Err(self.error_here(format!("data ends while reading {}", what())));
        };
        let mut a = [0u8; N];
        a.copy_from_slice(&self.bytes[self.pos..end]);
        if self.big {
            a.reverse();
        }
        self.pos = end;
        Ok(a)
    }
}

impl Source for BinarySource<'_> {
    fn value(&mut self, ty: Scalar, what: &dyn Fn() -> String) -> Result<f64> {
        // Bytes are put in little-endian order by `take`.
        Ok(match ty {
            Scalar::I8 => f64::from(i8::from_le_bytes(self.take::<1>(what)?)),
            Scalar::U8 => f64::from(u8::from_le_bytes(self.take::<1>(what)?)),
            Scalar::I16 => f64::from(i16::from_le_bytes(self.take::<2>(what)?)),
            Scalar::U16 => f64::from(u16::from_le_bytes(self.take::<2>(what)?)),
            Scalar::I32 => f64::from(i32::from_le_bytes(self.take::<4>(what)?)),
            Scalar::U32 => f64::from(u32::from_le_bytes(self.take::<4>(what)?)),
            Scalar::F32 => f64::from(f32::from_le_bytes(self.take::<4>(what)?)),
            Scalar::F64 => f64::from_le_bytes(self.take::<8>(what)?),
        })
    }

    fn skip(&mut self, ty: Scalar, n: u64, what: &dyn Fn() -> String) -> Result<()> {
        let end = usize::try_from(n)
            .ok()
            .and_then(|n| n.checked_mul(ty.size()))
            .and_then(|b| self.pos.checked_add(b))
            .filter(|&e| e <= self.bytes.len());
        match end {
            Some(e) => {
                self.pos = e;
                Ok(())
            }
            None => Err(self.error_here(format!("data ends while reading {}", what()))),
        }
    }

    fn remaining(&self) -> usize {
        self.bytes.len() - self.pos
    }

    fn skip_fixed(&mut self, item_bytes: usize, count: u64, what: &dyn Fn() -> String) -> Result<bool> {
        self.skip(Scalar::U8, u64::try_from(item_bytes).unwrap_or(u64::MAX).saturating_mul(count), what)?;
        Ok(true)
    }

    fn error_here(&self, message: String) -> GeometryError {
        GeometryError::parse(FORMAT, Location::Byte(self.pos as u64), message)
    }
}

#[derive(Default)]
struct Collected {
    positions: Vec<[f64; 3]>,
    triangles: Vec<[u32; 3]>,
    vertex_colours: Option<Vec<[u8; 3]>>,
    face_colours: Option<Vec<[u8; 3]>>,
    vertex_scalars: Vec<(String, Vec<f64>)>,
    saw_vertex: bool,
    saw_face: bool,
}

fn colour_byte(v: f64, ty: Scalar) -> u8 {
    let v = if ty.is_float() { v * 255.0 } else { v };
    // `as` saturates and maps NaN to 0, which is what a viewer would show.
    v.round().clamp(0.0, 255.0) as u8
}

fn read_body(src: &mut dyn Source, header: &Header, out: &mut Collected) -> Result<()> {
    for e in &header.elements {
        let role = if e.name == "vertex" && !out.saw_vertex {
            out.saw_vertex = true;
            1
        } else if e.name == "face" && !out.saw_face {
            out.saw_face = true;
            2
        } else {
            0
        };
        if e.props.is_empty() || e.count == 0 {
            continue;
        }
        // Bound reservations by what the rest of the input could hold.
        let cap = e.count.min((src.remaining() / e.min_item_size()) as u64) as usize;
        match role {
            1 => read_vertices(src, e, cap, out)?,
            2 => read_faces(src, e, cap, out)?,
            _ => skip_element(src, e)?,
        }
    }
    Ok(())
}

fn read_vertices(src: &mut dyn Source, e: &Element, cap: usize, out: &mut Collected) -> Result<()> {
    let axes = [e.find(&["x"]), e.find(&["y"]), e.find(&["z"])];
    let colour = e.colour();
    out.positions.reserve(cap);
    let mut colours = colour.map(|_| Vec::with_capacity(cap));
    let mut used: Vec<usize> = axes.iter().flatten().copied().collect();
    used.extend(colour.iter().flatten().map(|&(i, _)| i));
    let extra: Vec<usize> =
        (0..e.props.len()).filter(|i| !used.contains(i) && matches!(e.props[*i].kind, Kind::Scalar(_))).collect();
    let mut scalars: Vec<Vec<f64>> = extra.iter().map(|_| Vec::with_capacity(cap)).collect();
    let mut values = vec![0.0; e.props.len()];
    for v in 0..e.count {
        read_item(src, e, v, &mut values, None, &mut Vec::new())?;
        for (s, &i) in scalars.iter_mut().zip(&extra) {
            s.push(values[i]);
        }
        let mut p = [0.0; 3];
        for (k, axis) in axes.iter().enumerate() {
            p[k] = axis.map_or(0.0, |i| values[i]);
        }
        out.positions.push(p);
        if let (Some(cs), Some(c)) = (colours.as_mut(), colour) {
            cs.push(c.map(|(i, ty)| colour_byte(values[i], ty)));
        }
    }
    out.vertex_colours = colours;
    out.vertex_scalars = extra.iter().map(|&i| e.props[i].name.clone()).zip(scalars).collect();
    Ok(())
}

fn read_faces(src: &mut dyn Source, e: &Element, cap: usize, out: &mut Collected) -> Result<()> {
    let list = e.find(&["vertex_indices", "vertex_index"]);
    let colour = e.colour();
    out.triangles.reserve(cap);
    let mut colours: Option<Vec<[u8; 3]>> = colour.map(|_| Vec::with_capacity(cap));
    let mut values = vec![0.0; e.props.len()];
    let mut polygon: Vec<u32> = Vec::new();
    for f in 0..e.count {
        polygon.clear();
        read_item(src, e, f, &mut values, list, &mut polygon)?;
        if polygon.len() < 3 {
            return Err(src.error_here(format!("face {f} has {} vertices; a face needs at least 3", polygon.len())));
        }
        let before = out.triangles.len();
        for k in 1..polygon.len() - 1 {
            out.triangles.push([polygon[0], polygon[k], polygon[k + 1]]);
        }
        if let (Some(cs), Some(c)) = (colours.as_mut(), colour) {
            let rgb = c.map(|(i, ty)| colour_byte(values[i], ty));
            cs.extend(std::iter::repeat_n(rgb, out.triangles.len() - before));
        }
    }
    out.face_colours = colours;
    Ok(())
}

/// Reads one item of `e`: scalars into `values`, the entries of list property `list` (if any)
/// into `polygon` as vertex indices; other lists are skipped unread.
fn read_item(
    src: &mut dyn Source,
    e: &Element,
    item: u64,
    values: &mut [f64],
    list: Option<usize>,
    polygon: &mut Vec<u32>,
) -> Result<()> {
    for (p, prop) in e.props.iter().enumerate() {
        let what = || format!("{} {item} property '{}'", e.name, prop.name);
        match prop.kind {
            Kind::Scalar(ty) => values[p] = src.value(ty, &what)?,
            Kind::List { count, item: ty } => {
                let n = list_count(src, count, &what)?;
                if Some(p) != list {
                    src.skip(ty, n, &what)?;
                    continue;
                }
                // n may be absurd; each entry consumes input, so the loop ends with it.
                for _ in 0..n {
                    let v = src.value(ty, &what)?;
                    let idx = index(v)
                        .ok_or_else(|| src.error_here(format!("{}: {v} is not a valid vertex index", what())))?;
                    polygon.push(idx);
                }
            }
        }
    }
    Ok(())
}

fn list_count(src: &mut dyn Source, count: Scalar, what: &dyn Fn() -> String) -> Result<u64> {
    let n = src.value(count, what)?;
    if n < 0.0 || n.fract() != 0.0 {
        return Err(src.error_here(format!("{}: invalid list length {n}", what())));
    }
    // Every PLY integer type fits exactly in f64 and in u64 once non-negative.
    Ok(n as u64)
}

fn index(v: f64) -> Option<u32> {
    (v >= 0.0 && v <= f64::from(u32::MAX) && v.fract() == 0.0).then_some(v as u32)
}

fn skip_element(src: &mut dyn Source, e: &Element) -> Result<()> {
    let what = || format!("element '{}'", e.name);
    let fixed: Option<usize> = e
        .props
        .iter()
        .map(|p| match p.kind {
            Kind::Scalar(s) => Some(s.size()),
            Kind::List { .. } => None,
        })
        .sum();
    if let Some(bytes) = fixed
        && src.skip_fixed(bytes, e.count, &what)?
    {
        return Ok(());
    }
    for i in 0..e.count {
        for prop in &e.props {
            let what = || format!("{} {i} property '{}'", e.name, prop.name);
            match prop.kind {
                Kind::Scalar(ty) => src.skip(ty, 1, &what)?,
                Kind::List { count, item } => {
                    let n = list_count(src, count, &what)?;
                    src.skip(item, n, &what)?;
                }
            }
        }
    }
    Ok(())
}

fn write_header(
    w: &mut dyn Write,
    mesh: &TriMesh,
    colours: &Colours,
    scalars: &[(String, Vec<f64>)],
    format: &str,
) -> std::io::Result<()> {
    writeln!(w, "ply\nformat {format} 1.0\ncomment written by cvtmesh")?;
    writeln!(w, "element vertex {}", mesh.num_vertices())?;
    writeln!(w, "property double x\nproperty double y\nproperty double z")?;
    if matches!(colours, Colours::PerVertex(_)) {
        writeln!(w, "property uchar red\nproperty uchar green\nproperty uchar blue")?;
    }
    for (name, _) in scalars {
        writeln!(w, "property double {name}")?;
    }
    writeln!(w, "element face {}", mesh.num_faces())?;
    writeln!(w, "property list uchar uint vertex_indices")?;
    if matches!(colours, Colours::PerFace(_)) {
        writeln!(w, "property uchar red\nproperty uchar green\nproperty uchar blue")?;
    }
    writeln!(w, "end_header")
}

fn colour_at(colours: &Colours, vertex: bool, i: usize) -> Option<[u8; 3]> {
    match colours {
        Colours::PerVertex(c) if vertex => Some(c.get(i).copied().unwrap_or_default()),
        Colours::PerFace(c) if !vertex => Some(c.get(i).copied().unwrap_or_default()),
        _ => None,
    }
}

/// Writes binary little-endian PLY (positions as `double`, colours as `uchar`).
pub fn write(w: &mut dyn Write, mesh: &TriMesh, colours: &Colours) -> std::io::Result<()> {
    write_with_scalars(w, mesh, colours, &[])
}

/// Writes binary little-endian PLY with extra per-vertex `double` properties (name, one value
/// per vertex; names must be single words, and every list as long as the vertices).
pub fn write_with_scalars(
    w: &mut dyn Write,
    mesh: &TriMesh,
    colours: &Colours,
    scalars: &[(String, Vec<f64>)],
) -> std::io::Result<()> {
    write_header(w, mesh, colours, scalars, "binary_little_endian")?;
    for (v, p) in mesh.positions.iter().enumerate() {
        for c in p {
            w.write_all(&c.to_le_bytes())?;
        }
        if let Some(c) = colour_at(colours, true, v) {
            w.write_all(&c)?;
        }
        for (_, values) in scalars {
            w.write_all(&values.get(v).copied().unwrap_or(0.0).to_le_bytes())?;
        }
    }
    for (f, tri) in mesh.triangles.iter().enumerate() {
        w.write_all(&[3])?;
        for i in tri {
            w.write_all(&i.to_le_bytes())?;
        }
        if let Some(c) = colour_at(colours, false, f) {
            w.write_all(&c)?;
        }
    }
    Ok(())
}

/// Writes ASCII PLY (coordinates with full f64 precision).
pub fn write_ascii(w: &mut dyn Write, mesh: &TriMesh, colours: &Colours) -> std::io::Result<()> {
    write_header(w, mesh, colours, &[], "ascii")?;
    for (v, p) in mesh.positions.iter().enumerate() {
        write!(w, "{} {} {}", p[0], p[1], p[2])?;
        if let Some(c) = colour_at(colours, true, v) {
            write!(w, " {} {} {}", c[0], c[1], c[2])?;
        }
        writeln!(w)?;
    }
    for (f, tri) in mesh.triangles.iter().enumerate() {
        write!(w, "3 {} {} {}", tri[0], tri[1], tri[2])?;
        if let Some(c) = colour_at(colours, false, f) {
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

    fn location(e: GeometryError) -> Location {
        e.location().unwrap_or_else(|| panic!("expected a parse error, got {e:?}"))
    }

    const ASCII: &str = "ply\r\nformat ascii 1.0\r\ncomment hi\r\nelement material 2\r\nproperty list uchar float k\r\nproperty uchar id\r\n\
element face 1\r\nproperty int flags\r\nproperty list ushort int vertex_index\r\nproperty float red\r\nproperty float green\r\nproperty float blue\r\n\
element vertex 4\r\nproperty float z\r\nproperty short y\r\nproperty double x\r\nproperty list uchar uchar junk\r\nend_header\r\n\
2 0.5 0.25 7\r\n0 1\r\n\
-1 4 0 1 2 3 1 0.5 0\r\n\
0 0 0 0\r\n0 0 1 2 9 9\r\n0 1 1 0\r\n0 1 0 1 3\r\n";

    #[test]
    fn vertex_scalars_round_trip() {
        let m = TriMesh::new(vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], vec![[0, 1, 2]]);
        let scalars =
            vec![("mode_1".to_string(), vec![0.5, -1e-300, 3.0]), ("mode_2".to_string(), vec![1.0, 2.0, 3.0])];
        let mut bytes = Vec::new();
        write_with_scalars(&mut bytes, &m, &Colours::PerVertex(vec![[1, 2, 3]; 3]), &scalars).unwrap();
        let (back, colours, got) = read_with_scalars(&bytes).unwrap();
        assert_eq!(back, m);
        assert_eq!(colours, Colours::PerVertex(vec![[1, 2, 3]; 3]));
        assert_eq!(got, scalars);
        // Other readers' files: properties that are not positions or colours come back by name.
        let (_, _, got) = read_with_scalars(ASCII.as_bytes()).unwrap();
        assert!(got.is_empty(), "{got:?}");
    }

    #[test]
    fn any_order_unknown_elements_and_lists() {
        let (m, c) = read_coloured(ASCII.as_bytes()).unwrap();
        assert_eq!(m.positions, vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]]);
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(c, Colours::PerFace(vec![[255, 128, 0]; 2]));
    }

    fn to_binary(big: bool) -> Vec<u8> {
        // The same mesh as ASCII, hand-encoded.
        let mut b = ASCII
            .replace("\r\n", "\n")
            .replace("format ascii", if big { "format binary_big_endian" } else { "format binary_little_endian" });
        b.truncate(b.find("end_header").unwrap() + "end_header\n".len());
        let mut out = b.into_bytes();
        let put = |out: &mut Vec<u8>, le: &[u8]| {
            let mut v = le.to_vec();
            if big {
                v.reverse();
            }
            out.extend(v);
        };
        // material: list uchar float k, uchar id (×2)
        out.push(2);
        put(&mut out, &0.5f32.to_le_bytes());
        put(&mut out, &0.25f32.to_le_bytes());
        out.push(7);
        out.push(0);
        out.push(1);
        // face
        put(&mut out, &(-1i32).to_le_bytes());
        put(&mut out, &4u16.to_le_bytes());
        for i in 0..4i32 {
            put(&mut out, &i.to_le_bytes());
        }
        for c in [1.0f32, 0.5, 0.0] {
            put(&mut out, &c.to_le_bytes());
        }
        // vertices: float z, short y, double x, list uchar uchar junk
        for (x, y, z, junk) in [(0.0f64, 0i16, 0.0f32, 0u8), (1.0, 0, 0.0, 2), (1.0, 1, 0.0, 0), (0.0, 1, 0.0, 1)] {
            put(&mut out, &z.to_le_bytes());
            put(&mut out, &y.to_le_bytes());
            put(&mut out, &x.to_le_bytes());
            out.push(junk);
            out.extend(std::iter::repeat_n(9u8, junk as usize));
        }
        out
    }

    #[test]
    fn binary_both_endians() {
        let expect = read_coloured(ASCII.as_bytes()).unwrap();
        for big in [false, true] {
            let bytes = to_binary(big);
            assert_eq!(read_coloured(&bytes).unwrap(), expect, "big endian: {big}");
            // Every truncation is an error at a byte offset inside the body.
            let body = bytes.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
            for cut in body..bytes.len() {
                match location(read(&bytes[..cut]).unwrap_err()) {
                    Location::Byte(b) => assert!(b as usize <= cut),
                    other => panic!("cut {cut}: {other:?}"),
                }
            }
        }
    }

    #[test]
    fn header_errors_name_the_line() {
        let e = read(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n0 0\n")
            .unwrap_err();
        assert!(e.to_string().contains("'z'"), "{e}");
        assert_eq!(location(e), Location::Line(3));
        assert_eq!(
            location(read(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty flt x\n").unwrap_err()),
            Location::Line(4)
        );
        assert_eq!(location(read(b"ply\nformat ascii 1.0\nelement vertex 1\n").unwrap_err()), Location::Line(4));
        assert_eq!(location(read(b"plx\n").unwrap_err()), Location::Line(1));
        assert_eq!(location(read(b"").unwrap_err()), Location::File);
        let e = read(b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 x\n");
        assert_eq!(location(e.unwrap_err()), Location::Line(13));
    }

    #[test]
    fn huge_counts_are_errors_not_allocations() {
        let h = "ply\nformat binary_little_endian 1.0\nelement vertex 4294967295\nproperty float x\nproperty float y\nproperty float z\n\
element face 4294967295\nproperty list uint uint vertex_indices\nelement junk 18446744073709551615\nend_header\n";
        assert!(read(h.as_bytes()).is_err());
        let h = "ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\n\
element face 1\nproperty list uint uint vertex_indices\nend_header\n\u{ff}\u{ff}";
        assert!(read(h.as_bytes()).is_err());
    }

    #[test]
    fn round_trip_with_colours() {
        let mesh = crate::generate::icosphere(1);
        let vc = Colours::PerVertex((0..mesh.num_vertices()).map(|i| [i as u8, 2, 3]).collect());
        let fc = Colours::PerFace((0..mesh.num_faces()).map(|i| [1, i as u8, 3]).collect());
        for colours in [Colours::None, vc, fc] {
            for ascii in [false, true] {
                let mut out = Vec::new();
                if ascii { write_ascii(&mut out, &mesh, &colours) } else { write(&mut out, &mesh, &colours) }.unwrap();
                assert_eq!(read_coloured(&out).unwrap(), (mesh.clone(), colours.clone()));
            }
        }
    }
}
