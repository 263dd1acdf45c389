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

type V3 = [f64; 3];

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn normalize(a: V3) -> Option<V3> {
    let l = dot(a, a).sqrt();
    (l > 1e-300 && l.is_finite()).then(|| a.map(|c| c / l))
}

/// Any unit vector perpendicular to unit `n`.
fn perpendicular(n: V3) -> V3 {
    let helper = if n[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    normalize(cross(n, helper)).expect("n is a unit vector")
}

/// T projected off N and normalized, or any perpendicular when it is parallel to N.
fn orthonormal_tangent(n: V3, t: V3) -> V3 {
    normalize(sub(t, n.map(|c| c * dot(n, t)))).unwrap_or_else(|| perpendicular(n))
}

/// Smooth normals per grid sample: area-weighted over the welded mesh (sums gathered on each sample's fused
/// vertex), so mates share one normal.
fn vertex_normals(level: &Level) -> Vec<V3> {
    let p = level.positions();
    let mut acc = vec![[0.0; 3]; p.len()];
    for t in level.triangles() {
        let [a, b, c] = t.map(|v| v as usize);
        let area = cross(sub(p[b], p[a]), sub(p[c], p[a]));
        for v in [a, b, c] {
            let at = level.fused_vertex(v);
            for k in 0..3 {
                acc[at][k] += area[k];
            }
        }
    }
    (0..p.len())
        .map(|v| normalize(acc[level.fused_vertex(v)]).unwrap_or([0.0, 0.0, 1.0]))
        .collect()
}

/// ∂p/∂i per grid sample (central differences, one-sided at the border), made orthonormal to the normal.
fn vertex_tangents(level: &Level, normals: &[V3]) -> Vec<V3> {
    let n = level.n();
    let p = level.positions();
    (0..n * n)
        .map(|k| {
            let i = k % n;
            let (a, b) = (
                if i > 0 { k - 1 } else { k },
                if i + 1 < n { k + 1 } else { k },
            );
            orthonormal_tangent(normals[k], sub(p[b], p[a]))
        })
        .collect()
}

/// The object-space normal map as 8-bit tangent-space RGB, in the frames the renderer interpolates.
fn tangent_space_texture(
    level: &Level,
    map: &SampleGrid,
    normals: &[V3],
    tangents: &[V3],
) -> Vec<u8> {
    let (n, m) = (level.n(), map.n());
    let max = f64::from(crate::image::max_sample(map.bit_depth()));
    let scale = (n - 1) as f64 / (m - 1) as f64;
    let mut rgb = Vec::with_capacity(3 * m * m);
    for b in 0..m {
        for a in 0..m {
            // Texel (a, b) sits at grid coordinates (a, b)·(n−1)/(m−1) (spec/gim.md §8).
            let (x, y) = (a as f64 * scale, b as f64 * scale);
            let (i0, j0) = (
                (x.floor() as usize).min(n - 2),
                (y.floor() as usize).min(n - 2),
            );
            let (fx, fy) = (x - i0 as f64, y - j0 as f64);
            let corners = [
                (j0 * n + i0, (1.0 - fx) * (1.0 - fy)),
                (j0 * n + i0 + 1, fx * (1.0 - fy)),
                ((j0 + 1) * n + i0, (1.0 - fx) * fy),
                ((j0 + 1) * n + i0 + 1, fx * fy),
            ];
            let mut nn = [0.0; 3];
            let mut tt = [0.0; 3];
            for (k, w) in corners {
                for c in 0..3 {
                    nn[c] += w * normals[k][c];
                    tt[c] += w * tangents[k][c];
                }
            }
            let nn = normalize(nn).unwrap_or([0.0, 0.0, 1.0]);
            let tt = orthonormal_tangent(nn, tt);
            let bb = cross(nn, tt);
            let s = map.samples()[b * m + a].map(|v| f64::from(v) / max * 2.0 - 1.0);
            let local = normalize([dot(s, tt), dot(s, bb), dot(s, nn)]).unwrap_or([0.0, 0.0, 1.0]);
            rgb.extend(local.map(|c| ((c + 1.0) / 2.0 * 255.0).round().clamp(0.0, 255.0) as u8));
        }
    }
    rgb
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
        if level.vertex_count() > u32::MAX as usize {
            return Err(Error::Parameter("too many vertices for u32 indices".into()));
        }
        let normals = vertex_normals(level);
        // Sized once: positions and normals, texture coordinates, tangents and the texture (at most its raw size,
        // roughly), indices; growing by doubling would hold two buffers at its peak.
        let count = level.vertex_count();
        let texture = normal_map.map_or(0, |m| count * (8 + 16) + 3 * m.n() * m.n() + 1024);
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
        let mut textures = String::new();
        let mut material_texture = String::new();
        if let Some(map) = normal_map {
            let m = map.n();
            let mut uv = vec![0f32; 2 * count];
            level.write_texcoords(m, &mut uv)?;
            let v = f32_view(&mut bin, &mut views, uv);
            accessors.push(format!(
                r#"{{"bufferView":{v},"componentType":5126,"count":{count},"type":"VEC2"}}"#
            ));
            let tangents = vertex_tangents(level, &normals);
            let t4 = tangents
                .iter()
                .flat_map(|t| [t[0] as f32, t[1] as f32, t[2] as f32, 1.0]);
            let v = f32_view(&mut bin, &mut views, t4);
            accessors.push(format!(
                r#"{{"bufferView":{v},"componentType":5126,"count":{count},"type":"VEC4"}}"#
            ));
            attributes.push_str(r#","TEXCOORD_0":2,"TANGENT":3"#);
            let image = super::png::rgb8_png(
                &tangent_space_texture(level, map, &normals, &tangents),
                m,
                m,
            )?;
            let v = view(&mut bin, &mut views, &image, None);
            textures = format!(
                r#","images":[{{"bufferView":{v},"mimeType":"image/png"}}],"samplers":[{{"magFilter":9729,"minFilter":9987,"wrapS":33071,"wrapT":33071}}],"textures":[{{"sampler":0,"source":0}}]"#
            );
            material_texture = r#","normalTexture":{"index":0,"texCoord":0}"#.into();
        }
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
            r#"{{"asset":{{"version":"2.0","generator":"gimcodec {}"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0,"name":"geometry image level {}"}}],"meshes":[{{"primitives":[{{"attributes":{{{attributes}}},"indices":{index_accessor},"material":0,"mode":4}}]}}],"materials":[{{"pbrMetallicRoughness":{{"baseColorFactor":[0.8,0.8,0.8,1.0],"metallicFactor":0.0,"roughnessFactor":0.6}}{material_texture}}}],"accessors":[{}],"bufferViews":[{}]{textures},"buffers":[{{"byteLength":{}BUFFER_URI}}]}}"#,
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
