//! WebAssembly bindings of gimcodec's decoder (wasm-bindgen): the push-style [`gimcodec::Decoder`] as
//! `RawDecoder`, a one-shot `decode`, and decoded mip levels as typed arrays ready for WebGL/three.js buffers.
//!
//! These are the raw bindings; `bindings/npm` wraps them in an ES module with TypeScript types, a Web Worker mode and
//! a three.js loader. No parsing happens here: every byte goes through the same library code as the native decoder
//! (so a web build cannot disagree with it), and no `unsafe` is added.

#![forbid(unsafe_code)]

use gimcodec::{DecodeOptions, Decoder, Limits, Status};
use wasm_bindgen::prelude::*;

fn js_error(e: gimcodec::Error) -> JsError {
    JsError::new(&e.to_string())
}

/// Decoder options: limits (checked before anything is allocated for a header's sizes; 0 takes the library's
/// default), strictness, and whether to decode the normal map.
fn options(max_n: u32, max_alloc_mib: u32, strict: bool, normal_map: bool) -> DecodeOptions {
    let d = Limits::default();
    let max_n = if max_n == 0 { d.max_n } else { max_n as usize };
    let max_alloc = if max_alloc_mib == 0 {
        d.max_alloc
    } else {
        u64::from(max_alloc_mib) << 20
    };
    DecodeOptions::default()
        .with_strict(strict)
        .with_normal_map(normal_map)
        // The base colour image is not returned to JavaScript yet: not decoding it saves the time.
        .with_colour_map(false)
        .with_limits(Limits::new(max_n, max_alloc))
}

/// The limits a decoder uses when none are given: largest grid side and MiB of decode buffers.
#[wasm_bindgen(js_name = defaultLimits)]
pub fn default_limits() -> Vec<u32> {
    let l = Limits::default();
    vec![l.max_n as u32, (l.max_alloc >> 20) as u32]
}

/// What the header of a file says, once it has arrived.
#[wasm_bindgen]
pub struct HeaderInfo {
    /// Samples per side of the geometry image.
    pub n: u32,
    /// Bits per sample.
    #[wasm_bindgen(js_name = bitDepth)]
    pub bit_depth: u32,
    /// Wavelet levels of the geometry stream.
    #[wasm_bindgen(js_name = waveletLevels)]
    pub wavelet_levels: u32,
    /// Mip levels the surface has (0 = full resolution up to `mipLevels − 1`).
    #[wasm_bindgen(js_name = mipLevels)]
    pub mip_levels: u32,
    /// The file has a sideband, so the cut is fused crack-free.
    #[wasm_bindgen(js_name = hasSideband)]
    pub has_sideband: bool,
    /// Side of the normal map, 0 when the file has none.
    #[wasm_bindgen(js_name = normalMapSize)]
    pub normal_map_size: u32,
}

/// One decoded mip level as engine buffers. Each `take*` moves its array out to JavaScript (one copy, into JS
/// memory) and leaves an empty one behind, so a level's memory is freed as it is handed over.
#[wasm_bindgen]
pub struct MeshData {
    positions: Vec<f32>,
    normals: Vec<f32>,
    uvs: Vec<f32>,
    tangents: Vec<f32>,
    indices: Vec<u32>,
    normal_map: Vec<u8>,
    /// Samples per side of this level.
    pub n: u32,
    /// The mip level.
    pub level: u32,
    /// Side of the RGBA normal-map texture, 0 when there is none.
    #[wasm_bindgen(js_name = normalMapSize)]
    pub normal_map_size: u32,
    /// Decisions of the geometry stream decoded.
    pub decisions: f64,
    /// Every bit plane of the geometry stream was decoded.
    pub complete: bool,
}

#[wasm_bindgen]
impl MeshData {
    /// x, y, z per vertex (one vertex per grid sample; mates along the cut have identical positions).
    #[wasm_bindgen(js_name = takePositions)]
    pub fn take_positions(&mut self) -> Vec<f32> {
        std::mem::take(&mut self.positions)
    }

    /// Smooth unit normals per vertex, shared by mates.
    #[wasm_bindgen(js_name = takeNormals)]
    pub fn take_normals(&mut self) -> Vec<f32> {
        std::mem::take(&mut self.normals)
    }

    /// Texture coordinates per vertex: texel centres of the normal map (of an n×n texture when there is none).
    #[wasm_bindgen(js_name = takeUvs)]
    pub fn take_uvs(&mut self) -> Vec<f32> {
        std::mem::take(&mut self.uvs)
    }

    /// x, y, z, w tangents per vertex (w = 1) for the tangent-space normal map; empty when there is none.
    #[wasm_bindgen(js_name = takeTangents)]
    pub fn take_tangents(&mut self) -> Vec<f32> {
        std::mem::take(&mut self.tangents)
    }

    /// Triangle indices, counter-clockwise.
    #[wasm_bindgen(js_name = takeIndices)]
    pub fn take_indices(&mut self) -> Vec<u32> {
        std::mem::take(&mut self.indices)
    }

    /// The normal map in tangent space as RGBA8, `normalMapSize`² texels row by row; empty when there is none.
    #[wasm_bindgen(js_name = takeNormalMap)]
    pub fn take_normal_map(&mut self) -> Vec<u8> {
        std::mem::take(&mut self.normal_map)
    }
}

/// The mesh of a decoded file at mip level `level` (a file of several charts: all of them, `Decoded::render_buffers`).
fn decoded_mesh_data(d: gimcodec::Decoded, level: u32) -> Result<MeshData, JsError> {
    let stats = (d.stats.decisions, d.stats.complete);
    let n = d.image.n() as u32;
    let b = d.render_buffers(level as usize).map_err(js_error)?;
    Ok(MeshData {
        positions: b.positions,
        normals: b.normals,
        uvs: b.uvs,
        tangents: b.tangents,
        indices: b.indices,
        normal_map: b.normal_map_rgba,
        n: if level == 0 {
            n
        } else {
            (n - 1) / (1 << level.min(31)) + 1
        },
        level,
        normal_map_size: b.normal_map_size as u32,
        decisions: stats.0 as f64,
        complete: stats.1,
    })
}

/// The push-style decoder: `feed` bytes as they arrive, `current(level)` for the best mesh so far.
#[wasm_bindgen]
pub struct RawDecoder {
    inner: Decoder,
    fed: f64,
}

#[wasm_bindgen]
impl RawDecoder {
    /// A decoder with limits (largest grid side, MiB of decode buffers; 0 for the defaults), strictness (refuse cut files) and whether
    /// to decode the normal map.
    #[wasm_bindgen(constructor)]
    pub fn new(max_n: u32, max_alloc_mib: u32, strict: bool, normal_map: bool) -> RawDecoder {
        RawDecoder {
            inner: Decoder::new(options(max_n, max_alloc_mib, strict, normal_map)),
            fed: 0.0,
        }
    }

    /// Takes the next bytes of the file; returns "complete", "better" (a new segment was decoded), "header" (the
    /// header became readable) or "more" (nothing new yet). Throws on a malformed file, and again on every later
    /// call.
    pub fn feed(&mut self, bytes: &[u8]) -> Result<String, JsError> {
        let status = self.inner.feed(bytes).map_err(js_error)?;
        self.fed += bytes.len() as f64;
        Ok(match status {
            Status::Complete => "complete",
            Status::BetterImage => "better",
            Status::HeaderReady => "header",
            Status::NeedMoreData => "more",
        }
        .into())
    }

    /// Says no more bytes will come: a cut file then decodes as far as its bytes go (unless strict); one that ends
    /// before its header throws.
    pub fn finish(&mut self) -> Result<(), JsError> {
        self.inner.finish().map_err(js_error)
    }

    /// Bytes fed so far.
    #[wasm_bindgen(getter, js_name = bytesFed)]
    pub fn bytes_fed(&self) -> f64 {
        self.fed
    }

    /// `END` has been read.
    #[wasm_bindgen(getter, js_name = isComplete)]
    pub fn is_complete(&self) -> bool {
        self.inner.is_complete()
    }

    /// The header, once it (and the sideband) has arrived.
    pub fn header(&self) -> Option<HeaderInfo> {
        let h = self.inner.header()?;
        let mip_levels = self.inner.level_count()?;
        Some(HeaderInfo {
            n: h.stream.n as u32,
            bit_depth: u32::from(h.stream.bit_depth),
            wavelet_levels: h.stream.levels as u32,
            mip_levels: mip_levels as u32,
            has_sideband: self.inner.sideband().is_some(),
            normal_map_size: self.inner.normal_header().map_or(0, |p| p.n as u32),
        })
    }

    /// The file's metadata (§4) as alternating keys and values.
    pub fn metadata(&self) -> Vec<String> {
        self.inner
            .metadata()
            .iter()
            .flat_map(|(k, v)| [k.clone(), v.clone()])
            .collect()
    }

    /// The best mesh of mip level `level` the bytes so far give (fused), or undefined before the header.
    pub fn current(&mut self, level: u32) -> Result<Option<MeshData>, JsError> {
        let Some(d) = self.inner.snapshot().map_err(js_error)? else {
            return Ok(None);
        };
        decoded_mesh_data(d, level).map(Some)
    }
}

/// Decodes a whole (or cut) file at mip level `level` in one call.
#[wasm_bindgen]
pub fn decode(
    bytes: &[u8],
    level: u32,
    max_n: u32,
    max_alloc_mib: u32,
    strict: bool,
    normal_map: bool,
) -> Result<MeshData, JsError> {
    let d = gimcodec::decode(bytes, &options(max_n, max_alloc_mib, strict, normal_map))
        .map_err(js_error)?;
    decoded_mesh_data(d, level)
}
