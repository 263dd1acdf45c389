//! A small software renderer for thumbnails: z-buffer, flat or Gouraud shading, a fixed three-quarter view, no GPU.
//! Front faces are shaded warm, back faces (seen through holes or cracks) dark red, so defects stay visible.

use crate::mesh::Mesh;

/// Shading of a render.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shading {
    Flat,
    Gouraud,
}

/// An RGB8 picture, row-major.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Picture {
    pub width: usize,
    pub height: usize,
    pub rgb: Vec<u8>,
}

type V3 = [f64; 3];

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn normalize(v: V3) -> V3 {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if l > 0.0 {
        v.map(|c| c / l)
    } else {
        [0.0, 0.0, 1.0]
    }
}

/// Rotation of the three-quarter view: 35° about the vertical axis, then 25° down.
fn view(p: V3) -> V3 {
    let (ay, ax) = (0.61f64, 0.44f64);
    let (x, z) = (
        p[0] * ay.cos() + p[2] * ay.sin(),
        -p[0] * ay.sin() + p[2] * ay.cos(),
    );
    let (y, z) = (
        p[1] * ax.cos() - z * ax.sin(),
        p[1] * ax.sin() + z * ax.cos(),
    );
    [x, y, z]
}

/// Renders `mesh` into a width×height picture, fitted to its bounding box, lit from the upper left.
pub fn render(mesh: &Mesh, width: usize, height: usize, shading: Shading) -> Picture {
    render_coloured(mesh, None, width, height, shading)
}

/// `render` with a colour per vertex (sRGB, interpolated across each triangle and shaded) instead of the fixed
/// clay colour; `colours` is ignored unless it has one entry per vertex.
pub fn render_coloured(
    mesh: &Mesh,
    colours: Option<&[[u8; 3]]>,
    width: usize,
    height: usize,
    shading: Shading,
) -> Picture {
    let colours = colours.filter(|c| c.len() == mesh.positions.len());
    let mut pic = Picture {
        width,
        height,
        rgb: vec![0; width * height * 3],
    };
    for (k, px) in pic.rgb.chunks_exact_mut(3).enumerate() {
        // A quiet vertical gradient background.
        let t = (k / width) as f64 / height.max(1) as f64;
        let g = (44.0 + 20.0 * t) as u8;
        px.copy_from_slice(&[g, g, g + 6]);
    }
    if mesh.triangles.is_empty() || width == 0 || height == 0 {
        return pic;
    }
    let pts: Vec<V3> = mesh.positions.iter().map(|&p| view(p)).collect();
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for t in &mesh.triangles {
        for &v in t {
            for k in 0..3 {
                lo[k] = lo[k].min(pts[v as usize][k]);
                hi[k] = hi[k].max(pts[v as usize][k]);
            }
        }
    }
    let scale = 0.9
        * (width as f64 / (hi[0] - lo[0]).max(1e-300))
            .min(height as f64 / (hi[1] - lo[1]).max(1e-300));
    let (cx, cy) = ((hi[0] + lo[0]) / 2.0, (hi[1] + lo[1]) / 2.0);
    let screen: Vec<V3> = pts
        .iter()
        .map(|p| {
            [
                (p[0] - cx) * scale + width as f64 / 2.0,
                height as f64 / 2.0 - (p[1] - cy) * scale,
                p[2],
            ]
        })
        .collect();
    let light = normalize([-0.4, 0.6, 0.7]);
    let shade = |n: V3| -> f64 {
        0.18 + 0.82 * (n[0] * light[0] + n[1] * light[1] + n[2] * light[2]).abs()
    };
    // Vertex normals in view space for Gouraud shading.
    let vertex_normals: Vec<V3> = if shading == Shading::Gouraud {
        let mut acc = vec![[0.0; 3]; pts.len()];
        for t in &mesh.triangles {
            let n = cross(
                sub(pts[t[1] as usize], pts[t[0] as usize]),
                sub(pts[t[2] as usize], pts[t[0] as usize]),
            );
            for &v in t {
                for k in 0..3 {
                    acc[v as usize][k] += n[k];
                }
            }
        }
        acc.into_iter().map(normalize).collect()
    } else {
        Vec::new()
    };
    let mut depth = vec![f64::NEG_INFINITY; width * height];
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|v| screen[v as usize]);
        let face_n = normalize(cross(
            sub(pts[t[1] as usize], pts[t[0] as usize]),
            sub(pts[t[2] as usize], pts[t[0] as usize]),
        ));
        let front = face_n[2] > 0.0;
        let den = (b[1] - c[1]) * (a[0] - c[0]) + (c[0] - b[0]) * (a[1] - c[1]);
        if den.abs() < 1e-12 {
            continue;
        }
        let x0 = a[0].min(b[0]).min(c[0]).floor().max(0.0) as usize;
        let x1 = (a[0].max(b[0]).max(c[0]).ceil() as i64).min(width as i64 - 1);
        let y0 = a[1].min(b[1]).min(c[1]).floor().max(0.0) as usize;
        let y1 = (a[1].max(b[1]).max(c[1]).ceil() as i64).min(height as i64 - 1);
        for y in y0 as i64..=y1 {
            for x in x0 as i64..=x1 {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                let l0 = ((b[1] - c[1]) * (px - c[0]) + (c[0] - b[0]) * (py - c[1])) / den;
                let l1 = ((c[1] - a[1]) * (px - c[0]) + (a[0] - c[0]) * (py - c[1])) / den;
                let l2 = 1.0 - l0 - l1;
                if l0 < 0.0 || l1 < 0.0 || l2 < 0.0 {
                    continue;
                }
                let z = l0 * a[2] + l1 * b[2] + l2 * c[2];
                let k = y as usize * width + x as usize;
                if z <= depth[k] {
                    continue;
                }
                depth[k] = z;
                let s = match shading {
                    Shading::Flat => shade(face_n),
                    Shading::Gouraud => {
                        let [na, nb, nc] = t.map(|v| vertex_normals[v as usize]);
                        shade(normalize(
                            [0, 1, 2].map(|i| l0 * na[i] + l1 * nb[i] + l2 * nc[i]),
                        ))
                    }
                };
                let rgb = if let (true, Some(cs)) = (front, colours) {
                    let [ca, cb, cc] = t.map(|v| cs[v as usize].map(f64::from));
                    [0, 1, 2].map(|i| (l0 * ca[i] + l1 * cb[i] + l2 * cc[i]) * (0.15 + 0.85 * s))
                } else if front {
                    [225.0 * s + 10.0, 205.0 * s + 10.0, 170.0 * s + 8.0]
                } else {
                    [150.0 * s + 30.0, 30.0, 30.0]
                };
                pic.rgb[3 * k..3 * k + 3].copy_from_slice(&rgb.map(|v| v.clamp(0.0, 255.0) as u8));
            }
        }
    }
    pic
}
