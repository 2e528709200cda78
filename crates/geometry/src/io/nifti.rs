//! NIfTI-1 single-file volumes: `.nii` and `.nii.gz`.
//!
//! Reads the 348-byte header in either byte order (detected by `sizeof_hdr == 348`), magic
//! `n+1\0`, `dim[0]` 1–7 with every dimension past the third equal to 1 (so 2D images become
//! `nz = 1` and 4D files with one time point are accepted), datatypes uint8/int8/uint16/int16/
//! uint32/int32/float32/float64, `vox_offset`, `pixdim[1..=3]` → spacing (absolute value; a zero
//! or non-finite pixdim becomes 1), and the origin from `qoffset_x/y/z` when `qform_code > 0`,
//! else from `srow_*[3]` when `sform_code > 0`, else 0. gzip is detected by its magic, not by
//! the file name, and the stream is inflated only as far as the header says is needed.
//!
//! Deviations, on purpose:
//! - Orientation (the quaternion, `qfac`, the rotation part of the sform) is ignored: the
//!   volume is an axis-aligned grid with positive spacing, which is what the segmentation and
//!   meshing code needs. Voxel order is the file's order.
//! - When `scl_slope` is non-zero and (`scl_slope`, `scl_inter`) is not (1, 0), values are
//!   scaled and the volume reports [`ScalarType::F64`], because the scaled values generally do
//!   not fit the stored type and writing them back as it would silently change them.
//! - Header/image pairs (`ni1`, `.hdr`/`.img`) and NIfTI-2 are rejected as unsupported;
//!   extensions after byte 348 are skipped through `vox_offset`.
//!
//! The writer produces a little-endian single file with `vox_offset = 352`, no extensions,
//! `qform_code = sform_code = 1`, an identity quaternion with `qoffset` = origin and the
//! matching sform (diag(spacing) + origin), `scl_slope = 1`, units mm.

use std::io::Write;

use crate::io::raw::{Source, data_size, decode_samples};

use crate::error::{GeometryError, Location, Result};
use crate::grid::Grid3;
use crate::io::{ScalarType, Volume};

const FORMAT: &str = "NIfTI-1";
const HEADER_SIZE: usize = 348;
/// Header plus the 4-byte extension flag: where the writer puts the voxels.
const WRITE_VOX_OFFSET: usize = 352;

/// Little/big-endian field access on the header bytes.
struct Header<'a> {
    h: &'a [u8],
    be: bool,
}

impl Header<'_> {
    fn i16(&self, off: usize) -> i16 {
        let a = [self.h[off], self.h[off + 1]];
        if self.be { i16::from_be_bytes(a) } else { i16::from_le_bytes(a) }
    }
    fn f32(&self, off: usize) -> f32 {
        let a = [self.h[off], self.h[off + 1], self.h[off + 2], self.h[off + 3]];
        if self.be { f32::from_be_bytes(a) } else { f32::from_le_bytes(a) }
    }
}

fn err(off: usize, msg: impl Into<String>) -> GeometryError {
    GeometryError::parse(FORMAT, Location::Byte(off as u64), msg)
}

fn datatype(code: i16) -> Option<ScalarType> {
    Some(match code {
        2 => ScalarType::U8,
        4 => ScalarType::I16,
        8 => ScalarType::I32,
        16 => ScalarType::F32,
        64 => ScalarType::F64,
        256 => ScalarType::I8,
        512 => ScalarType::U16,
        768 => ScalarType::U32,
        _ => return None,
    })
}

fn datatype_code(t: ScalarType) -> i16 {
    match t {
        ScalarType::U8 => 2,
        ScalarType::I16 => 4,
        ScalarType::I32 => 8,
        ScalarType::F32 => 16,
        ScalarType::F64 => 64,
        ScalarType::I8 => 256,
        ScalarType::U16 => 512,
        ScalarType::U32 => 768,
    }
}

/// Parses the bytes of a file (gzip detected by its magic).
pub fn read(bytes: &[u8]) -> Result<Volume> {
    if bytes.is_empty() {
        return Err(GeometryError::parse(FORMAT, Location::File, "empty file"));
    }
    let mut src = Source::new(bytes);
    let head = src.prefix(HEADER_SIZE, FORMAT)?;
    if head.len() < HEADER_SIZE {
        return Err(err(head.len(), format!("header ends after {} of {HEADER_SIZE} bytes", head.len())));
    }
    let sizeof = [head[0], head[1], head[2], head[3]];
    let be = if i32::from_le_bytes(sizeof) == 348 {
        false
    } else if i32::from_be_bytes(sizeof) == 348 {
        true
    } else if i32::from_le_bytes(sizeof) == 540 || i32::from_be_bytes(sizeof) == 540 {
        return Err(GeometryError::Unsupported("NIfTI-2 files (sizeof_hdr 540); convert to NIfTI-1".into()));
    } else {
        return Err(err(
            0,
            format!("sizeof_hdr is {} (expected 348 in either byte order)", i32::from_le_bytes(sizeof)),
        ));
    };
    let h = Header { h: head, be };
    match &head[344..348] {
        b"n+1\0" => {}
        b"ni1\0" => {
            return Err(GeometryError::Unsupported(
                "NIfTI-1 header/image pair (magic 'ni1', .hdr + .img); convert to a single .nii file".into(),
            ));
        }
        m => {
            return Err(err(344, format!("bad magic {:?} (expected \"n+1\\0\")", String::from_utf8_lossy(m))));
        }
    }

    let ndim = h.i16(40);
    if !(1..=7).contains(&ndim) {
        return Err(err(40, format!("dim[0] = {ndim} (expected 1 to 7)")));
    }
    let mut dims = [1usize; 3];
    for i in 1..=ndim as usize {
        let d = h.i16(40 + 2 * i);
        if d < 1 {
            return Err(err(40 + 2 * i, format!("dim[{i}] = {d} (must be at least 1)")));
        }
        if i <= 3 {
            dims[i - 1] = d as usize;
        } else if d != 1 {
            return Err(GeometryError::Unsupported(format!(
                "NIfTI volume with dim[{i}] = {d}: only 3D volumes (extra dimensions of size 1) are read"
            )));
        }
    }

    let code = h.i16(70);
    let scalar = datatype(code).ok_or_else(|| {
        GeometryError::Unsupported(format!(
            "NIfTI datatype {code} (supported: uint8, int8, uint16, int16, uint32, int32, float32, float64)"
        ))
    })?;

    let mut spacing = [1.0; 3];
    for (i, s) in spacing.iter_mut().enumerate() {
        let p = h.f32(80 + 4 * i) as f64;
        // A missing pixdim (0) would make a degenerate grid; 1 is what viewers assume.
        if p.is_finite() && p != 0.0 {
            *s = p.abs();
        }
    }

    let vox = h.f32(108);
    if !vox.is_finite() || vox < HEADER_SIZE as f32 || vox > u32::MAX as f32 {
        return Err(err(108, format!("vox_offset {vox} is not a byte offset past the 348-byte header")));
    }
    let vox_offset = vox as usize;

    let slope = h.f32(112) as f64;
    let inter = h.f32(116) as f64;
    let scaled = slope != 0.0 && slope.is_finite() && inter.is_finite() && !(slope == 1.0 && inter == 0.0);

    let qform = h.i16(252);
    let sform = h.i16(254);
    let origin = if qform > 0 {
        [h.f32(268) as f64, h.f32(272) as f64, h.f32(276) as f64]
    } else if sform > 0 {
        [h.f32(292) as f64, h.f32(308) as f64, h.f32(324) as f64]
    } else {
        [0.0; 3]
    };

    let n = dims[0] * dims[1] * dims[2]; // each ≤ 32767, cannot overflow
    let size = data_size(dims, scalar.size()).ok_or_else(|| err(40, "image size overflows"))?;
    let end = vox_offset.checked_add(size).ok_or_else(|| err(108, "vox_offset + image size overflows"))?;
    let all = src.prefix(end, FORMAT)?;
    if all.len() < end {
        return Err(err(
            all.len(),
            format!(
                "voxel data ran out at byte {}: {}×{}×{} {:?} voxels need bytes {vox_offset}..{end}",
                all.len(),
                dims[0],
                dims[1],
                dims[2],
                scalar
            ),
        ));
    }
    let mut data = decode_samples(&all[vox_offset..end], scalar, be, n);
    let scalar = if scaled {
        for v in &mut data {
            *v = *v * slope + inter;
        }
        ScalarType::F64
    } else {
        scalar
    };
    let mut grid = Grid3::from_vec(dims, data)?;
    grid.spacing = spacing;
    grid.origin = origin;
    Ok(Volume { grid, scalar })
}

/// The 352 bytes (header + empty extension flag) the writer puts before the voxels.
fn header_bytes(v: &Volume) -> std::io::Result<Vec<u8>> {
    let g = &v.grid;
    let mut dims = [0i16; 3];
    for (d, &n) in dims.iter_mut().zip(&g.dims) {
        *d = i16::try_from(n).ok().filter(|&d| d > 0).ok_or_else(|| {
            std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!("NIfTI-1 dimensions are 1..=32767, got {:?}", g.dims),
            )
        })?;
    }
    if data_size(g.dims, 1) != Some(g.data.len()) {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "volume data length does not match its dims",
        ));
    }
    let mut h = vec![0u8; WRITE_VOX_OFFSET];
    let put = |h: &mut Vec<u8>, off: usize, b: &[u8]| h[off..off + b.len()].copy_from_slice(b);
    put(&mut h, 0, &348i32.to_le_bytes());
    h[38] = b'r'; // "regular", for ANALYZE-era readers
    let dim = [3i16, dims[0], dims[1], dims[2], 1, 1, 1, 1];
    for (i, d) in dim.iter().enumerate() {
        put(&mut h, 40 + 2 * i, &d.to_le_bytes());
    }
    put(&mut h, 70, &datatype_code(v.scalar).to_le_bytes());
    put(&mut h, 72, &((v.scalar.size() * 8) as i16).to_le_bytes());
    // pixdim[0] is qfac = 1 (right-handed voxel axes).
    let pixdim = [1.0f32, g.spacing[0] as f32, g.spacing[1] as f32, g.spacing[2] as f32, 1.0, 0.0, 0.0, 0.0];
    for (i, p) in pixdim.iter().enumerate() {
        put(&mut h, 76 + 4 * i, &p.to_le_bytes());
    }
    put(&mut h, 108, &(WRITE_VOX_OFFSET as f32).to_le_bytes());
    put(&mut h, 112, &1.0f32.to_le_bytes());
    h[123] = 2; // xyzt_units: mm
    let descrip = b"cvtmesh";
    put(&mut h, 148, descrip);
    put(&mut h, 252, &1i16.to_le_bytes());
    put(&mut h, 254, &1i16.to_le_bytes());
    // quatern_b/c/d = 0: identity rotation.
    for i in 0..3 {
        put(&mut h, 268 + 4 * i, &(g.origin[i] as f32).to_le_bytes());
        let mut row = [0f32; 4];
        row[i] = g.spacing[i] as f32;
        row[3] = g.origin[i] as f32;
        for (j, r) in row.iter().enumerate() {
            put(&mut h, 280 + 16 * i + 4 * j, &r.to_le_bytes());
        }
    }
    put(&mut h, 344, b"n+1\0");
    Ok(h)
}

/// Writes the volume, gzip-compressed when `gz`.
///
/// Spacing and origin are stored as f32, as NIfTI-1 defines them.
pub fn write(w: &mut dyn Write, v: &Volume, gz: bool) -> std::io::Result<()> {
    let header = header_bytes(v)?;
    crate::io::raw::write_header_and_samples(w, &header, v, gz)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn volume(scalar: ScalarType) -> Volume {
        let dims = [3, 4, 5];
        let data: Vec<f64> = (0..60).map(|i| (i as f64) * 2.0 - 7.0).collect();
        let data = data
            .into_iter()
            .map(|v| match scalar {
                ScalarType::U8 | ScalarType::U16 | ScalarType::U32 => v.abs(),
                ScalarType::F32 | ScalarType::F64 => v + 0.5,
                _ => v,
            })
            .collect();
        let mut grid = Grid3::from_vec(dims, data).expect("grid");
        grid.spacing = [0.5, 1.25, 2.0];
        grid.origin = [-10.0, 3.5, 7.25];
        Volume { grid, scalar }
    }

    #[test]
    fn big_endian_and_scaling() {
        let v = volume(ScalarType::I16);
        let mut le = Vec::new();
        write(&mut le, &v, false).expect("write");
        // Build the big-endian twin of the header and data by hand.
        let mut be = le.clone();
        be[0..4].copy_from_slice(&348i32.to_be_bytes());
        for off in (40..56).step_by(2).chain([70, 72, 252, 254]) {
            be.swap(off, off + 1);
        }
        for off in (76..120).step_by(4).chain((268..328).step_by(4)) {
            be[off..off + 4].reverse();
        }
        for off in (352..le.len()).step_by(2) {
            be.swap(off, off + 1);
        }
        let r = read(&be).expect("big-endian");
        assert_eq!(r, v);
        // slope 2, intercept 1 → scaled F64.
        be[112..116].copy_from_slice(&2.0f32.to_be_bytes());
        be[116..120].copy_from_slice(&1.0f32.to_be_bytes());
        let r = read(&be).expect("scaled");
        assert_eq!(r.scalar, ScalarType::F64);
        assert_eq!(r.grid.data[5], v.grid.data[5] * 2.0 + 1.0);
    }

    #[test]
    fn errors_name_offsets() {
        let v = volume(ScalarType::U8);
        let mut b = Vec::new();
        write(&mut b, &v, false).expect("write");
        let mut bad = b.clone();
        bad[344] = b'x';
        assert!(matches!(read(&bad), Err(GeometryError::Parse { location: Location::Byte(344), .. })));
        bad[344..348].copy_from_slice(b"ni1\0");
        assert!(matches!(read(&bad), Err(GeometryError::Unsupported(_))));
        let short = &b[..b.len() - 7];
        match read(short) {
            Err(GeometryError::Parse { location: Location::Byte(off), .. }) => assert_eq!(off as usize, short.len()),
            other => panic!("expected a parse error, got {other:?}"),
        }
        // Huge dims must not allocate: 32767³ × 8 bytes against a tiny file.
        let mut huge = b.clone();
        for i in 1..=3 {
            huge[40 + 2 * i..42 + 2 * i].copy_from_slice(&32767i16.to_le_bytes());
        }
        huge[70..72].copy_from_slice(&64i16.to_le_bytes());
        assert!(read(&huge).is_err());
        let mut gz = Vec::new();
        write(&mut gz, &v, true).expect("write gz");
        assert!(read(&gz[..gz.len() / 2]).is_err());
        assert!(read(&gz[..5]).is_err());
    }
}
