//! Chunks: length, type, data and CRC-32 (`spec/gim.md` §2).

use crate::error::FormatError;

pub const SIGNATURE: [u8; 8] = [0x89, b'G', b'I', b'M', 0x0D, 0x0A, 0x1A, 0x0A];
pub const MAX_CHUNK_LEN: u64 = (1 << 31) - 1;
/// Length, type and CRC.
pub const CHUNK_OVERHEAD: usize = 12;

pub const GHDR: [u8; 4] = *b"GHDR";
pub const SIDE: [u8; 4] = *b"SIDE";
pub const META: [u8; 4] = *b"mETA";
pub const GDAT: [u8; 4] = *b"GDAT";
pub const NHDR: [u8; 4] = *b"nHDR";
pub const NDAT: [u8; 4] = *b"nDAT";
pub const GEND: [u8; 4] = *b"GEND";

pub fn is_critical(ty: [u8; 4]) -> bool {
    ty[0] & 0x20 == 0
}

pub fn type_name(ty: [u8; 4]) -> String {
    ty.iter()
        .map(|&b| {
            if b.is_ascii_graphic() {
                char::from(b)
            } else {
                '?'
            }
        })
        .collect()
}

pub fn crc(ty: [u8; 4], data: &[u8]) -> u32 {
    let mut h = crc32fast::Hasher::new();
    h.update(&ty);
    h.update(data);
    h.finalize()
}

pub fn write_chunk(out: &mut Vec<u8>, ty: [u8; 4], data: &[u8]) {
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out.extend_from_slice(&ty);
    out.extend_from_slice(data);
    out.extend_from_slice(&crc(ty, data).to_le_bytes());
}

/// One chunk as found in a (possibly cut) file.
#[derive(Debug, Clone, Copy)]
pub struct RawChunk<'a> {
    pub offset: usize,
    pub ty: [u8; 4],
    /// The declared data length.
    pub length: u32,
    /// The data that is present (all of it when `complete`).
    pub data: &'a [u8],
    /// The data and CRC are all present.
    pub complete: bool,
    pub crc_ok: bool,
}

/// Splits a file into chunks. The last chunk of a cut file comes back with `complete = false`; a cut inside a
/// chunk's length or type field ends the list.
pub fn split_chunks(bytes: &[u8]) -> Result<Vec<RawChunk<'_>>, FormatError> {
    if bytes.len() < SIGNATURE.len() {
        return if SIGNATURE.starts_with(bytes) {
            Err(FormatError::Truncated {
                what: "the signature",
            })
        } else {
            Err(FormatError::Signature)
        };
    }
    if bytes[..8] != SIGNATURE {
        return Err(FormatError::Signature);
    }
    let mut chunks = Vec::new();
    let mut pos = 8;
    while let Some(c) = chunk_at(bytes, pos, 0)? {
        chunks.push(c);
        if !c.complete {
            break;
        }
        pos += CHUNK_OVERHEAD + c.data.len();
    }
    Ok(chunks)
}

/// The chunk that starts at `pos` (complete, or cut by the end of `bytes`); `None` when fewer than the 8 bytes
/// of its length and type are there. `bytes` starts at file offset `base`: offsets in the chunk and in errors are
/// file offsets.
pub fn chunk_at(
    bytes: &[u8],
    pos: usize,
    base: usize,
) -> Result<Option<RawChunk<'_>>, FormatError> {
    if bytes.len().saturating_sub(pos) < 8 {
        return Ok(None);
    }
    let length = u32::from_le_bytes(bytes[pos..pos + 4].try_into().expect("4 bytes"));
    let ty: [u8; 4] = bytes[pos + 4..pos + 8].try_into().expect("4 bytes");
    if !ty.iter().all(|b| b.is_ascii_alphabetic()) {
        return Err(FormatError::ChunkOrder(format!(
            "bytes at offset {} are not a chunk type ({:02X?})",
            base + pos + 4,
            ty
        )));
    }
    if u64::from(length) > MAX_CHUNK_LEN {
        return Err(FormatError::ChunkLength {
            chunk: type_name(ty),
            length: u64::from(length),
        });
    }
    let start = pos + 8;
    let end = start as u64 + u64::from(length);
    if end + 4 > bytes.len() as u64 {
        let data = &bytes[start..(end.min(bytes.len() as u64) as usize)];
        return Ok(Some(RawChunk {
            offset: base + pos,
            ty,
            length,
            data,
            complete: false,
            crc_ok: false,
        }));
    }
    let end = end as usize;
    let data = &bytes[start..end];
    let stored = u32::from_le_bytes(bytes[end..end + 4].try_into().expect("4 bytes"));
    Ok(Some(RawChunk {
        offset: base + pos,
        ty,
        length,
        data,
        complete: true,
        crc_ok: stored == crc(ty, data),
    }))
}
