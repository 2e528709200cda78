//! INRIMAGE-4 volumes (`.inr`, and `.inr.gz` = the whole file gzip-compressed), the format of
//! CGAL's Mesh_3 examples.
//!
//! The header is one or more 256-byte blocks of text, starting `#INRIMAGE-4#{`, ending with a
//! line `##}` and padded with newlines; the voxels follow the block that holds `##}`. Keys:
//! `XDIM YDIM ZDIM` (ZDIM defaults to 1), `VDIM` (only 1), `TYPE` = `unsigned fixed` |
//! `signed fixed` | `float`, `PIXSIZE` = `8 bits` … `64 bits`, `CPU` = `decm`/`pc`/`alpha`
//! (little-endian) or `sun`/`sgi` (big-endian; little-endian when absent), `VX VY VZ`
//! (spacing, default 1) and `TX TY TZ` (origin, default 0). Lines starting with `#` are
//! comments. gzip is detected by its magic.
//!
//! Deviations: `SCALE` is ignored (CGAL ignores it too); unknown keys are ignored; the header
//! may be at most 64 blocks (16 KiB), which bounds the search for `##}` in a corrupt file.
//!
//! The writer emits one 256-byte header block when the keys fit (more when very long numbers
//! need them), `CPU=decm`, `TX/TY/TZ` for the origin, and gzip-compresses the whole file when
//! asked.

use std::io::Write;

use crate::error::{GeometryError, Location, Result};
use crate::grid::Grid3;
use crate::io::raw::{Source, data_size, decode_samples};
use crate::io::{ScalarType, Volume};

const FORMAT: &str = "INRIMAGE-4";
const BLOCK: usize = 256;
const MAX_BLOCKS: usize = 64;
const MAGIC: &[u8] = b"#INRIMAGE-4#{";

fn line_err(line: usize, msg: impl Into<String>) -> GeometryError {
    GeometryError::parse(FORMAT, Location::Line(line), msg)
}

/// Length of the header: the end of the 256-byte block holding the `##}` line.
fn header_len(head: &[u8]) -> Option<usize> {
    let mut start = 0;
    while start < head.len() {
        let end = head[start..].iter().position(|&c| c == b'\n').map_or(head.len(), |i| start + i);
        if head[start..end].trim_ascii() == b"##}" {
            return Some((end + 1).div_ceil(BLOCK) * BLOCK);
        }
        start = end + 1;
    }
    None
}

/// Parses the bytes of a file (gzip detected by its magic).
pub fn read(bytes: &[u8]) -> Result<Volume> {
    if bytes.is_empty() {
        return Err(GeometryError::parse(FORMAT, Location::File, "empty file"));
    }
    let mut src = Source::new(bytes);
    let first = src.prefix(BLOCK, FORMAT)?;
    if !first.starts_with(MAGIC) {
        return Err(GeometryError::parse(FORMAT, Location::Byte(0), "missing '#INRIMAGE-4#{' magic"));
    }
    let mut hlen = None;
    for blocks in 1..=MAX_BLOCKS {
        let head = src.prefix(blocks * BLOCK, FORMAT)?;
        if let Some(n) = header_len(head) {
            hlen = Some(n);
            break;
        }
        if head.len() < blocks * BLOCK {
            break;
        }
    }
    let Some(hlen) = hlen else {
        return Err(GeometryError::parse(FORMAT, Location::File, "no '##}' line ends the header within 16 KiB"));
    };

    let head = src.prefix(hlen, FORMAT)?;
    let mut dims: [Option<usize>; 3] = [None, None, Some(1)];
    let mut spacing = [1.0; 3];
    let mut origin = [0.0; 3];
    let mut kind: Option<(String, usize)> = None;
    let mut bits: Option<(usize, usize)> = None;
    let mut big_endian = false;
    for (i, raw) in head.split(|&c| c == b'\n').enumerate() {
        let line = i + 1;
        if raw.trim_ascii() == b"##}" {
            break;
        }
        let text = std::str::from_utf8(raw).map_err(|_| line_err(line, "header line is not text"))?.trim();
        if text.is_empty() || text.starts_with('#') {
            continue;
        }
        let Some((key, value)) = text.split_once('=') else {
            return Err(line_err(line, format!("expected KEY=VALUE, found '{}'", crate::io::text::truncate(text))));
        };
        let (key, value) = (key.trim(), value.trim());
        let int = || {
            value.parse::<usize>().ok().filter(|&n| n > 0).ok_or_else(|| {
                line_err(
                    line,
                    format!("{key} must be a positive integer, found '{}'", crate::io::text::truncate(value)),
                )
            })
        };
        let float = || {
            value.parse::<f64>().ok().filter(|f| f.is_finite()).ok_or_else(|| {
                line_err(line, format!("{key} must be a number, found '{}'", crate::io::text::truncate(value)))
            })
        };
        match key.to_ascii_uppercase().as_str() {
            "XDIM" => dims[0] = Some(int()?),
            "YDIM" => dims[1] = Some(int()?),
            "ZDIM" => dims[2] = Some(int()?),
            "VDIM" if int()? != 1 => {
                return Err(GeometryError::Unsupported(format!(
                    "INRIMAGE with VDIM={value} (only scalar volumes, VDIM=1)"
                )));
            }
            "TYPE" => kind = Some((value.to_ascii_lowercase(), line)),
            "PIXSIZE" => {
                let n = value.split_whitespace().next().and_then(|t| t.parse::<usize>().ok());
                bits = Some((
                    n.ok_or_else(|| {
                        line_err(
                            line,
                            format!("PIXSIZE must be like '8 bits', found '{}'", crate::io::text::truncate(value)),
                        )
                    })?,
                    line,
                ));
            }
            "CPU" => {
                big_endian = match value.to_ascii_lowercase().as_str() {
                    "decm" | "pc" | "alpha" => false,
                    "sun" | "sgi" => true,
                    _ => {
                        return Err(line_err(
                            line,
                            format!("unknown CPU '{}' (decm, pc, alpha, sun, sgi)", crate::io::text::truncate(value)),
                        ));
                    }
                }
            }
            "VX" => spacing[0] = float()?.abs(),
            "VY" => spacing[1] = float()?.abs(),
            "VZ" => spacing[2] = float()?.abs(),
            "TX" => origin[0] = float()?,
            "TY" => origin[1] = float()?,
            "TZ" => origin[2] = float()?,
            _ => {}
        }
    }
    let [Some(nx), Some(ny), Some(nz)] = dims else {
        return Err(GeometryError::parse(FORMAT, Location::File, "header lacks XDIM or YDIM"));
    };
    let dims = [nx, ny, nz];
    let (kind, kind_line) = kind.ok_or_else(|| GeometryError::parse(FORMAT, Location::File, "header lacks TYPE"))?;
    let (bits, _) = bits.ok_or_else(|| GeometryError::parse(FORMAT, Location::File, "header lacks PIXSIZE"))?;
    let scalar = match (kind.as_str(), bits) {
        ("unsigned fixed", 8) => ScalarType::U8,
        ("unsigned fixed", 16) => ScalarType::U16,
        ("unsigned fixed", 32) => ScalarType::U32,
        ("signed fixed", 8) => ScalarType::I8,
        ("signed fixed", 16) => ScalarType::I16,
        ("signed fixed", 32) => ScalarType::I32,
        ("float", 32) => ScalarType::F32,
        ("float", 64) => ScalarType::F64,
        ("unsigned fixed" | "signed fixed" | "float", _) => {
            return Err(GeometryError::Unsupported(format!("INRIMAGE TYPE={kind} with PIXSIZE={bits} bits")));
        }
        _ => {
            return Err(line_err(
                kind_line,
                format!("unknown TYPE '{}' (unsigned fixed, signed fixed, float)", crate::io::text::truncate(&kind)),
            ));
        }
    };
    for s in &mut spacing {
        if *s == 0.0 {
            *s = 1.0;
        }
    }
    let n =
        data_size(dims, 1).ok_or_else(|| GeometryError::parse(FORMAT, Location::File, "XDIM·YDIM·ZDIM overflows"))?;
    let size = data_size(dims, scalar.size())
        .ok_or_else(|| GeometryError::parse(FORMAT, Location::File, "image size overflows"))?;
    let end =
        hlen.checked_add(size).ok_or_else(|| GeometryError::parse(FORMAT, Location::File, "image size overflows"))?;
    let all = src.prefix(end, FORMAT)?;
    if all.len() < end {
        return Err(GeometryError::parse(
            FORMAT,
            Location::Byte(all.len() as u64),
            format!(
                "voxel data ran out at byte {}: {nx}×{ny}×{nz} {scalar:?} voxels need bytes {hlen}..{end}",
                all.len()
            ),
        ));
    }
    let data = decode_samples(&all[hlen..end], scalar, big_endian, n);
    let mut grid = Grid3::from_vec(dims, data)?;
    grid.spacing = spacing;
    grid.origin = origin;
    Ok(Volume { grid, scalar })
}

fn header(v: &Volume) -> Vec<u8> {
    let g = &v.grid;
    let (kind, bits) = match v.scalar {
        ScalarType::U8 => ("unsigned fixed", 8),
        ScalarType::U16 => ("unsigned fixed", 16),
        ScalarType::U32 => ("unsigned fixed", 32),
        ScalarType::I8 => ("signed fixed", 8),
        ScalarType::I16 => ("signed fixed", 16),
        ScalarType::I32 => ("signed fixed", 32),
        ScalarType::F32 => ("float", 32),
        ScalarType::F64 => ("float", 64),
    };
    let mut h = format!(
        "#INRIMAGE-4#{{\nXDIM={}\nYDIM={}\nZDIM={}\nVDIM=1\nTYPE={kind}\nPIXSIZE={bits} bits\nSCALE=2**0\nCPU=decm\nVX={}\nVY={}\nVZ={}\nTX={}\nTY={}\nTZ={}\n#GEOMETRY=CARTESIAN\n",
        g.dims[0], g.dims[1], g.dims[2], g.spacing[0], g.spacing[1], g.spacing[2], g.origin[0], g.origin[1], g.origin[2]
    )
    .into_bytes();
    let total = (h.len() + 4).div_ceil(BLOCK) * BLOCK;
    h.resize(total - 4, b'\n');
    h.extend_from_slice(b"##}\n");
    h
}

/// Writes the volume, gzip-compressed when `gz`.
pub fn write(w: &mut dyn Write, v: &Volume, gz: bool) -> std::io::Result<()> {
    if data_size(v.grid.dims, 1) != Some(v.grid.data.len()) || v.grid.data.is_empty() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "volume data length does not match its dims",
        ));
    }
    let h = header(v);
    crate::io::raw::write_header_and_samples(w, &h, v, gz)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_is_a_block_and_big_endian_reads() {
        let mut grid = Grid3::from_vec([2, 1, 1], vec![1.0, 258.0]).expect("grid");
        grid.spacing = [0.25, 1.0, 3.0];
        let v = Volume { grid, scalar: ScalarType::U16 };
        let mut b = Vec::new();
        write(&mut b, &v, false).expect("write");
        assert_eq!(b.len(), 256 + 4);
        assert_eq!(&b[252..256], b"##}\n");
        assert_eq!(read(&b).expect("read"), v);
        let s = String::from_utf8_lossy(&b[..256]).replace("CPU=decm", "CPU=sun\n");
        let mut be = s.into_bytes();
        assert_eq!(be.len(), 256);
        be.extend_from_slice(&[0, 1, 1, 2]);
        assert_eq!(read(&be).expect("read be").grid.data, vec![1.0, 258.0]);
    }
}
