//! What a renderer needs besides positions: smooth vertex normals shared by mates, tangents along the grid's rows,
//! and the file's object-space normal map re-expressed in those tangent frames (glTF, three.js and most engines only
//! take tangent-space normal maps). The glTF writer and the WASM bindings use the same functions, so both show the
//! same shading.

use super::Level;
use crate::error::{param, Result};
use crate::image::SampleGrid;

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
    normalize(cross(n, helper)).unwrap_or([1.0, 0.0, 0.0])
}

/// T projected off N and normalized, or any perpendicular when it is parallel to N.
fn orthonormal_tangent(n: V3, t: V3) -> V3 {
    normalize(sub(t, n.map(|c| c * dot(n, t)))).unwrap_or_else(|| perpendicular(n))
}

impl Level {
    /// The colour of each grid sample from an m×m base colour image (`spec/gim.md` §8): bilinear at the texel
    /// position i·(m − 1)/(n − 1), j·(m − 1)/(n − 1) the sample's texture coordinates point to. Mates get the same
    /// colour: fused samples take their class's sample's.
    pub fn vertex_colours(&self, colour_map: &SampleGrid) -> Vec<[u8; 3]> {
        let (n, m) = (self.n(), colour_map.n());
        let scale = (m - 1) as f64 / (n - 1).max(1) as f64;
        let texels = colour_map.samples();
        let at = |k: usize| -> [u8; 3] {
            let (x, y) = ((k % n) as f64 * scale, (k / n) as f64 * scale);
            let (x0, y0) = (x.floor() as usize, y.floor() as usize);
            let (x1, y1) = ((x0 + 1).min(m - 1), (y0 + 1).min(m - 1));
            let (fx, fy) = (x - x0 as f64, y - y0 as f64);
            let t = |i: usize, j: usize| texels[j * m + i].map(f64::from);
            let (a, b, c, d) = (t(x0, y0), t(x1, y0), t(x0, y1), t(x1, y1));
            [0, 1, 2].map(|q| {
                let v = (a[q] * (1.0 - fx) + b[q] * fx) * (1.0 - fy)
                    + (c[q] * (1.0 - fx) + d[q] * fx) * fy;
                v.round().clamp(0.0, 255.0) as u8
            })
        };
        (0..n * n).map(|k| at(self.fused_vertex(k))).collect()
    }

    /// Smooth unit normals per grid sample: area-weighted over the welded mesh (sums gathered on each sample's fused
    /// vertex), so mates share one normal and the cut shows no shading seam. (0, 0, 1) where the surface is
    /// degenerate.
    pub fn vertex_normals(&self) -> Vec<[f64; 3]> {
        let p = self.positions();
        let mut acc = vec![[0.0; 3]; p.len()];
        for t in self.triangles() {
            let [a, b, c] = t.map(|v| v as usize);
            let area = cross(sub(p[b], p[a]), sub(p[c], p[a]));
            for v in [a, b, c] {
                let at = self.fused_vertex(v);
                for k in 0..3 {
                    acc[at][k] += area[k];
                }
            }
        }
        (0..p.len())
            .map(|v| normalize(acc[self.fused_vertex(v)]).unwrap_or([0.0, 0.0, 1.0]))
            .collect()
    }

    /// Unit tangents per grid sample: ∂p/∂i (central differences, one-sided at the border) made orthogonal to
    /// `normals` (from [`vertex_normals`](Level::vertex_normals)). With B = N × T this is the frame that
    /// [`tangent_space_normal_map`](Level::tangent_space_normal_map) writes the texture in (glTF's TANGENT with w = 1).
    pub fn vertex_tangents(&self, normals: &[[f64; 3]]) -> Vec<[f64; 3]> {
        let n = self.n();
        let p = self.positions();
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

    /// The object-space normal map `map` (m×m, as a file stores it) as 8-bit tangent-space RGB, m×m, row by row:
    /// each texel's normal expressed in the frame the renderer interpolates over the triangle it falls on (T, B, N
    /// bilinear in the grid, re-orthonormalized), mapped from [−1, 1] to [0, 255].
    pub fn tangent_space_normal_map(
        &self,
        map: &SampleGrid,
        normals: &[[f64; 3]],
        tangents: &[[f64; 3]],
    ) -> Result<Vec<u8>> {
        let (n, m) = (self.n(), map.n());
        if m < 2 || n < 2 || normals.len() != n * n || tangents.len() != n * n {
            return param(format!(
                "a {m}×{m} normal map needs a grid of at least 2×2 with a normal and tangent per sample"
            ));
        }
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
                let local =
                    normalize([dot(s, tt), dot(s, bb), dot(s, nn)]).unwrap_or([0.0, 0.0, 1.0]);
                rgb.extend(
                    local.map(|c| ((c + 1.0) / 2.0 * 255.0).round().clamp(0.0, 255.0) as u8),
                );
            }
        }
        Ok(rgb)
    }
}

/// Everything a renderer uploads for one level, as flat arrays: what the WASM bindings hand to JavaScript and what
/// `gimcodec decode --hash` checksums, so a web build can be checked against the native one bit for bit.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RenderBuffers {
    /// x, y, z per vertex (one vertex per grid sample).
    pub positions: Vec<f32>,
    /// Smooth unit normals per vertex, shared by mates.
    pub normals: Vec<f32>,
    /// Texture coordinates per vertex: texel centres of the normal map (of an n×n texture without one).
    pub uvs: Vec<f32>,
    /// x, y, z, w = 1 per vertex for the tangent-space normal map; empty without one.
    pub tangents: Vec<f32>,
    /// Triangle indices, counter-clockwise.
    pub indices: Vec<u32>,
    /// The normal map in tangent space as RGBA8, `normal_map_size`² texels row by row; empty without one.
    pub normal_map_rgba: Vec<u8>,
    pub normal_map_size: usize,
}

impl Level {
    /// The level's [`RenderBuffers`]; `normal_map` is the file's object-space normal map, if decoded.
    pub fn render_buffers(&self, normal_map: Option<&SampleGrid>) -> Result<RenderBuffers> {
        let buffers = self.buffers();
        let normals = self.vertex_normals();
        let mut out = RenderBuffers {
            positions: buffers.positions,
            normals: normals.iter().flat_map(|v| v.map(|c| c as f32)).collect(),
            uvs: buffers.texcoords,
            indices: buffers.indices,
            ..RenderBuffers::default()
        };
        if let Some(map) = normal_map {
            let tangents = self.vertex_tangents(&normals);
            let rgb = self.tangent_space_normal_map(map, &normals, &tangents)?;
            out.normal_map_rgba = Vec::with_capacity(rgb.len() / 3 * 4);
            for t in rgb.chunks_exact(3) {
                out.normal_map_rgba
                    .extend_from_slice(&[t[0], t[1], t[2], 255]);
            }
            out.tangents = tangents
                .iter()
                .flat_map(|t| [t[0] as f32, t[1] as f32, t[2] as f32, 1.0])
                .collect();
            out.normal_map_size = map.n();
        }
        Ok(out)
    }
}

impl RenderBuffers {
    /// `crc32s` as one line, "positions 1a2b3c4d normals … normalMap none": what `gimcodec decode --hash` prints and
    /// the npm package's `hashLine` computes.
    pub fn hash_line(&self) -> String {
        let fields: Vec<String> = self
            .crc32s()
            .iter()
            .map(|(name, h)| match h {
                Some(h) => format!("{name} {h:08x}"),
                None => format!("{name} none"),
            })
            .collect();
        fields.join(" ")
    }

    /// CRC-32 of each array's little-endian bytes, named as the WASM bindings name them (`None`: empty array).
    pub fn crc32s(&self) -> [(&'static str, Option<u32>); 6] {
        fn f32s(v: &[f32]) -> Option<u32> {
            let mut c = crate::crc::Crc32::new();
            for x in v {
                c.update(&x.to_le_bytes());
            }
            (!v.is_empty()).then(|| c.finalize())
        }
        let mut idx = crate::crc::Crc32::new();
        for i in &self.indices {
            idx.update(&i.to_le_bytes());
        }
        [
            ("positions", f32s(&self.positions)),
            ("normals", f32s(&self.normals)),
            ("uvs", f32s(&self.uvs)),
            ("tangents", f32s(&self.tangents)),
            (
                "indices",
                (!self.indices.is_empty()).then(|| idx.finalize()),
            ),
            (
                "normalMap",
                (!self.normal_map_rgba.is_empty())
                    .then(|| crate::crc::crc32(&self.normal_map_rgba)),
            ),
        ]
    }
}
