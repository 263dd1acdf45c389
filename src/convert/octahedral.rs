//! Spherical geometry images (Praun & Hoppe 2003) for closed genus-0 surfaces. The sphere's octahedral unfolding
//! puts the north pole at the square's centre, the four equator vertices at the midpoints of its sides and the south
//! pole on all four corners; the surface is cut along the octahedron's four lower edges (south pole to each equator
//! vertex), and each cut-path and its mate fill one side of the square, mirrored about the midpoint: the sideband
//! `a ā b b̄ c c̄ d d̄` of the analytic sphere, which also gives the pole four right angles (all 360° of it) and each
//! equator vertex two straight ones, so the map is free of the cut's usual corner distortion there.
//!
//! The surface is mapped onto that domain directly — a spherical parametrization composed with the octahedral map,
//! without the sphere in between — with the octahedron's six vertices on the surface's six farthest-point tips and
//! its lower edges along shortest edge paths; the interior is the disk cut's stretch minimization. (Praun & Hoppe
//! minimize stretch on the sphere with the seams free; here the seams are cut-paths placed by arc length, as for a
//! disk, which costs where protrusions are not on the cut: the horse.)

use super::cut::{self, Disk};
use super::topo::{dist, Topo};

/// The octahedron's vertices on the mesh (vertex indices).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Octahedron {
    pub south: u32,
    pub north: u32,
    /// The order the cut-paths are laid in (their order around the pole is wherever the paths leave it).
    pub equator: [u32; 4],
}

/// Up to `count` farthest-point samples of the surface by edge distance, from the vertex farthest from the centroid:
/// the tips of its protrusions first.
pub fn tips(t: &Topo, count: usize) -> Vec<u32> {
    let nv = t.nv();
    if nv == 0 || count == 0 {
        return Vec::new();
    }
    let mut c = [0.0; 3];
    for p in &t.positions {
        (0..3).for_each(|k| c[k] += p[k] / nv as f64);
    }
    let first = argmax((0..nv as u32).map(|v| (v, dist(t.positions[v as usize], c))));
    let Some(first) = first else {
        return Vec::new();
    };
    let mut picks = vec![first];
    let mut nearest = cut::edge_distances(t, first);
    while picks.len() < count {
        let Some(next) = argmax(
            (0..nv as u32)
                .map(|v| (v, nearest[v as usize]))
                .filter(|&(_, d)| d.is_finite() && d > 0.0),
        ) else {
            break;
        };
        picks.push(next);
        let d = cut::edge_distances(t, next);
        nearest.iter_mut().zip(&d).for_each(|(a, &b)| *a = a.min(b));
    }
    picks
}

/// Octahedra on the surface's six most extreme points (`tips`): each tip in turn as the south pole, the tip farthest
/// from it along the surface as the north pole, the other four on the equator — so that the cut runs out along four
/// protrusions, as the disk cut's augmentation would open them. (Octahedra with the equator halfway between the poles
/// by geodesic distance, tried before, never stretched least on the corpus: igea 1.126 against 1.098, the horse
/// 21.9 against 3.09 after the trial reweighting.)
pub fn candidates(t: &Topo) -> Vec<Octahedron> {
    let tips = tips(t, 6);
    if tips.len() < 6 {
        return Vec::new();
    }
    tips.iter()
        .filter_map(|&south| {
            let ds = cut::edge_distances(t, south);
            let north = argmax(tips.iter().map(|&v| (v, ds[v as usize])))?;
            let mut equator = tips.iter().copied().filter(|&v| v != south && v != north);
            let e = [(); 4].map(|_| equator.next().unwrap_or(south));
            Some(Octahedron {
                south,
                north,
                equator: e,
            })
        })
        .collect()
}

/// The vertex of the largest value, the lowest index on a tie.
fn argmax(items: impl Iterator<Item = (u32, f64)>) -> Option<u32> {
    items
        .fold(None, |best: Option<(u32, f64)>, (v, x)| match best {
            Some((_, b)) if b >= x => best,
            _ => Some((v, x)),
        })
        .map(|(v, _)| v)
}

/// Cuts the surface open along the octahedron's four lower edges: shortest edge paths from the south pole to each
/// equator vertex that meet only there. `None` when they cannot be laid (a pole of valence below four, or a path
/// blocked by the earlier ones).
pub fn cut_open(t: &Topo, o: &Octahedron) -> Option<Disk> {
    let mut used = vec![false; t.nv()];
    let mut target = vec![false; t.nv()];
    for &e in &o.equator {
        target[e as usize] = true;
    }
    let mut cutset = vec![false; t.edges.len()];
    for &e in &o.equator {
        let allowed = |w: u32| !used[w as usize] && (w == e || !target[w as usize]);
        let path = cut::shortest_path(t, o.south, e, &allowed)?;
        for &edge in &path {
            cutset[edge as usize] = true;
            for v in t.edges[edge as usize] {
                if v != o.south {
                    used[v as usize] = true;
                }
            }
        }
    }
    let mut disk = cut::open(t, &cutset).ok()?;
    if disk.paths.len() != 8 || disk.paths.iter().any(|p| p.mate.is_none()) {
        return None;
    }
    disk.octahedral = true;
    Some(disk)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analytic::Shape;

    /// A closed genus-0 mesh: the analytic sphere's geometry image remeshed and fused.
    fn sphere_topo() -> Topo {
        let (image, sideband) = Shape::Sphere.geometry_image(65).unwrap();
        let mesh = crate::reconstruct::remesh(65, &image.positions(), Some(&sideband.fuse_map()));
        Topo::new(mesh.positions, mesh.triangles)
    }

    #[test]
    fn octahedron_cut_opens_a_sphere_into_eight_mated_paths() {
        let t = sphere_topo();
        let all = candidates(&t);
        assert_eq!(all.len(), 6);
        for o in all {
            let mut vs = vec![o.south, o.north];
            vs.extend(o.equator);
            vs.sort_unstable();
            vs.dedup();
            assert_eq!(vs.len(), 6, "{o:?}");
            let disk = cut_open(&t, &o).expect("a disk");
            assert!(disk.octahedral);
            assert_eq!(disk.paths.len(), 8);
            // Each cut-path's mate is its neighbour on the loop: a ā b b̄ c c̄ d d̄ up to rotation.
            for (i, p) in disk.paths.iter().enumerate() {
                let j = p.mate.unwrap();
                assert!(j == (i + 1) % 8 || (j + 1) % 8 == i, "path {i} mates {j}");
                assert!((p.length - disk.paths[j].length).abs() < 1e-9);
            }
            // The south pole is the one vertex four times on the loop; the equator vertices once each.
            let count = |v: u32| {
                disk.boundary
                    .iter()
                    .filter(|&&b| disk.orig[b as usize] == v)
                    .count()
            };
            assert_eq!(count(o.south), 4);
            for e in o.equator {
                assert_eq!(count(e), 1);
            }
        }
    }

    #[test]
    fn tips_of_an_ellipsoid_are_its_six_axis_ends() {
        // The analytic sphere is an ellipsoid with semi-axes 1, 0.8, 0.6: its farthest-point samples are the ends of
        // its axes, the longest first.
        let t = sphere_topo();
        let tips = tips(&t, 6);
        let p = |v: u32| t.positions[v as usize];
        assert!((p(tips[0])[0].abs() - 1.0).abs() < 1e-2, "{:?}", p(tips[0]));
        let mut axes: Vec<usize> = tips
            .iter()
            .map(|&v| {
                (0..3)
                    .max_by(|&a, &b| p(v)[a].abs().total_cmp(&p(v)[b].abs()))
                    .unwrap()
            })
            .collect();
        axes.sort_unstable();
        assert_eq!(axes, [0, 0, 1, 1, 2, 2]);
    }
}
