//! glTF 2.0 output: one mip level of a decoded surface as a single triangle mesh, with the normal map as a
//! tangent-space normal texture (glTF has no object-space normal maps), as binary `.glb` or as a self-contained
//! `.gltf` (the buffer embedded as a base64 data URI).
//!
//! Vertices are the level's grid samples (one per sample, so each carries its own texture coordinates); mates along
//! the cut have bit-identical positions and share one normal, so the surface shows no crack or shading seam.
//! The texture is the file's object-space normal map re-expressed in the tangent frame (T along +i, B = N × T, N
//! the smooth vertex normal) that the renderer interpolates over each triangle.

use crate::error::{Error, Result};
use crate::image::SampleGrid;
use crate::reconstruct::Level;
use std::fmt::Write as _;

/// A glTF asset ready to be written: its JSON (without the buffer) and its binary buffer.
#[derive(Debug, Clone)]
pub struct Gltf {
    json_without_buffer_uri: String,
    bin: Vec<u8>,
}

/// Appends `data` to the buffer as one view (4-byte aligned); returns its index.
fn view(bin: &mut Vec<u8>, views: &mut Vec<String>, data: &[u8], target: Option<u32>) -> usize {
    view_of(bin, views, target, |bin| bin.extend_from_slice(data))
}

/// `view` of what `fill` appends, written straight into the buffer (no copy of each attribute on the way).
fn view_of(
    bin: &mut Vec<u8>,
    views: &mut Vec<String>,
    target: Option<u32>,
    fill: impl FnOnce(&mut Vec<u8>),
) -> usize {
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let start = bin.len();
    fill(bin);
    let target = target.map_or(String::new(), |t| format!(r#","target":{t}"#));
    views.push(format!(
        r#"{{"buffer":0,"byteOffset":{start},"byteLength":{}{target}}}"#,
        bin.len() - start
    ));
    views.len() - 1
}

/// A view of little-endian f32 values.
fn f32_view(
    bin: &mut Vec<u8>,
    views: &mut Vec<String>,
    values: impl IntoIterator<Item = f32>,
) -> usize {
    view_of(bin, views, Some(34962), |bin| {
        for v in values {
            bin.extend_from_slice(&v.to_le_bytes());
        }
    })
}

impl Gltf {
    /// Builds the asset for one level; `normal_map` (the file's, object space) becomes the normal texture.
    pub fn new(level: &Level, normal_map: Option<&SampleGrid>) -> Result<Gltf> {
        Gltf::with_colour(level, normal_map, None)
    }

    /// `new` with a base colour image (8-bit sRGB, `spec/gim.md` §8) as the material's `baseColorTexture`.
    pub fn with_colour(
        level: &Level,
        normal_map: Option<&SampleGrid>,
        colour_map: Option<&SampleGrid>,
    ) -> Result<Gltf> {
        if level.vertex_count() > u32::MAX as usize {
            return Err(Error::Parameter("too many vertices for u32 indices".into()));
        }
        let normals = level.vertex_normals();
        // Sized once: positions and normals, texture coordinates, tangents and the texture (at most its raw size,
        // roughly), indices; growing by doubling would hold two buffers at its peak.
        let count = level.vertex_count();
        let texture = [normal_map, colour_map]
            .iter()
            .flatten()
            .map(|m| count * (8 + 16) + 3 * m.n() * m.n() + 1024)
            .sum::<usize>();
        let mut bin = Vec::with_capacity(count * 24 + texture + level.index_count() * 4 + 16);
        let mut views = Vec::new();
        let mut accessors = Vec::new();
        let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
        for p in level.positions() {
            for c in 0..3 {
                lo[c] = lo[c].min(p[c] as f32);
                hi[c] = hi[c].max(p[c] as f32);
            }
        }
        let positions = level.positions().iter().flat_map(|p| p.map(|c| c as f32));
        let v = f32_view(&mut bin, &mut views, positions);
        accessors.push(format!(
            r#"{{"bufferView":{v},"componentType":5126,"count":{count},"type":"VEC3","min":[{},{},{}],"max":[{},{},{}]}}"#,
            lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]
        ));
        let normal_f32 = normals.iter().flat_map(|n| n.map(|c| c as f32));
        let v = f32_view(&mut bin, &mut views, normal_f32);
        accessors.push(format!(
            r#"{{"bufferView":{v},"componentType":5126,"count":{count},"type":"VEC3"}}"#
        ));
        let mut attributes = String::from(r#""POSITION":0,"NORMAL":1"#);
        // One TEXCOORD set per texture size (the normal map's and the base colour's usually share one).
        let mut texcoord_sets: Vec<usize> = Vec::new();
        let mut texcoords = |m: usize,
                             bin: &mut Vec<u8>,
                             views: &mut Vec<String>,
                             accessors: &mut Vec<String>,
                             attributes: &mut String|
         -> Result<usize> {
            if let Some(k) = texcoord_sets.iter().position(|&s| s == m) {
                return Ok(k);
            }
            let mut uv = vec![0f32; 2 * count];
            level.write_texcoords(m, &mut uv)?;
            let v = f32_view(bin, views, uv);
            accessors.push(format!(
                r#"{{"bufferView":{v},"componentType":5126,"count":{count},"type":"VEC2"}}"#
            ));
            let k = texcoord_sets.len();
            write!(attributes, r#","TEXCOORD_{k}":{}"#, accessors.len() - 1)
                .expect("writing to a String");
            texcoord_sets.push(m);
            Ok(k)
        };
        let mut images = Vec::new();
        let mut material_texture = String::new();
        if let Some(map) = normal_map {
            let m = map.n();
            let set = texcoords(m, &mut bin, &mut views, &mut accessors, &mut attributes)?;
            let tangents = level.vertex_tangents(&normals);
            let t4 = tangents
                .iter()
                .flat_map(|t| [t[0] as f32, t[1] as f32, t[2] as f32, 1.0]);
            let v = f32_view(&mut bin, &mut views, t4);
            accessors.push(format!(
                r#"{{"bufferView":{v},"componentType":5126,"count":{count},"type":"VEC4"}}"#
            ));
            write!(attributes, r#","TANGENT":{}"#, accessors.len() - 1)
                .expect("writing to a String");
            let image = super::png::rgb8_png(
                &level.tangent_space_normal_map(map, &normals, &tangents)?,
                m,
                m,
            )?;
            let v = view(&mut bin, &mut views, &image, None);
            images.push(v);
            write!(
                material_texture,
                r#","normalTexture":{{"index":{},"texCoord":{set}}}"#,
                images.len() - 1
            )
            .expect("writing to a String");
        }
        let mut base_colour = String::from(r#""baseColorFactor":[0.8,0.8,0.8,1.0]"#);
        if let Some(map) = colour_map {
            let m = map.n();
            if map.bit_depth() != 8 {
                return Err(Error::Parameter(format!(
                    "a base colour image is 8-bit, not {}",
                    map.bit_depth()
                )));
            }
            let set = texcoords(m, &mut bin, &mut views, &mut accessors, &mut attributes)?;
            let rgb: Vec<u8> = map
                .samples()
                .iter()
                .flat_map(|s| s.map(|c| c as u8))
                .collect();
            let v = view(
                &mut bin,
                &mut views,
                &super::png::rgb8_png(&rgb, m, m)?,
                None,
            );
            images.push(v);
            base_colour = format!(
                r#""baseColorFactor":[1.0,1.0,1.0,1.0],"baseColorTexture":{{"index":{},"texCoord":{set}}}"#,
                images.len() - 1
            );
        }
        let textures = if images.is_empty() {
            String::new()
        } else {
            format!(
                r#","images":[{}],"samplers":[{{"magFilter":9729,"minFilter":9987,"wrapS":33071,"wrapT":33071}}],"textures":[{}]"#,
                images
                    .iter()
                    .map(|v| format!(r#"{{"bufferView":{v},"mimeType":"image/png"}}"#))
                    .collect::<Vec<_>>()
                    .join(","),
                (0..images.len())
                    .map(|k| format!(r#"{{"sampler":0,"source":{k}}}"#))
                    .collect::<Vec<_>>()
                    .join(",")
            )
        };
        let v = view_of(&mut bin, &mut views, Some(34963), |bin| {
            for i in level.triangles().iter().flatten() {
                bin.extend_from_slice(&i.to_le_bytes());
            }
        });
        let index_accessor = accessors.len();
        accessors.push(format!(
            r#"{{"bufferView":{v},"componentType":5125,"count":{},"type":"SCALAR"}}"#,
            level.index_count()
        ));
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        let mut json = String::new();
        write!(
            json,
            r#"{{"asset":{{"version":"2.0","generator":"gimcodec {}"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0,"name":"geometry image level {}"}}],"meshes":[{{"primitives":[{{"attributes":{{{attributes}}},"indices":{index_accessor},"material":0,"mode":4}}]}}],"materials":[{{"pbrMetallicRoughness":{{{base_colour},"metallicFactor":0.0,"roughnessFactor":0.6}}{material_texture}}}],"accessors":[{}],"bufferViews":[{}]{textures},"buffers":[{{"byteLength":{}BUFFER_URI}}]}}"#,
            env!("CARGO_PKG_VERSION"),
            level.index(),
            accessors.join(","),
            views.join(","),
            bin.len()
        )
        .expect("writing to a String");
        Ok(Gltf {
            json_without_buffer_uri: json,
            bin,
        })
    }

    /// An untextured asset of render buffers (positions, normals, indices; one primitive): what a file of several
    /// charts decodes to (`Decoded::render_buffers`), every part in one mesh.
    pub fn from_render_buffers(b: &crate::RenderBuffers, name: &str) -> Result<Gltf> {
        let count = b.positions.len() / 3;
        if b.normals.len() != b.positions.len() || b.indices.iter().any(|&i| i as usize >= count) {
            return Err(Error::Parameter(
                "render buffers of different lengths, or an index past the vertices".into(),
            ));
        }
        let mut bin = Vec::with_capacity(count * 24 + b.indices.len() * 4 + 16);
        let mut views = Vec::new();
        let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
        for p in b.positions.chunks_exact(3) {
            for c in 0..3 {
                lo[c] = lo[c].min(p[c]);
                hi[c] = hi[c].max(p[c]);
            }
        }
        let vp = f32_view(&mut bin, &mut views, b.positions.iter().copied());
        let vn = f32_view(&mut bin, &mut views, b.normals.iter().copied());
        let vi = view_of(&mut bin, &mut views, Some(34963), |bin| {
            for i in &b.indices {
                bin.extend_from_slice(&i.to_le_bytes());
            }
        });
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        let name = name.replace(['"', '\\'], "");
        let json = format!(
            r#"{{"asset":{{"version":"2.0","generator":"gimcodec {}"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0,"name":"{name}"}}],"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"NORMAL":1}},"indices":2,"material":0,"mode":4}}]}}],"materials":[{{"pbrMetallicRoughness":{{"baseColorFactor":[0.8,0.8,0.8,1.0],"metallicFactor":0.0,"roughnessFactor":0.6}}}}],"accessors":[{{"bufferView":{vp},"componentType":5126,"count":{count},"type":"VEC3","min":[{},{},{}],"max":[{},{},{}]}},{{"bufferView":{vn},"componentType":5126,"count":{count},"type":"VEC3"}},{{"bufferView":{vi},"componentType":5125,"count":{},"type":"SCALAR"}}],"bufferViews":[{}],"buffers":[{{"byteLength":{}BUFFER_URI}}]}}"#,
            env!("CARGO_PKG_VERSION"),
            lo[0],
            lo[1],
            lo[2],
            hi[0],
            hi[1],
            hi[2],
            b.indices.len(),
            views.join(","),
            bin.len()
        );
        Ok(Gltf {
            json_without_buffer_uri: json,
            bin,
        })
    }

    /// The binary container: header, JSON chunk, BIN chunk.
    pub fn to_glb(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.bin.len() + self.json_without_buffer_uri.len() + 28);
        self.write_glb(&mut out)
            .expect("writing to a Vec cannot fail");
        out
    }

    /// `to_glb` streamed to `w`, without a copy of the buffer in memory.
    pub fn write_glb<W: std::io::Write>(&self, mut w: W) -> std::io::Result<()> {
        let mut json = self
            .json_without_buffer_uri
            .replace("BUFFER_URI", "")
            .into_bytes();
        while !json.len().is_multiple_of(4) {
            json.push(b' ');
        }
        let total = 12 + 8 + json.len() + 8 + self.bin.len();
        w.write_all(b"glTF")?;
        w.write_all(&2u32.to_le_bytes())?;
        w.write_all(&(total as u32).to_le_bytes())?;
        w.write_all(&(json.len() as u32).to_le_bytes())?;
        w.write_all(b"JSON")?;
        w.write_all(&json)?;
        w.write_all(&(self.bin.len() as u32).to_le_bytes())?;
        w.write_all(b"BIN\0")?;
        w.write_all(&self.bin)
    }

    /// A self-contained `.gltf`: JSON with the buffer as a base64 data URI.
    pub fn to_gltf_json(&self) -> String {
        let uri = format!(
            r#","uri":"data:application/octet-stream;base64,{}""#,
            base64(&self.bin)
        );
        self.json_without_buffer_uri.replace("BUFFER_URI", &uri)
    }
}

fn base64(data: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(data.len().div_ceil(3) * 4);
    for chunk in data.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let v = u32::from(b[0]) << 16 | u32::from(b[1]) << 8 | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(char::from(ALPHABET[(v >> (18 - 6 * k) & 63) as usize]));
            } else {
                out.push('=');
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    #[test]
    fn base64_matches_rfc4648_vectors() {
        for (i, o) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(super::base64(i.as_bytes()), o);
        }
    }
}
