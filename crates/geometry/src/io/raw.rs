//! Raw voxel payloads shared by the volume formats (NIfTI-1, MetaImage, INRIMAGE-4): samples
//! of a [`ScalarType`] in either byte order, checked payload sizes, and a lazily inflated
//! gzip source that never expands past what a header justifies.

use std::io::{Read, Write};

use flate2::read::MultiGzDecoder;

use crate::error::{GeometryError, Location, Result};
use crate::io::ScalarType;
/// True when `bytes` start with the gzip magic `1f 8b`.
pub fn is_gzip(bytes: &[u8]) -> bool {
    bytes.len() >= 2 && bytes[0] == 0x1f && bytes[1] == 0x8b
}

/// Bytes of a file that may be gzip-compressed, inflated lazily: a reader asks for the prefix
/// it needs ([`Source::prefix`]) so that a small compressed file cannot expand into more
/// memory than its own header justifies.
pub(crate) enum Source<'a> {
    Plain(&'a [u8]),
    Gzip { decoder: Box<MultiGzDecoder<&'a [u8]>>, buf: Vec<u8>, finished: bool },
}

impl<'a> Source<'a> {
    pub(crate) fn new(bytes: &'a [u8]) -> Self {
        if is_gzip(bytes) {
            Source::Gzip { decoder: Box::new(MultiGzDecoder::new(bytes)), buf: Vec::new(), finished: false }
        } else {
            Source::Plain(bytes)
        }
    }

    /// At least the first `n` bytes, or all there are when the data is shorter; a corrupt
    /// gzip stream is an error located at the decompressed offset where it broke.
    pub(crate) fn prefix(&mut self, n: usize, format: &'static str) -> Result<&[u8]> {
        match self {
            Source::Plain(b) => Ok(&b[..n.min(b.len())]),
            Source::Gzip { decoder, buf, finished } => {
                if buf.len() < n && !*finished {
                    let want = (n - buf.len()) as u64;
                    let got = Read::by_ref(decoder.as_mut()).take(want).read_to_end(buf).map_err(|e| {
                        GeometryError::parse(
                            format,
                            Location::Byte(buf.len() as u64),
                            format!("gzip stream is corrupt or truncated ({e}) after {} decompressed bytes", buf.len()),
                        )
                    })?;
                    if (got as u64) < want {
                        *finished = true;
                    }
                }
                Ok(&buf[..n.min(buf.len())])
            }
        }
    }
}

/// Decodes `n` samples of type `t` from `bytes` (which must hold at least `n · size`).
pub(crate) fn decode_samples(bytes: &[u8], t: ScalarType, big_endian: bool, n: usize) -> Vec<f64> {
    macro_rules! dec {
        ($ty:ty) => {{
            const S: usize = std::mem::size_of::<$ty>();
            bytes
                .chunks_exact(S)
                .take(n)
                .map(|c| {
                    let mut a = [0u8; S];
                    a.copy_from_slice(c);
                    (if big_endian { <$ty>::from_be_bytes(a) } else { <$ty>::from_le_bytes(a) }) as f64
                })
                .collect()
        }};
    }
    match t {
        ScalarType::U8 => dec!(u8),
        ScalarType::I8 => dec!(i8),
        ScalarType::U16 => dec!(u16),
        ScalarType::I16 => dec!(i16),
        ScalarType::U32 => dec!(u32),
        ScalarType::I32 => dec!(i32),
        ScalarType::F32 => dec!(f32),
        ScalarType::F64 => dec!(f64),
    }
}

/// Encodes values as type `t`. Integer types round to nearest and saturate at the type's range
/// (NaN becomes 0), so a volume whose values do not fit its declared type is written as close
/// as the type allows rather than wrapping.
pub(crate) fn encode_samples(w: &mut dyn Write, data: &[f64], t: ScalarType, big_endian: bool) -> std::io::Result<()> {
    macro_rules! enc {
        ($ty:ty, $conv:expr) => {{
            const S: usize = std::mem::size_of::<$ty>();
            // Chunked so that a large volume is not duplicated in memory.
            let mut buf = Vec::with_capacity(S * 8192);
            for chunk in data.chunks(8192) {
                buf.clear();
                for &v in chunk {
                    let x: $ty = $conv(v);
                    buf.extend_from_slice(&if big_endian { x.to_be_bytes() } else { x.to_le_bytes() });
                }
                w.write_all(&buf)?;
            }
            Ok(())
        }};
    }
    // `as` from f64 to an integer saturates and maps NaN to 0, which is the documented policy.
    match t {
        ScalarType::U8 => enc!(u8, |v: f64| v.round() as u8),
        ScalarType::I8 => enc!(i8, |v: f64| v.round() as i8),
        ScalarType::U16 => enc!(u16, |v: f64| v.round() as u16),
        ScalarType::I16 => enc!(i16, |v: f64| v.round() as i16),
        ScalarType::U32 => enc!(u32, |v: f64| v.round() as u32),
        ScalarType::I32 => enc!(i32, |v: f64| v.round() as i32),
        ScalarType::F32 => enc!(f32, |v: f64| v as f32),
        ScalarType::F64 => enc!(f64, |v: f64| v),
    }
}

/// `nx · ny · nz · size`, or `None` on overflow.
pub(crate) fn data_size(dims: [usize; 3], size: usize) -> Option<usize> {
    dims[0].checked_mul(dims[1])?.checked_mul(dims[2])?.checked_mul(size)
}

/// Writes `header` then the volume's samples (little-endian), the whole gzip-compressed when
/// `gz`: the body of every single-file volume format here.
pub(crate) fn write_header_and_samples(
    w: &mut dyn Write,
    header: &[u8],
    v: &crate::io::Volume,
    gz: bool,
) -> std::io::Result<()> {
    if gz {
        let mut enc = flate2::write::GzEncoder::new(w, flate2::Compression::default());
        enc.write_all(header)?;
        encode_samples(&mut enc, &v.grid.data, v.scalar, false)?;
        enc.finish()?.flush()
    } else {
        w.write_all(header)?;
        encode_samples(w, &v.grid.data, v.scalar, false)?;
        w.flush()
    }
}
