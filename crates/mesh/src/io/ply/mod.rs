//! PLY (Stanford polygon format): ascii, binary little-endian and binary big-endian.
//!
//! Reading keeps `x y z` of the `vertex` element (any scalar type), the `vertex_indices` (or
//! `vertex_index`) list of `face` (polygons are fan-triangulated) and of `tristrips` (`-1`
//! restarts a strip); every other property and element is skipped and counted. Writing stores
//! `double` coordinates (exact round trips), optional per-vertex attributes and triangles.

mod header;
mod read;
mod write;

pub(crate) use read::read;
pub use write::write_ply;

/// How the body of a PLY file is encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PlyEncoding {
    /// Text, one element per line.
    Ascii,
    /// Binary, little-endian (the usual choice: compact and exact).
    BinaryLittleEndian,
    /// Binary, big-endian.
    BinaryBigEndian,
}

impl PlyEncoding {
    /// The name used on the header's `format` line.
    fn keyword(self) -> &'static str {
        match self {
            PlyEncoding::Ascii => "ascii",
            PlyEncoding::BinaryLittleEndian => "binary_little_endian",
            PlyEncoding::BinaryBigEndian => "binary_big_endian",
        }
    }

    /// The encoding named `keyword` on a `format` line.
    fn from_keyword(keyword: &[u8]) -> Option<Self> {
        [Self::Ascii, Self::BinaryLittleEndian, Self::BinaryBigEndian]
            .into_iter()
            .find(|e| e.keyword().as_bytes() == keyword)
    }
}

/// PLY integer types (allowed for list counts and indices).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum IntType {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
}

/// PLY scalar property types.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ScalarType {
    Int(IntType),
    F32,
    F64,
}

impl IntType {
    /// Size in bytes in binary encodings.
    fn size(self) -> usize {
        match self {
            IntType::I8 | IntType::U8 => 1,
            IntType::I16 | IntType::U16 => 2,
            IntType::I32 | IntType::U32 => 4,
        }
    }

    /// Decodes `bytes` (exactly [`IntType::size`] long; missing bytes read as 0).
    fn decode(self, bytes: &[u8], big_endian: bool) -> i64 {
        match self {
            IntType::I8 => i64::from(i8::from_le_bytes(array(bytes, big_endian))),
            IntType::U8 => i64::from(u8::from_le_bytes(array(bytes, big_endian))),
            IntType::I16 => i64::from(i16::from_le_bytes(array(bytes, big_endian))),
            IntType::U16 => i64::from(u16::from_le_bytes(array(bytes, big_endian))),
            IntType::I32 => i64::from(i32::from_le_bytes(array(bytes, big_endian))),
            IntType::U32 => i64::from(u32::from_le_bytes(array(bytes, big_endian))),
        }
    }
}

impl ScalarType {
    /// The type called `name` in a header (both the classic and the sized names).
    fn from_name(name: &[u8]) -> Option<Self> {
        Some(match name {
            b"char" | b"int8" => ScalarType::Int(IntType::I8),
            b"uchar" | b"uint8" => ScalarType::Int(IntType::U8),
            b"short" | b"int16" => ScalarType::Int(IntType::I16),
            b"ushort" | b"uint16" => ScalarType::Int(IntType::U16),
            b"int" | b"int32" => ScalarType::Int(IntType::I32),
            b"uint" | b"uint32" => ScalarType::Int(IntType::U32),
            b"float" | b"float32" => ScalarType::F32,
            b"double" | b"float64" => ScalarType::F64,
            _ => return None,
        })
    }

    /// Size in bytes in binary encodings.
    fn size(self) -> usize {
        match self {
            ScalarType::Int(int) => int.size(),
            ScalarType::F32 => 4,
            ScalarType::F64 => 8,
        }
    }

    /// Decodes `bytes` (exactly [`ScalarType::size`] long) as a number.
    fn decode(self, bytes: &[u8], big_endian: bool) -> f64 {
        match self {
            // Every PLY integer is exactly representable as f64.
            ScalarType::Int(int) => int.decode(bytes, big_endian) as f64,
            ScalarType::F32 => f64::from(f32::from_le_bytes(array(bytes, big_endian))),
            ScalarType::F64 => f64::from_le_bytes(array(bytes, big_endian)),
        }
    }
}

/// The first `N` bytes of `bytes` in little-endian order (reversed if `big_endian`), zero
/// padded if `bytes` is shorter (callers pass exactly `N` bytes).
fn array<const N: usize>(bytes: &[u8], big_endian: bool) -> [u8; N] {
    let mut out = [0u8; N];
    let n = bytes.len().min(N);
    out[..n].copy_from_slice(&bytes[..n]);
    if big_endian {
        out.reverse();
    }
    out
}
