//! MetaImage (ITK MetaIO) volumes: `.mha` (header and data in one file) and `.mhd` (header
//! naming a raw data file, relative to the header's directory).
//!
//! Header keys read: `ObjectType` (must be `Image`), `NDims` (2 or 3; 2 gives `nz = 1`),
//! `DimSize`, `ElementSpacing` (or `ElementSize` when there is no `ElementSpacing`), `Offset`
//! (or `Origin` / `Position`), `ElementType` (`MET_UCHAR`, `MET_CHAR`, `MET_USHORT`,
//! `MET_SHORT`, `MET_UINT`, `MET_INT`, `MET_FLOAT`, `MET_DOUBLE`), `ElementByteOrderMSB` /
//! `BinaryDataByteOrderMSB`, `BinaryData` (must be true), `CompressedData` (zlib, or gzip
//! detected by its magic), `CompressedDataSize`, `HeaderSize` (bytes to skip in a raw file,
//! `-1` = data at the end), `ElementNumberOfChannels` (only 1), and `ElementDataFile`, which
//! must be the last key: `LOCAL` (data follow the header line) or a file name. Keys are matched
//! case-insensitively; others (`TransformMatrix`, `CenterOfRotation`, `AnatomicalOrientation`,
//! comments …) are ignored.
//!
//! Deviations: the direction matrix is ignored (axis-aligned grid, as for NIfTI); the
//! `ElementDataFile = LIST` and `%d` slice-pattern forms and ASCII data are unsupported with
//! an error saying so.
//!
//! Writers: `.mha` with `ElementDataFile = LOCAL`, uncompressed, little-endian; `.mhd` plus a
//! sibling `.raw` (same stem), each written atomically, the raw file first so that a header
//! never names a missing file.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use crate::error::{GeometryError, Location, Result};
use crate::grid::Grid3;
use crate::io::raw::{data_size, decode_samples, encode_samples};
use crate::io::{ScalarType, Volume, atomic, read_bytes};

const FORMAT: &str = "MetaImage";

/// Where the voxel data of a MetaImage are.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DataFile {
    /// In the same file, right after the header.
    Local,
    /// In a file of this name (relative to the header's directory unless absolute).
    File(String),
}

/// A parsed MetaImage header.
#[derive(Debug, Clone, PartialEq)]
pub struct MetaHeader {
    /// `[nx, ny, nz]` (`nz = 1` for 2D).
    pub dims: [usize; 3],
    /// Voxel spacing.
    pub spacing: [f64; 3],
    /// Position of voxel (0, 0, 0).
    pub origin: [f64; 3],
    /// Element type.
    pub scalar: ScalarType,
    /// True for big-endian data.
    pub big_endian: bool,
    /// zlib-compressed data.
    pub compressed: bool,
    /// `CompressedDataSize`, when given.
    pub compressed_size: Option<usize>,
    /// `HeaderSize` of a raw data file (`-1`: data at the end of the file).
    pub header_size: i64,
    /// Where the data are.
    pub data_file: DataFile,
    /// Byte offset of the first data byte after the header (for `LOCAL`).
    pub data_offset: usize,
}

fn line_err(line: usize, msg: impl Into<String>) -> GeometryError {
    GeometryError::parse(FORMAT, Location::Line(line), msg)
}

fn numbers<T: std::str::FromStr>(value: &str, key: &str, line: usize) -> Result<Vec<T>> {
    value
        .split_whitespace()
        .map(|t| {
            t.parse::<T>()
                .map_err(|_| line_err(line, format!("{key}: '{}' is not a valid number", crate::io::text::truncate(t))))
        })
        .collect()
}

fn boolean(value: &str, key: &str, line: usize) -> Result<bool> {
    match value.to_ascii_lowercase().as_str() {
        "true" | "1" => Ok(true),
        "false" | "0" => Ok(false),
        _ => Err(line_err(line, format!("{key} must be True or False, found '{}'", crate::io::text::truncate(value)))),
    }
}

fn element_type(value: &str, line: usize) -> Result<ScalarType> {
    Ok(match value.to_ascii_uppercase().as_str() {
        "MET_UCHAR" => ScalarType::U8,
        "MET_CHAR" => ScalarType::I8,
        "MET_USHORT" => ScalarType::U16,
        "MET_SHORT" => ScalarType::I16,
        "MET_UINT" => ScalarType::U32,
        "MET_INT" => ScalarType::I32,
        "MET_FLOAT" => ScalarType::F32,
        "MET_DOUBLE" => ScalarType::F64,
        other if other.starts_with("MET_") => {
            return Err(GeometryError::Unsupported(format!(
                "MetaImage ElementType {other} (line {line}); supported: MET_UCHAR, MET_CHAR, MET_USHORT, MET_SHORT, MET_UINT, MET_INT, MET_FLOAT, MET_DOUBLE"
            )));
        }
        _ => {
            return Err(line_err(line, format!("unknown ElementType '{}'", crate::io::text::truncate(value))));
        }
    })
}

fn type_name(t: ScalarType) -> &'static str {
    match t {
        ScalarType::U8 => "MET_UCHAR",
        ScalarType::I8 => "MET_CHAR",
        ScalarType::U16 => "MET_USHORT",
        ScalarType::I16 => "MET_SHORT",
        ScalarType::U32 => "MET_UINT",
        ScalarType::I32 => "MET_INT",
        ScalarType::F32 => "MET_FLOAT",
        ScalarType::F64 => "MET_DOUBLE",
    }
}

/// Parses the header at the start of `bytes`, up to and including the `ElementDataFile` line.
pub fn parse_header(bytes: &[u8]) -> Result<MetaHeader> {
    let mut ndims: Option<(usize, usize)> = None;
    let mut dimsize: Option<(Vec<usize>, usize)> = None;
    let mut spacing: Option<(Vec<f64>, usize)> = None;
    let mut size: Option<(Vec<f64>, usize)> = None;
    let mut origin: Option<(Vec<f64>, usize)> = None;
    let mut scalar: Option<ScalarType> = None;
    let mut big_endian = false;
    let mut compressed = false;
    let mut compressed_size = None;
    let mut header_size = 0i64;
    let mut data: Option<(DataFile, usize, usize)> = None;

    let mut pos = 0;
    let mut line = 0;
    while pos < bytes.len() {
        line += 1;
        let end = bytes[pos..].iter().position(|&c| c == b'\n').map_or(bytes.len(), |i| pos + i);
        let raw = &bytes[pos..end];
        pos = (end + 1).min(bytes.len());
        let text = std::str::from_utf8(raw).map_err(|_| line_err(line, "header line is not text"))?;
        let text = text.trim();
        if text.is_empty() {
            continue;
        }
        let Some((key, value)) = text.split_once('=') else {
            return Err(line_err(line, format!("expected 'Key = Value', found '{}'", crate::io::text::truncate(text))));
        };
        let (key, value) = (key.trim(), value.trim());
        match key.to_ascii_lowercase().as_str() {
            "objecttype" if !value.eq_ignore_ascii_case("image") => {
                return Err(GeometryError::Unsupported(format!(
                    "MetaImage ObjectType '{}' (only Image)",
                    crate::io::text::truncate(value)
                )));
            }
            "ndims" => {
                let n: usize = value.parse().map_err(|_| {
                    line_err(line, format!("NDims '{}' is not an integer", crate::io::text::truncate(value)))
                })?;
                if !(2..=3).contains(&n) {
                    return Err(GeometryError::Unsupported(format!(
                        "MetaImage with NDims = {n} (line {line}); only 2 and 3"
                    )));
                }
                ndims = Some((n, line));
            }
            "dimsize" => dimsize = Some((numbers(value, "DimSize", line)?, line)),
            "elementspacing" => spacing = Some((numbers(value, "ElementSpacing", line)?, line)),
            "elementsize" => size = Some((numbers(value, "ElementSize", line)?, line)),
            "offset" | "origin" | "position" => origin = Some((numbers(value, key, line)?, line)),
            "elementtype" => scalar = Some(element_type(value, line)?),
            "elementbyteordermsb" | "binarydatabyteordermsb" => big_endian = boolean(value, key, line)?,
            "binarydata" if !boolean(value, key, line)? => {
                return Err(GeometryError::Unsupported("MetaImage with ASCII data (BinaryData = False)".into()));
            }
            "compresseddata" => compressed = boolean(value, key, line)?,
            "compresseddatasize" => {
                compressed_size =
                    Some(value.parse::<usize>().map_err(|_| line_err(line, "CompressedDataSize is not a byte count"))?);
            }
            "headersize" => {
                header_size = value
                    .parse::<i64>()
                    .ok()
                    .filter(|&h| h >= -1)
                    .ok_or_else(|| line_err(line, "HeaderSize must be -1 or a byte count"))?;
            }
            "elementnumberofchannels" if value != "1" => {
                return Err(GeometryError::Unsupported(format!(
                    "MetaImage with ElementNumberOfChannels = {} (line {line}); only scalar volumes",
                    crate::io::text::truncate(value)
                )));
            }
            "elementdatafile" => {
                let file = if value.eq_ignore_ascii_case("local") {
                    DataFile::Local
                } else if value.eq_ignore_ascii_case("list")
                    || value.to_ascii_lowercase().starts_with("list ")
                    || value.contains('%')
                {
                    return Err(GeometryError::Unsupported(format!(
                        "MetaImage ElementDataFile = {} (slice lists and %d patterns); use LOCAL or a single data file",
                        crate::io::text::truncate(value)
                    )));
                } else if value.is_empty() {
                    return Err(line_err(line, "ElementDataFile is empty"));
                } else {
                    DataFile::File(value.to_string())
                };
                data = Some((file, pos, line));
                break;
            }
            _ => {}
        }
    }

    let Some((data_file, data_offset, data_line)) = data else {
        return Err(line_err(line.max(1), "no ElementDataFile line (it must end the header)"));
    };
    let (nd, _) = ndims.ok_or_else(|| line_err(data_line, "missing NDims"))?;
    let (ds, ds_line) = dimsize.ok_or_else(|| line_err(data_line, "missing DimSize"))?;
    if ds.len() < nd {
        return Err(line_err(ds_line, format!("DimSize has {} values but NDims = {nd}", ds.len())));
    }
    let mut dims = [1usize; 3];
    for i in 0..nd {
        if ds[i] == 0 {
            return Err(line_err(ds_line, "DimSize values must be at least 1"));
        }
        dims[i] = ds[i];
    }
    let vector = |v: Option<(Vec<f64>, usize)>, what: &str, default: f64| -> Result<[f64; 3]> {
        let mut out = [default; 3];
        if let Some((v, l)) = v {
            if v.len() < nd {
                return Err(line_err(l, format!("{what} has {} values but NDims = {nd}", v.len())));
            }
            out[..nd].copy_from_slice(&v[..nd]);
        }
        Ok(out)
    };
    let spacing = vector(spacing.or(size), "ElementSpacing", 1.0)?;
    let origin = vector(origin, "Offset", 0.0)?;
    let scalar = scalar.ok_or_else(|| line_err(data_line, "missing ElementType"))?;
    Ok(MetaHeader {
        dims,
        spacing,
        origin,
        scalar,
        big_endian,
        compressed,
        compressed_size,
        header_size,
        data_file,
        data_offset,
    })
}

/// Decodes the voxels of `header` from `data` (the bytes starting at the first data byte, or
/// the whole raw file when `raw_file` is true, where `HeaderSize` applies).
fn decode(header: &MetaHeader, data: &[u8], raw_file: bool, base: usize) -> Result<Volume> {
    let n = data_size(header.dims, 1)
        .ok_or_else(|| GeometryError::parse(FORMAT, Location::File, "DimSize product overflows"))?;
    let need = data_size(header.dims, header.scalar.size())
        .ok_or_else(|| GeometryError::parse(FORMAT, Location::File, "image size overflows"))?;
    let ran_out = |have: usize, what: &str| {
        GeometryError::parse(
            FORMAT,
            Location::Byte((base + have) as u64),
            format!(
                "{what} ran out at byte {}: {:?} {:?} voxels need {need} bytes",
                base + have,
                header.dims,
                header.scalar
            ),
        )
    };
    let mut data = data;
    let mut base = base;
    if raw_file && !header.compressed {
        if header.header_size == -1 {
            if data.len() < need {
                return Err(ran_out(data.len(), "data file"));
            }
            base += data.len() - need;
            data = &data[data.len() - need..];
        } else {
            let skip = usize::try_from(header.header_size).unwrap_or(usize::MAX).min(data.len());
            data = &data[skip..];
            base += skip;
        }
    }
    let inflated;
    let bytes: &[u8] = if header.compressed {
        let input = match header.compressed_size {
            Some(s) if s <= data.len() => &data[..s],
            _ => data,
        };
        let mut out = Vec::new();
        let limit = need as u64 + 1;
        let result = if crate::io::raw::is_gzip(input) {
            flate2::read::MultiGzDecoder::new(input).take(limit).read_to_end(&mut out)
        } else {
            flate2::read::ZlibDecoder::new(input).take(limit).read_to_end(&mut out)
        };
        result.map_err(|e| {
            GeometryError::parse(
                FORMAT,
                Location::Byte(base as u64),
                format!("compressed data are corrupt or truncated ({e}) after {} bytes", out.len()),
            )
        })?;
        if out.len() < need {
            return Err(GeometryError::parse(
                FORMAT,
                Location::Byte(base as u64),
                format!(
                    "compressed data inflate to {} bytes, {:?} {:?} voxels need {need}",
                    out.len(),
                    header.dims,
                    header.scalar
                ),
            ));
        }
        inflated = out;
        &inflated
    } else {
        if data.len() < need {
            return Err(ran_out(data.len(), "voxel data"));
        }
        data
    };
    let values = decode_samples(&bytes[..need], header.scalar, header.big_endian, n);
    let mut grid = Grid3::from_vec(header.dims, values)?;
    grid.spacing = header.spacing;
    grid.origin = header.origin;
    Ok(Volume { grid, scalar: header.scalar })
}

/// Parses a MetaImage from bytes. `LOCAL` data are taken from `bytes`; a named data file is
/// read from `dir` (an error when `dir` is `None`).
pub fn read(bytes: &[u8], dir: Option<&Path>) -> Result<Volume> {
    if bytes.is_empty() {
        return Err(GeometryError::parse(FORMAT, Location::File, "empty file"));
    }
    let header = parse_header(bytes)?;
    match &header.data_file {
        DataFile::Local => decode(&header, &bytes[header.data_offset..], false, header.data_offset),
        DataFile::File(name) => {
            let Some(dir) = dir else {
                return Err(GeometryError::Unsupported(format!(
                    "MetaImage data file '{name}' without a directory to find it in"
                )));
            };
            let path = dir.join(name);
            let raw = read_bytes(&path)?;
            decode(&header, &raw, true, 0)
        }
    }
}

/// Reads .mha (header + data) or .mhd (header naming a data file beside it).
pub fn read_file(path: &Path) -> Result<Volume> {
    let bytes = read_bytes(path)?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("."));
    read(&bytes, Some(&dir))
}

fn write_header(w: &mut dyn Write, v: &Volume, data_file: &str) -> std::io::Result<()> {
    let g = &v.grid;
    writeln!(w, "ObjectType = Image")?;
    writeln!(w, "NDims = 3")?;
    writeln!(w, "BinaryData = True")?;
    writeln!(w, "BinaryDataByteOrderMSB = False")?;
    writeln!(w, "CompressedData = False")?;
    writeln!(w, "TransformMatrix = 1 0 0 0 1 0 0 0 1")?;
    writeln!(w, "Offset = {} {} {}", g.origin[0], g.origin[1], g.origin[2])?;
    writeln!(w, "CenterOfRotation = 0 0 0")?;
    writeln!(w, "ElementSpacing = {} {} {}", g.spacing[0], g.spacing[1], g.spacing[2])?;
    writeln!(w, "DimSize = {} {} {}", g.dims[0], g.dims[1], g.dims[2])?;
    writeln!(w, "ElementType = {}", type_name(v.scalar))?;
    writeln!(w, "ElementDataFile = {data_file}")
}

fn check(v: &Volume) -> std::io::Result<()> {
    if data_size(v.grid.dims, 1) != Some(v.grid.data.len()) || v.grid.data.is_empty() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "volume data length does not match its dims",
        ));
    }
    Ok(())
}

/// Writes a single-file .mha.
pub fn write_mha(w: &mut dyn Write, v: &Volume) -> std::io::Result<()> {
    check(v)?;
    write_header(w, v, "LOCAL")?;
    encode_samples(w, &v.grid.data, v.scalar, false)?;
    w.flush()
}

/// Writes .mhd plus its .raw data file (same stem), both atomically.
pub fn write_mhd(path: &Path, v: &Volume) -> Result<()> {
    check(v).map_err(|source| GeometryError::Io { path: path.to_path_buf(), source })?;
    let raw = path.with_extension("raw");
    let raw_name = raw.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "data.raw".into());
    atomic::write_atomic(&raw, |w| encode_samples(w, &v.grid.data, v.scalar, false))?;
    atomic::write_atomic(path, |w| write_header(w, v, &raw_name))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_dimsize_names_its_line() {
        let b =
            b"ObjectType = Image\nNDims = 3\nDimSize = 10 10\nElementType = MET_UCHAR\nElementDataFile = LOCAL\nxxxx";
        match read(b, None) {
            Err(GeometryError::Parse { location: Location::Line(3), .. }) => {}
            other => panic!("expected parse error at line 3, got {other:?}"),
        }
    }

    #[test]
    fn compressed_big_endian_2d() {
        let values: [u16; 6] = [1, 2, 3, 400, 500, 65535];
        let raw: Vec<u8> = values.iter().flat_map(|v| v.to_be_bytes()).collect();
        let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
        z.write_all(&raw).expect("zlib");
        let z = z.finish().expect("zlib");
        let mut file = format!(
            "NDims = 2\nDimSize = 3 2\nElementSize = 0.5 2\nElementType = MET_USHORT\nElementByteOrderMSB = True\nCompressedData = True\nCompressedDataSize = {}\nElementDataFile = LOCAL\n",
            z.len()
        )
        .into_bytes();
        file.extend_from_slice(&z);
        let v = read(&file, None).expect("read");
        assert_eq!(v.grid.dims, [3, 2, 1]);
        assert_eq!(v.grid.spacing, [0.5, 2.0, 1.0]);
        assert_eq!(v.grid.data, values.iter().map(|&v| v as f64).collect::<Vec<_>>());
        // Truncated compressed stream → error.
        let cut = file.len() - 4;
        assert!(read(&file[..cut], None).is_err());
    }

    #[test]
    fn unsupported_forms() {
        let b = b"NDims = 3\nDimSize = 1 1 1\nElementNumberOfChannels = 3\nElementType = MET_UCHAR\nElementDataFile = LOCAL\nabc";
        assert!(matches!(read(b, None), Err(GeometryError::Unsupported(_))));
        let b = b"NDims = 3\nDimSize = 1 1 2\nElementType = MET_UCHAR\nElementDataFile = slice%03d.raw 1 2 1\n";
        assert!(matches!(read(b, None), Err(GeometryError::Unsupported(_))));
    }
}
