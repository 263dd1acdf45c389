//! The paper's error metric: PSNR = 20·log10(bbox diagonal of the original / d), with d the symmetric rms surface
//! distance — the larger of the two one-sided rms distances, each measured from dense area-uniform samples of one
//! surface to the other with exact point-to-triangle distances through a bounding-volume hierarchy.

use crate::mesh::Mesh;

/// Distances between two surfaces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceDistance {
    /// rms distance from samples of A to B, and of B to A.
    pub rms_ab: f64,
    pub rms_ba: f64,
    /// Largest sampled distance either way (the sampled Hausdorff distance).
    pub hausdorff: f64,
    /// Bounding-box diagonal of A.
    pub diagonal: f64,
    pub samples: usize,
}

impl SurfaceDistance {
    pub fn rms(&self) -> f64 {
        self.rms_ab.max(self.rms_ba)
    }

    /// 20·log10(diagonal / symmetric rms); infinite for identical surfaces.
    pub fn psnr(&self) -> f64 {
        20.0 * (self.diagonal / self.rms()).log10()
    }
}

type V3 = [f64; 3];

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn add_scaled(a: V3, b: V3, s: f64) -> V3 {
    [a[0] + b[0] * s, a[1] + b[1] * s, a[2] + b[2] * s]
}
fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Folded quads of an n×n grid of positions (raster order): cells where both diagonal splits give two triangles
/// facing opposite ways, i.e. the sampled surface doubles back inside the cell whichever way it is triangulated.
/// A degenerate triangle (zero normal) faces no way, so a split with one does not fold.
pub fn folded_quads(n: usize, positions: &[[f64; 3]]) -> usize {
    assert_eq!(positions.len(), n * n, "folded_quads needs n×n positions");
    let mut folded = 0;
    for j in 0..n.saturating_sub(1) {
        for i in 0..n - 1 {
            let at = |k: usize| positions[k];
            if cell_folds(
                at(j * n + i),
                at(j * n + i + 1),
                at((j + 1) * n + i),
                at((j + 1) * n + i + 1),
            ) {
                folded += 1;
            }
        }
    }
    folded
}

/// Whether the grid cell with corners p00, p10 (next in i), p01 (next in j) and p11 folds: both diagonal splits give
/// two triangles facing opposite ways (`folded_quads`).
pub fn cell_folds(p00: V3, p10: V3, p01: V3, p11: V3) -> bool {
    let normal = |a: V3, b: V3, c: V3| cross(sub(b, a), sub(c, a));
    let opposed = |u: V3, v: V3| dot(u, v) < 0.0;
    opposed(normal(p00, p10, p11), normal(p00, p11, p01))
        && opposed(normal(p00, p10, p01), normal(p10, p11, p01))
}

/// Where on triangle abc the point nearest p lies (Ericson, Real-Time Collision Detection §5.1.5).
#[derive(Debug, Clone, Copy)]
enum Nearest {
    A,
    B,
    C,
    /// On edge ab at a + t·(b − a).
    Ab(f64),
    /// On edge ac at a + t·(c − a).
    Ac(f64),
    /// On edge bc at b + t·(c − b).
    Bc(f64),
    /// Inside, at a + v·(b − a) + w·(c − a).
    Face(f64, f64),
}

fn nearest_on_triangle(p: V3, a: V3, b: V3, c: V3) -> Nearest {
    let (ab, ac, ap) = (sub(b, a), sub(c, a), sub(p, a));
    let (d1, d2) = (dot(ab, ap), dot(ac, ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return Nearest::A;
    }
    let bp = sub(p, b);
    let (d3, d4) = (dot(ab, bp), dot(ac, bp));
    if d3 >= 0.0 && d4 <= d3 {
        return Nearest::B;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return Nearest::Ab(d1 / (d1 - d3));
    }
    let cp = sub(p, c);
    let (d5, d6) = (dot(ab, cp), dot(ac, cp));
    if d6 >= 0.0 && d5 <= d6 {
        return Nearest::C;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return Nearest::Ac(d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return Nearest::Bc((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    Nearest::Face(vb * denom, vc * denom)
}

impl Nearest {
    fn point(self, a: V3, b: V3, c: V3) -> V3 {
        match self {
            Nearest::A => a,
            Nearest::B => b,
            Nearest::C => c,
            Nearest::Ab(t) => add_scaled(a, sub(b, a), t),
            Nearest::Ac(t) => add_scaled(a, sub(c, a), t),
            Nearest::Bc(t) => add_scaled(b, sub(c, b), t),
            Nearest::Face(v, w) => add_scaled(add_scaled(a, sub(b, a), v), sub(c, a), w),
        }
    }

    /// Barycentric weights of a, b and c.
    #[cfg(feature = "convert")]
    fn weights(self) -> [f64; 3] {
        match self {
            Nearest::A => [1.0, 0.0, 0.0],
            Nearest::B => [0.0, 1.0, 0.0],
            Nearest::C => [0.0, 0.0, 1.0],
            Nearest::Ab(t) => [1.0 - t, t, 0.0],
            Nearest::Ac(t) => [1.0 - t, 0.0, t],
            Nearest::Bc(t) => [0.0, 1.0 - t, t],
            Nearest::Face(v, w) => [1.0 - v - w, v, w],
        }
    }
}

/// Squared distance from p to triangle abc.
pub(crate) fn point_triangle_dist2(p: V3, a: V3, b: V3, c: V3) -> f64 {
    let d = sub(p, nearest_on_triangle(p, a, b, c).point(a, b, c));
    dot(d, d)
}

#[derive(Debug, Clone, Copy)]
struct Node {
    lo: V3,
    hi: V3,
    /// Leaf: first triangle index and count; inner: left child (right = left + 1) with count 0.
    start: u32,
    count: u32,
}

/// A bounding-volume hierarchy over a mesh's triangles for nearest-point queries.
pub(crate) struct Bvh<'a> {
    mesh: &'a Mesh,
    order: Vec<u32>,
    nodes: Vec<Node>,
}

fn tri_box(m: &Mesh, t: u32) -> (V3, V3) {
    let tri = m.triangles[t as usize];
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for v in tri {
        let p = m.positions[v as usize];
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}

impl<'a> Bvh<'a> {
    pub fn new(mesh: &'a Mesh) -> Self {
        let mut bvh = Bvh {
            mesh,
            order: (0..mesh.triangles.len() as u32).collect(),
            nodes: Vec::new(),
        };
        let centroids: Vec<V3> = mesh
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| mesh.positions[v as usize]);
                [0, 1, 2].map(|k| (a[k] + b[k] + c[k]) / 3.0)
            })
            .collect();
        // Each level of the build bounds all its triangles again: their boxes are made once.
        let boxes: Vec<(V3, V3)> = (0..mesh.triangles.len() as u32)
            .map(|t| tri_box(mesh, t))
            .collect();
        bvh.nodes.push(Node {
            lo: [0.0; 3],
            hi: [0.0; 3],
            start: 0,
            count: 0,
        });
        let n = bvh.order.len();
        bvh.build(0, 0, n, &centroids, &boxes);
        bvh
    }

    fn build(
        &mut self,
        node: usize,
        start: usize,
        end: usize,
        centroids: &[V3],
        boxes: &[(V3, V3)],
    ) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for &t in &self.order[start..end] {
            let (a, b) = boxes[t as usize];
            for k in 0..3 {
                lo[k] = lo[k].min(a[k]);
                hi[k] = hi[k].max(b[k]);
            }
        }
        if end - start <= 4 {
            self.nodes[node] = Node {
                lo,
                hi,
                start: start as u32,
                count: (end - start) as u32,
            };
            return;
        }
        let axis = (0..3)
            .max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])))
            .expect("3 axes");
        let mid = (start + end) / 2;
        self.order[start..end].select_nth_unstable_by(mid - start, |&x, &y| {
            centroids[x as usize][axis].total_cmp(&centroids[y as usize][axis])
        });
        let left = self.nodes.len();
        self.nodes.push(Node {
            lo: [0.0; 3],
            hi: [0.0; 3],
            start: 0,
            count: 0,
        });
        self.nodes.push(Node {
            lo: [0.0; 3],
            hi: [0.0; 3],
            start: 0,
            count: 0,
        });
        self.nodes[node] = Node {
            lo,
            hi,
            start: left as u32,
            count: 0,
        };
        self.build(left, start, mid, centroids, boxes);
        self.build(left + 1, mid, end, centroids, boxes);
    }

    fn box_dist2(n: &Node, p: V3) -> f64 {
        (0..3)
            .map(|k| (n.lo[k] - p[k]).max(0.0).max(p[k] - n.hi[k]).powi(2))
            .sum()
    }

    /// The triangle nearest p and the barycentric weights of the nearest point on it (`None` for an empty mesh).
    #[cfg(feature = "convert")]
    pub fn nearest_triangle(&self, p: V3) -> Option<(usize, [f64; 3])> {
        let mut best = (f64::INFINITY, None);
        let mut stack = vec![0usize];
        while let Some(i) = stack.pop() {
            let n = &self.nodes[i];
            if Self::box_dist2(n, p) >= best.0 {
                continue;
            }
            if n.count > 0 {
                for &t in &self.order[n.start as usize..(n.start + n.count) as usize] {
                    let [a, b, c] =
                        self.mesh.triangles[t as usize].map(|v| self.mesh.positions[v as usize]);
                    let near = nearest_on_triangle(p, a, b, c);
                    let d = sub(p, near.point(a, b, c));
                    if dot(d, d) < best.0 {
                        best = (dot(d, d), Some((t as usize, near.weights())));
                    }
                }
            } else {
                let (l, r) = (n.start as usize, n.start as usize + 1);
                if Self::box_dist2(&self.nodes[l], p) < Self::box_dist2(&self.nodes[r], p) {
                    stack.push(r);
                    stack.push(l);
                } else {
                    stack.push(l);
                    stack.push(r);
                }
            }
        }
        best.1
    }

    /// Squared distance from p to the nearest point of the mesh.
    pub fn nearest_dist2(&self, p: V3) -> f64 {
        let mut best = f64::INFINITY;
        let mut stack = vec![0usize];
        while let Some(i) = stack.pop() {
            let n = &self.nodes[i];
            if Self::box_dist2(n, p) >= best {
                continue;
            }
            if n.count > 0 {
                for &t in &self.order[n.start as usize..(n.start + n.count) as usize] {
                    let [a, b, c] =
                        self.mesh.triangles[t as usize].map(|v| self.mesh.positions[v as usize]);
                    best = best.min(point_triangle_dist2(p, a, b, c));
                }
            } else {
                let (l, r) = (n.start as usize, n.start as usize + 1);
                let (dl, dr) = (
                    Self::box_dist2(&self.nodes[l], p),
                    Self::box_dist2(&self.nodes[r], p),
                );
                // Visit the nearer child first (pushed last).
                if dl < dr {
                    stack.push(r);
                    stack.push(l);
                } else {
                    stack.push(l);
                    stack.push(r);
                }
            }
        }
        best
    }
}

/// A small deterministic generator (SplitMix64) so every run with the same seed samples the same points.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        z ^ (z >> 31)
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Area of the triangle (a, b, c).
pub(crate) fn triangle_area(a: V3, b: V3, c: V3) -> f64 {
    let x = cross(sub(b, a), sub(c, a));
    0.5 * dot(x, x).sqrt()
}

/// A mesh's surface area.
#[cfg(feature = "convert")]
pub(crate) fn surface_area(mesh: &Mesh) -> f64 {
    mesh.triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| mesh.positions[v as usize]);
            triangle_area(a, b, c)
        })
        .sum()
}

/// `count` area-uniform random points on a mesh.
pub(crate) fn sample_surface(mesh: &Mesh, count: usize, seed: u64) -> Vec<V3> {
    let mut cum = Vec::with_capacity(mesh.triangles.len());
    let mut total = 0.0;
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|v| mesh.positions[v as usize]);
        total += triangle_area(a, b, c);
        cum.push(total);
    }
    let mut rng = Rng(seed);
    (0..count)
        .map(|_| {
            let r = rng.unit() * total;
            let f = cum
                .partition_point(|&c| c < r)
                .min(mesh.triangles.len() - 1);
            let [a, b, c] = mesh.triangles[f].map(|v| mesh.positions[v as usize]);
            let (mut u, mut v) = (rng.unit(), rng.unit());
            if u + v > 1.0 {
                u = 1.0 - u;
                v = 1.0 - v;
            }
            add_scaled(add_scaled(a, sub(b, a), u), sub(c, a), v)
        })
        .collect()
}

fn one_sided(from: &Mesh, to: &Mesh, count: usize, seed: u64) -> (f64, f64) {
    let pts = sample_surface(from, count, seed);
    let bvh = Bvh::new(to);
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .clamp(1, 8);
    let chunk = pts.len().div_ceil(threads).max(1);
    let parts: Vec<(f64, f64)> = std::thread::scope(|s| {
        let handles: Vec<_> = pts
            .chunks(chunk)
            .map(|c| {
                let bvh = &bvh;
                s.spawn(move || {
                    c.iter().fold((0.0, 0.0f64), |(sum, mx), &p| {
                        let d2 = bvh.nearest_dist2(p);
                        (sum + d2, mx.max(d2))
                    })
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("distance worker"))
            .collect()
    });
    let sum: f64 = parts.iter().map(|p| p.0).sum();
    let max = parts.iter().map(|p| p.1).fold(0.0, f64::max);
    ((sum / pts.len() as f64).sqrt(), max.sqrt())
}

/// Symmetric surface distance between an original mesh `a` and a reconstruction `b`, from `samples` points each way.
pub fn surface_distance(a: &Mesh, b: &Mesh, samples: usize, seed: u64) -> SurfaceDistance {
    // The two sides on two threads: each one's sampling and hierarchy build are serial.
    let ((rms_ab, max_ab), (rms_ba, max_ba)) = std::thread::scope(|s| {
        let other = s.spawn(|| one_sided(b, a, samples, seed ^ 0x5DEECE66D));
        let this = one_sided(a, b, samples, seed);
        (this, other.join().expect("distance side"))
    });
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for t in &a.triangles {
        for &v in t {
            let p = a.positions[v as usize];
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
    }
    let diagonal = dot(sub(hi, lo), sub(hi, lo)).sqrt();
    SurfaceDistance {
        rms_ab,
        rms_ba,
        hausdorff: max_ab.max(max_ba),
        diagonal,
        samples,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sphere(r: f64, n: usize) -> Mesh {
        let (image, sb) = crate::analytic::Shape::Sphere.geometry_image(n).unwrap();
        let mut pos = image.positions();
        // Project onto an exact sphere of radius r.
        for p in pos.iter_mut() {
            let c = [0.0, 0.0, 0.0];
            let d = sub(*p, c);
            let l = dot(d, d).sqrt();
            *p = d.map(|x| x / l * r);
        }
        crate::reconstruct::remesh(n, &pos, Some(&sb.fuse_map()))
    }

    #[test]
    fn folded_quads_finds_a_cell_that_doubles_back() {
        let n = 5;
        let flat: Vec<V3> = (0..n * n)
            .map(|k| [(k % n) as f64, (k / n) as f64, 0.0])
            .collect();
        assert_eq!(folded_quads(n, &flat), 0);
        // Pull one interior sample across its neighbours: the cells around it fold.
        let mut bent = flat.clone();
        bent[2 * n + 2] = [4.5, 2.0, 0.3];
        assert!(folded_quads(n, &bent) > 0);
        let (image, _) = crate::analytic::Shape::Torus.geometry_image(65).unwrap();
        assert_eq!(folded_quads(65, &image.positions()), 0);
    }

    #[test]
    fn point_triangle_distances() {
        let (a, b, c) = ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        assert_eq!(point_triangle_dist2([0.2, 0.2, 3.0], a, b, c), 9.0);
        assert!((point_triangle_dist2([2.0, 0.0, 0.0], a, b, c) - 1.0).abs() < 1e-12);
        assert!((point_triangle_dist2([1.0, 1.0, 0.0], a, b, c) - 0.5).abs() < 1e-12);
        assert_eq!(point_triangle_dist2([-1.0, -1.0, 0.0], a, b, c), 2.0);
    }

    #[test]
    fn concentric_spheres_are_their_radius_gap_apart() {
        let (a, b) = (sphere(1.0, 65), sphere(1.01, 65));
        let d = surface_distance(&a, &b, 20_000, 1);
        // The gap is 0.01 up to the faceting of the two polyhedra (same connectivity, so it nearly cancels).
        assert!((d.rms_ab - 0.01).abs() < 0.001, "{d:?}");
        assert!((d.rms_ba - 0.01).abs() < 0.001, "{d:?}");
        let same = surface_distance(&a, &a, 5_000, 2);
        assert!(same.rms() < 1e-12 && same.psnr() > 200.0);
    }
}
