//! Chunks: a type byte, a varint length, data and a CRC-32 (`spec/gim.md` §2); `END` is the type byte alone.

use crate::error::FormatError;

/// `GIM` and the format version.
pub const SIGNATURE: [u8; 4] = [b'G', b'I', b'M', super::header::FORMAT_VERSION];
/// How a version-1 file starts (`\x89GIM\r\n\x1A\n`): refused with its own message.
pub const SIGNATURE_V1: [u8; 8] = [0x89, b'G', b'I', b'M', 0x0D, 0x0A, 0x1A, 0x0A];
pub(crate) const MAX_CHUNK_LEN: u64 = (1 << 31) - 1;
/// Bytes of a chunk besides its data, for data of `len` bytes: type, length and CRC.
pub(crate) fn chunk_overhead(len: usize) -> usize {
    1 + varint_len(len as u64) + 4
}

pub const END: u8 = 0x00;
pub const HEAD: u8 = 0x01;
pub const GDAT: u8 = 0x02;
pub const META: u8 = 0x81;
pub const NHDR: u8 = 0x82;
pub const NDAT: u8 = 0x83;

/// Bit 7 clear: a decoder that does not know the type must fail; set: it skips the chunk.
pub(crate) fn is_critical(ty: u8) -> bool {
    ty & 0x80 == 0
}

pub fn type_name(ty: u8) -> String {
    match ty {
        END => "END".into(),
        HEAD => "HEAD".into(),
        GDAT => "GDAT".into(),
        META => "mETA".into(),
        NHDR => "nHDR".into(),
        NDAT => "nDAT".into(),
        t => format!("0x{t:02X}"),
    }
}

/// Bytes of the LEB128 form of `v`.
pub(crate) fn varint_len(v: u64) -> usize {
    (64 - v.max(1).leading_zeros() as usize).div_ceil(7)
}

pub(crate) fn write_varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v as u8 & 0x7F) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

/// What reading a varint found.
pub(crate) enum Varint {
    /// The value and the bytes it took.
    Value(u64, usize),
    /// The bytes end inside it.
    Cut,
}

/// Reads a LEB128 varint of at most `max_bytes` bytes in its shortest form.
pub(crate) fn read_varint(b: &[u8], max_bytes: usize, what: &str) -> Result<Varint, FormatError> {
    let mut v = 0u64;
    for (k, &byte) in b.iter().enumerate().take(max_bytes) {
        v |= u64::from(byte & 0x7F) << (7 * k);
        if byte & 0x80 == 0 {
            if k > 0 && byte == 0 {
                return Err(FormatError::Stream(format!(
                    "{what} is not written in its fewest bytes"
                )));
            }
            return Ok(Varint::Value(v, k + 1));
        }
    }
    if b.len() < max_bytes {
        Ok(Varint::Cut)
    } else {
        Err(FormatError::Stream(format!(
            "{what} is longer than {max_bytes} bytes"
        )))
    }
}

/// CRC-32 (the PNG/zlib one) of a chunk's type, length and data bytes.
pub fn crc(head_and_data: &[u8]) -> u32 {
    crate::crc::crc32(head_and_data)
}

pub fn write_chunk(out: &mut Vec<u8>, ty: u8, data: &[u8]) {
    let start = out.len();
    out.push(ty);
    write_varint(out, data.len() as u64);
    out.extend_from_slice(data);
    let c = crc(&out[start..]);
    out.extend_from_slice(&c.to_le_bytes());
}

/// One chunk as found in a (possibly cut) file.
#[derive(Debug, Clone, Copy)]
pub struct RawChunk<'a> {
    pub offset: usize,
    pub ty: u8,
    /// The declared data length.
    pub length: u32,
    /// The data that is present (all of it when `complete`).
    pub data: &'a [u8],
    /// The data and CRC are all present.
    pub complete: bool,
    pub crc_ok: bool,
    /// Bytes the whole chunk takes in the file (when complete).
    pub size: usize,
}

/// Splits a file into chunks. The last chunk of a cut file comes back with `complete = false`; a cut inside a
/// chunk's type or length field ends the list.
pub fn split_chunks(bytes: &[u8]) -> Result<Vec<RawChunk<'_>>, FormatError> {
    if !check_signature(bytes)? {
        return Err(FormatError::Truncated {
            what: "the signature",
        });
    }
    let mut chunks = Vec::new();
    let mut pos = SIGNATURE.len();
    while let Some(c) = chunk_at(bytes, pos, 0)? {
        chunks.push(c);
        if !c.complete || c.ty == END {
            break;
        }
        pos += c.size;
    }
    Ok(chunks)
}

/// Checks the signature at the start of `bytes`: `Ok(true)` when it is all there, `Ok(false)` when the bytes so
/// far are only the start of one (of this version, or of version 1, which gets its own error once it is clear).
pub(crate) fn check_signature(bytes: &[u8]) -> Result<bool, FormatError> {
    let k = bytes.len().min(SIGNATURE.len());
    let readable = super::header::OLDEST_READABLE_VERSION..=super::header::FORMAT_VERSION;
    if bytes[..k.min(3)] == SIGNATURE[..k.min(3)] && (k < 4 || readable.contains(&bytes[3])) {
        return Ok(k == SIGNATURE.len());
    }
    let v1 = bytes.len().min(5);
    if bytes[..v1] == SIGNATURE_V1[..v1] {
        return if v1 == 5 {
            Err(FormatError::Version {
                found: 1,
                supported: super::header::FORMAT_VERSION,
            })
        } else {
            Ok(false)
        };
    }
    if k == SIGNATURE.len() && bytes[..3] == SIGNATURE[..3] {
        return Err(FormatError::Version {
            found: bytes[3],
            supported: super::header::FORMAT_VERSION,
        });
    }
    Err(FormatError::Signature)
}

/// The chunk that starts at `pos` (complete, or cut by the end of `bytes`); `None` when its type and length are
/// not all there. `bytes` starts at file offset `base`: offsets in the chunk and in errors are file offsets.
pub fn chunk_at(
    bytes: &[u8],
    pos: usize,
    base: usize,
) -> Result<Option<RawChunk<'_>>, FormatError> {
    let Some(&ty) = bytes.get(pos) else {
        return Ok(None);
    };
    if ty == END {
        return Ok(Some(RawChunk {
            offset: base + pos,
            ty,
            length: 0,
            data: &[],
            complete: true,
            crc_ok: true,
            size: 1,
        }));
    }
    let what = format!("the length of the chunk at offset {}", base + pos);
    let (length, len_bytes) = match read_varint(&bytes[pos + 1..], 5, &what)? {
        Varint::Cut => return Ok(None),
        Varint::Value(v, k) => (v, k),
    };
    if length > MAX_CHUNK_LEN {
        return Err(FormatError::ChunkLength {
            chunk: type_name(ty),
            length,
        });
    }
    let start = pos + 1 + len_bytes;
    let end = start as u64 + length;
    if end + 4 > bytes.len() as u64 {
        let data = &bytes[start..(end.min(bytes.len() as u64) as usize)];
        return Ok(Some(RawChunk {
            offset: base + pos,
            ty,
            length: length as u32,
            data,
            complete: false,
            crc_ok: false,
            size: 0,
        }));
    }
    let end = end as usize;
    let stored = u32::from_le_bytes([bytes[end], bytes[end + 1], bytes[end + 2], bytes[end + 3]]);
    Ok(Some(RawChunk {
        offset: base + pos,
        ty,
        length: length as u32,
        data: &bytes[start..end],
        complete: true,
        // Fuzzers cannot forge CRC-32s; under `cfg(fuzzing)` every CRC passes so that mutated files reach the
        // header, sideband and coefficient decoders.
        crc_ok: cfg!(fuzzing) || stored == crc(&bytes[pos..end]),
        size: end + 4 - pos,
    }))
}
