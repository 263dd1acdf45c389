//! Mesh → geometry image (paper §3): cut the mesh open into a disk, augment the cut toward the parametrization's
//! worst-stretched regions while that helps, map the boundary onto the square with mates identical and cut-nodes on
//! the coarse grid, parametrize the interior with a stretch-minimizing map, and sample the n×n geometry image and a
//! normal map.

mod colour;
mod cut;
mod file;
mod octahedral;
mod order;
mod param;
mod refine;
mod sample;
mod shapes;
mod square;
mod supernodal;
mod topo;

pub use file::{
    chart_size, convert_file, convert_mesh, convert_mesh_coloured, ConvertedMesh, ConvertedPart,
};
pub use param::Stretch;
pub use shapes::holed_slab;

use crate::error::{param as param_err, ConvertError, Error, Result};
use crate::image::{Frame, GeometryImage, SampleGrid};
use crate::mesh::{Mesh, Validated};
use crate::sideband::Sideband;
pub use colour::{ColourSource, Colours, Texture};
use cut::Disk;
use param::Solver;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;
use topo::Topo;

/// Interior parametrization method.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamMethod {
    /// Geometric-stretch minimizing (Yoshizawa reweighting of mean-value weights by each triangle's L2 stretch),
    /// then also a map reweighted by the geometric mean of its L2 and L∞ stretch, kept when it removes at least a
    /// tenth of the folded quads (and 0.1 % of all quads). On the corpus at 257² only the horse takes it: folds
    /// 1,333 → 1,047, lossless 74.7 → 76.4 dB, L2 stretch 1.757 → 1.747, coded files within ±0.4 dB at 0.05–1
    /// bit/sample (mean +0.0).
    Stretch,
    /// As `Stretch`, with the second map reweighted by the worst-direction (L∞) stretch alone: more folds removed
    /// where it is kept (horse 1,333 → 824 and 77.2 dB lossless; bunny 1,262 → 1,084 and 77.9 dB), but it samples
    /// less evenly (horse L2 stretch 1.79), so coded files lose up to 0.7 dB at 0.05–0.5 bit/sample on the horse.
    StretchLinf,
    /// The plain Floater mean-value map, the paper's baseline.
    Floater,
    /// A spherical geometry image (Praun & Hoppe 2003) of a closed genus-0 surface: cut along an octahedron's four
    /// lower edges and mapped onto its unfolding (south pole on the corners, equator on the sides' midpoints), the
    /// interior as `Stretch`. Other surfaces are refused.
    Spherical,
    /// `Stretch`, or `Spherical` for a closed genus-0 surface (of at most 300K faces) whose best octahedron's trial map
    /// stretches less than the best disk cut's (on the corpus: igea, 1.098 against 1.213, +0.1 to +1.5 dB at every
    /// rate; spot and the horse keep the disk cut, 1.38 against 1.53 and 1.99 against 3.09).
    Auto,
}

#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct ConvertOptions {
    /// Geometry image size n (2^k + 1).
    pub size: usize,
    pub param: ParamMethod,
    /// Grid whose points the cut-nodes land on, so every mip level down to it stays crack-free.
    pub coarse: usize,
    /// Normal-map resolution.
    pub normal_map: usize,
    /// Most cut augmentation steps.
    pub max_augment: usize,
    /// Most stretch reweighting iterations of the final map.
    pub stretch_iterations: usize,
    /// Seeds tried for the initial cut of surfaces that are not closed genus-0 ones.
    pub seeds: usize,
    /// Most steps of the final relaxation toward low stretch and low anisotropy (`param::relax`), 0 for none;
    /// Floater maps are never relaxed.
    pub relax_steps: usize,
    /// `convert_file` and `convert_mesh` keep the largest connected component instead of refusing several.
    pub largest_component: bool,
    /// `convert_file` and `convert_mesh` repair the mesh first (`mesh::repair`: near vertices welded, pinch vertices
    /// and non-manifold edges split); without it such a mesh is refused, as `--strict` does.
    pub repair: bool,
}

impl Default for ConvertOptions {
    fn default() -> Self {
        ConvertOptions {
            size: 257,
            param: ParamMethod::Auto,
            coarse: 65,
            normal_map: 512,
            max_augment: 16,
            stretch_iterations: 40,
            seeds: 4,
            relax_steps: 300,
            largest_component: false,
            repair: true,
        }
    }
}

with_setters!(ConvertOptions {
    with_size => size: usize,
    with_param => param: ParamMethod,
    with_coarse => coarse: usize,
    with_normal_map => normal_map: usize,
    with_max_augment => max_augment: usize,
    with_stretch_iterations => stretch_iterations: usize,
    with_seeds => seeds: usize,
    with_relax_steps => relax_steps: usize,
    with_largest_component => largest_component: bool,
    with_repair => repair: bool,
});

/// Seconds spent in each stage.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StageTimes {
    /// Initial cut and the augmentation loop (with its trial parametrizations).
    pub cut: f64,
    /// The final boundary map and parametrization (both reweightings, each sampled to count its folds).
    pub param: f64,
    pub sample: f64,
}

#[derive(Debug, Clone)]
pub struct Conversion {
    pub image: GeometryImage,
    pub sideband: Sideband,
    pub normal_map: SampleGrid,
    /// The source's base colour resampled on the square (§8), when it has a texture or vertex colours.
    pub colour_map: Option<SampleGrid>,
    pub stretch: Stretch,
    pub cut_paths: usize,
    /// The surface was mapped onto the unfolded octahedron (a spherical geometry image, `ParamMethod::Spherical`).
    pub octahedral: bool,
    pub augment_steps: usize,
    /// Midpoint subdivisions applied before cutting to a mesh of fewer than 64 faces (0: none; see `refine`).
    pub subdivisions: usize,
    pub times: StageTimes,
}

impl Conversion {
    /// The parameter domain as the metadata's `param.domain` names it: `octahedral` or `disk`.
    pub fn domain(&self) -> &'static str {
        if self.octahedral {
            "octahedral"
        } else {
            "disk"
        }
    }
}

/// Progress callback: stage name and fraction done.
pub type Progress<'a> = &'a mut dyn FnMut(&str, f64);

fn circle_map(disk: &Disk) -> Vec<[f64; 2]> {
    let m = disk.boundary.len();
    let mut cum = vec![0.0; m + 1];
    for q in 0..m {
        let (a, b) = (disk.boundary[q], disk.boundary[(q + 1) % m]);
        cum[q + 1] = cum[q] + topo::dist(disk.positions[a as usize], disk.positions[b as usize]);
    }
    let mut uv = vec![[0.5, 0.5]; disk.positions.len()];
    for q in 0..m {
        let th = 2.0 * std::f64::consts::PI * cum[q] / cum[m];
        uv[disk.boundary[q] as usize] = [0.5 + 0.5 * th.cos(), 0.5 + 0.5 * th.sin()];
    }
    uv
}

fn fixed_mask(disk: &Disk) -> Vec<bool> {
    let mut fixed = vec![false; disk.positions.len()];
    for &v in &disk.boundary {
        fixed[v as usize] = true;
    }
    fixed
}

/// Floater map of the disk onto the circle, and (optionally) a few stretch iterations: the augmentation loop's proxy.
fn circle_param(disk: &Disk, iterations: usize) -> Result<(Vec<[f64; 2]>, Stretch)> {
    let mut uv = circle_map(disk);
    let method = if iterations > 0 {
        ParamMethod::Stretch
    } else {
        ParamMethod::Floater
    };
    let (s, _) = parametrize(disk, &mut uv, method, iterations)?;
    Ok((uv, s))
}

/// What a stretch parametrization leaves for more maps of the same disk: the solver (with its factorization
/// pattern), the mean-value weights and solution every reweighting starts from, and whether the L2 minimization
/// stopped by itself before its cap (then a run with a higher cap gives the same map).
struct ParamState {
    solver: Solver,
    weights: Vec<f64>,
    uv: Vec<[f64; 2]>,
    converged: bool,
    /// Where an L2 reweighting stopped at its iteration cap: its weights and map, so more iterations can go on from
    /// there (`resume`) instead of starting over.
    stopped: Option<(Vec<f64>, Vec<[f64; 2]>)>,
    /// Set by another thread when the reweighting under way is no longer wanted: it stops at its next iteration.
    abandon: Option<Arc<AtomicBool>>,
}

/// A reweighted map, its stretch, and whether the reweighting stopped by itself before its cap.
type Reweighted = (Vec<[f64; 2]>, Stretch, bool);

impl ParamState {
    /// A stretch map reweighted by `reweight`, from the mean-value solution.
    fn minimize(
        &mut self,
        disk: &Disk,
        iterations: usize,
        reweight: param::Reweight,
    ) -> Result<Reweighted> {
        let (w, uv) = (self.weights.clone(), self.uv.clone());
        self.reweight(disk, w, uv, iterations, reweight)
    }

    /// `iterations` more L2 reweightings from where the last one stopped at its cap (none if it stopped by itself).
    fn resume(&mut self, disk: &Disk, iterations: usize) -> Result<Option<Reweighted>> {
        let Some((w, uv)) = self.stopped.take() else {
            return Ok(None);
        };
        self.reweight(disk, w, uv, iterations, param::Reweight::L2)
            .map(Some)
    }

    /// A state of the same disk for a reweighting on another thread (`Solver::fork`), not resumable, which stops
    /// early once `abandon` is set.
    fn fork(&self, abandon: Option<Arc<AtomicBool>>) -> ParamState {
        ParamState {
            solver: self.solver.fork(),
            weights: self.weights.clone(),
            uv: self.uv.clone(),
            converged: self.converged,
            stopped: None,
            abandon,
        }
    }

    fn reweight(
        &mut self,
        disk: &Disk,
        mut w: Vec<f64>,
        mut uv: Vec<[f64; 2]>,
        iterations: usize,
        reweight: param::Reweight,
    ) -> Result<Reweighted> {
        let result = param::minimize_stretch(
            &mut self.solver,
            &disk.positions,
            &disk.faces,
            &mut w,
            &mut uv,
            iterations,
            reweight,
            self.abandon.as_deref(),
        )
        .map_err(|e| Error::from(ConvertError::Solver(e)));
        // The kept map holds on to its solver for a later reweighting; the factor's storage is not worth keeping.
        self.solver.release();
        let (s, converged) = result?;
        if reweight == param::Reweight::L2 && !converged {
            self.stopped = Some((w, uv.clone()));
        }
        Ok((uv, s, converged))
    }
}

/// Solves the interior of `uv` (boundary already placed) with mean-value weights, then, for `Stretch`, reweights
/// toward minimal L2 stretch for up to `iterations` solves; the state it leaves makes further maps of the disk cheap.
fn parametrize(
    disk: &Disk,
    uv: &mut Vec<[f64; 2]>,
    method: ParamMethod,
    iterations: usize,
) -> Result<(Stretch, Option<ParamState>)> {
    let mut solver = Solver::new(disk.positions.len(), &disk.faces, &fixed_mask(disk));
    let weights = param::mean_value_weights(
        &disk.positions,
        &disk.faces,
        &solver.edges,
        &solver.face_edges,
    );
    solver
        .solve(&weights, uv)
        .map_err(|e| Error::from(ConvertError::Solver(e)))?;
    if method == ParamMethod::Floater {
        return Ok((param::stretch(&disk.positions, &disk.faces, uv), None));
    }
    let mut state = ParamState {
        solver,
        weights,
        uv: uv.clone(),
        converged: false,
        stopped: None,
        abandon: None,
    };
    let (main, s, converged) = state.minimize(disk, iterations, param::Reweight::L2)?;
    *uv = main;
    state.converged = converged;
    Ok((s, Some(state)))
}

/// Weight of the anisotropy term of `param::relax` (in units of the mean L2 stretch²). Fertility near convergence
/// (2,000 steps with a fixed proxy): 0.001 leaves 14 of its 723 folded quads at 77.7 dB lossless (76.5 before), 0.003
/// six at 77.4 dB, 0.006 three at 76.9 dB; the L2 stretch alone (0) raises the PSNR too but leaves more folds.
const RELAX_ANISOTROPY: f64 = 0.001;

/// Disks of more faces get the L2 term alone with the fixed proxy, for at most `RELAX_FACE_STEPS` / faces steps: the
/// anisotropy term taken at once costs L2 stretch there before it pays (horse, 97K faces, 300 steps with the
/// refreshed proxy: 1.633 instead of 1.545, 77.8 dB lossless instead of 79.6, where its legs' anisotropy is
/// intrinsic: each is opened by one cut-path whose two sides lie side by side on the border). The anisotropy term
/// then goes on from the L2 map (`relax_map`), kept only where it costs almost no L2 stretch.
const RELAX_MAX_FACES: usize = 50_000;

/// Faces up to which the bounded alternative map is made beside the L2 map's last reweightings, on a second thread
/// with its own factor (the bunny's is 13 MB, a 1M-face mesh's half a gigabyte), before it is known to be wanted.
const CONCURRENT_ALTERNATIVE_MAX_FACES: usize = 400_000;

/// Face-steps of the L2-only relaxation of large disks (the bunny's 143 steps: under a second).
const RELAX_FACE_STEPS: usize = 10_000_000;

/// Face-steps of a large disk's anisotropy phase, about two seconds and a half (bunny, 69K faces: 200 steps, 480 →
/// 11 folded quads, L2 stretch 1.281 → 1.210).
const RELAX_ANISOTROPY_FACE_STEPS: usize = 14_000_000;

/// Fewer steps than this are not worth an anisotropy phase (two factorizations of a disk of a million faces would
/// cost seconds for nothing).
const RELAX_ANISOTROPY_MIN_STEPS: usize = 50;

/// How much higher an L2 stretch than at its start the anisotropy phase of a large disk may reach before it gives up.
/// It is kept only where it ends no higher than the L2 phase did: the horse's spherical map, kept at 2 % more
/// (2.005 → 2.018), lost 0.7 dB lossless (72.97 → 72.29, `convert`'s 10⁵ samples).
const RELAX_ANISOTROPY_L2_COST: f64 = 0.02;

/// Folded quads that a relaxed map may add and still be kept, at least: the count moves by a few from any change of
/// the map.
const RELAX_FOLD_SLACK: usize = 2;

/// Share of its folded quads that a relaxed map may add and still be kept: the horse's relaxation at 513² (L2 stretch
/// 1.747 → 1.545) adds 114 to its 3,163 for +1.07 … +1.62 dB at every rate from 0.25 to 16 bits per sample.
const RELAX_FOLD_SHARE: usize = 20;

/// A relaxed map and what it samples: its parameters, stretch, geometry image and folded quads.
struct Relaxed {
    uv: Vec<[f64; 2]>,
    stretch: Stretch,
    positions: Vec<[f64; 3]>,
    folds: usize,
}

/// Relaxes `uv` (`param::relax`) for up to `steps` steps, with the fixed proxy (the reweighting's last weights) or
/// the refreshed one; `None` when its system cannot be solved or the map it ends with flips a triangle.
fn relax_from(
    map: &mut SquareMap,
    uv: &[[f64; 2]],
    steps: usize,
    anisotropy: f64,
    fixed_proxy: bool,
    l2_growth: Option<f64>,
    n: usize,
) -> Option<Relaxed> {
    let state = map.state.as_mut()?;
    let proxy = if fixed_proxy {
        param::Proxy::Fixed(&state.weights)
    } else {
        param::Proxy::Refreshed
    };
    let mut uv = uv.to_vec();
    let result = param::relax(
        &mut state.solver,
        proxy,
        &map.disk.positions,
        &map.disk.faces,
        &mut uv,
        steps,
        anisotropy,
        l2_growth,
    );
    state.solver.release();
    result.ok()?;
    let stretch = param::stretch(&map.disk.positions, &map.disk.faces, &uv);
    if stretch.flipped > 0 {
        return None;
    }
    let positions = sample::sample_geometry(&map.disk, &uv, &map.boundary, n);
    let folds = crate::metric::folded_quads(n, &positions);
    Some(Relaxed {
        uv,
        stretch,
        positions,
        folds,
    })
}

/// Relaxes the final map from where the reweighting left it (`param::relax`), and keeps the relaxed map when it has
/// no flipped triangle, a lower L2 stretch and no more folded quads (give or take a twentieth of them, at least
/// `RELAX_FOLD_SLACK`, or any number under one cell in 2,000). A large disk (see `RELAX_MAX_FACES`) relaxes its L2
/// stretch alone first; where that leaves more folded quads than one cell in 2,000, the anisotropy term goes on from
/// there with the refreshed proxy, and that map is kept when it folds less for no more L2 stretch. On the bunny the
/// L2 map's folds are no intrinsic anisotropy but bands along the holes of its base squeezed against the border
/// (triangles of aspect 2 in 3-D, 100 in the map), which the L2 relaxation with the fixed proxy leaves where they are.
fn relax_map(
    map: &mut SquareMap,
    positions: &mut Vec<[f64; 3]>,
    steps: usize,
    n: usize,
) -> Result<()> {
    let faces = map.disk.faces.len();
    let large = faces > RELAX_MAX_FACES;
    let (first_steps, first_anisotropy) = if large {
        (steps.min(RELAX_FACE_STEPS / faces), 0.0)
    } else {
        (steps, RELAX_ANISOTROPY)
    };
    if first_steps == 0 || map.state.is_none() {
        return Ok(());
    }
    let start = map.uv.clone();
    // The relaxation only improves a map that is already valid: if its system cannot be solved, that map stays.
    let Some(mut kept) = relax_from(map, &start, first_steps, first_anisotropy, large, None, n)
    else {
        return Ok(());
    };
    // Halfway to convergence the anisotropy term has been paid for in L2 stretch (bunny and horse after 300 steps:
    // +4 % and +12 %, 0.3–0.5 dB lower at middle rates), so such a map is not taken. Folds under one cell in 2,000
    // (the bar) are not worth more than the PSNR the relaxation brings (spot: 4 → 7 folds for +2 dB).
    let before = crate::metric::folded_quads(n, positions);
    let bar = (n - 1) * (n - 1) / 2000;
    let allowed = (before + (before / RELAX_FOLD_SHARE).max(RELAX_FOLD_SLACK)).max(bar);
    if kept.stretch.l2 > map.stretch.l2 || kept.folds > allowed {
        return Ok(());
    }
    let second_steps = steps.min(RELAX_ANISOTROPY_FACE_STEPS / faces);
    if large && kept.folds > bar && second_steps >= RELAX_ANISOTROPY_MIN_STEPS {
        let from = kept.uv.clone();
        if let Some(second) = relax_from(
            map,
            &from,
            second_steps,
            RELAX_ANISOTROPY,
            false,
            Some(1.0 + RELAX_ANISOTROPY_L2_COST),
            n,
        ) {
            if second.folds < kept.folds && second.stretch.l2 <= kept.stretch.l2 {
                kept = second;
            }
        }
    }
    map.uv = kept.uv;
    map.stretch = kept.stretch;
    *positions = kept.positions;
    Ok(())
}

/// The vertex (original index) of the triangle with the largest L2 stretch under `uv`.
fn extremum(disk: &Disk, uv: &[[f64; 2]]) -> u32 {
    let mut best = (f64::NEG_INFINITY, 0);
    for (f, t) in disk.faces.iter().enumerate() {
        let (_, _, l2sq, _) = param::triangle_stretch(
            t.map(|v| disk.positions[v as usize]),
            t.map(|v| uv[v as usize]),
        );
        if l2sq > best.0 {
            best = (l2sq, f);
        }
    }
    disk.orig[disk.faces[best.1][0] as usize]
}

/// Splits non-boundary edges at midpoints wherever a triangle has all three vertices on one side of the square, or an
/// interior edge joins two boundary vertices of one side (the paper's §3.1 degeneracy rule), with no T-junctions.
fn split_flat(disk: &mut Disk, uv: &mut Vec<[f64; 2]>, normals: &mut Vec<[f64; 3]>) -> usize {
    let mut total = 0;
    for _ in 0..8 {
        let on_boundary = fixed_mask(disk);
        let sides = |v: u32| -> u8 {
            if !on_boundary[v as usize] {
                return 0;
            }
            let [s, t] = uv[v as usize];
            u8::from(s == 0.0)
                | u8::from(s == 1.0) << 1
                | u8::from(t == 0.0) << 2
                | u8::from(t == 1.0) << 3
        };
        let mut boundary_edges = std::collections::HashSet::new();
        let m = disk.boundary.len();
        for q in 0..m {
            let (a, b) = (disk.boundary[q], disk.boundary[(q + 1) % m]);
            boundary_edges.insert((a.min(b), a.max(b)));
        }
        let mut split: std::collections::HashMap<(u32, u32), u32> =
            std::collections::HashMap::new();
        for f in &disk.faces {
            let all = sides(f[0]) & sides(f[1]) & sides(f[2]);
            for k in 0..3 {
                let (a, b) = (f[k].min(f[(k + 1) % 3]), f[k].max(f[(k + 1) % 3]));
                if boundary_edges.contains(&(a, b)) {
                    continue;
                }
                if all != 0 || sides(a) & sides(b) != 0 {
                    split.entry((a, b)).or_insert(u32::MAX);
                }
            }
        }
        if split.is_empty() {
            break;
        }
        total += split.len();
        let mut keys: Vec<(u32, u32)> = split.keys().copied().collect();
        keys.sort_unstable();
        for (a, b) in keys {
            let id = disk.positions.len() as u32;
            let (pa, pb) = (disk.positions[a as usize], disk.positions[b as usize]);
            disk.positions
                .push([0, 1, 2].map(|k| 0.5 * (pa[k] + pb[k])));
            disk.orig.push(u32::MAX);
            uv.push([
                0.5 * (uv[a as usize][0] + uv[b as usize][0]),
                0.5 * (uv[a as usize][1] + uv[b as usize][1]),
            ]);
            let (na, nb) = (normals[a as usize], normals[b as usize]);
            normals.push([0, 1, 2].map(|k| 0.5 * (na[k] + nb[k])));
            split.insert((a, b), id);
        }
        let mid = |a: u32, b: u32| split.get(&(a.min(b), a.max(b))).copied();
        let mut faces = Vec::with_capacity(disk.faces.len() + 2 * split.len());
        for &f in &disk.faces {
            let ms = [mid(f[0], f[1]), mid(f[1], f[2]), mid(f[2], f[0])];
            match ms.iter().filter(|x| x.is_some()).count() {
                0 => faces.push(f),
                3 => {
                    let [ab, bc, ca] = ms.map(|x| x.expect("counted"));
                    faces.extend([[f[0], ab, ca], [ab, f[1], bc], [ca, bc, f[2]], [ab, bc, ca]]);
                }
                1 => {
                    let k = ms.iter().position(|x| x.is_some()).expect("counted");
                    let (a, b, c, x) =
                        (f[k], f[(k + 1) % 3], f[(k + 2) % 3], ms[k].expect("found"));
                    faces.extend([[a, x, c], [x, b, c]]);
                }
                _ => {
                    // Two split edges: rotate so the unsplit one is (c, a).
                    let k = ms.iter().position(|x| x.is_none()).expect("one unsplit");
                    let (a, b, c) = (f[(k + 1) % 3], f[(k + 2) % 3], f[k]);
                    let (ab, bc) = (mid(a, b).expect("split"), mid(b, c).expect("split"));
                    faces.extend([[ab, b, bc], [a, ab, bc], [a, bc, c]]);
                }
            }
        }
        disk.faces = faces;
    }
    total
}

/// A disk mapped onto the square: the (possibly split) disk, its parameters, normals and boundary map.
struct SquareMap {
    disk: Disk,
    uv: Vec<[f64; 2]>,
    /// The map reweighted another way (`square_map`'s `alternative`), if one was asked for.
    alternative: Option<(Vec<[f64; 2]>, Stretch)>,
    normals: Vec<[f64; 3]>,
    boundary: square::SquareBoundary,
    stretch: Stretch,
    state: Option<ParamState>,
}

impl SquareMap {
    /// Adds the map reweighted by `reweight` as `alternative`, from the same mean-value start and solver.
    fn add_alternative(&mut self, iterations: usize, reweight: param::Reweight) -> Result<()> {
        if let Some(state) = self.state.as_mut() {
            let (uv, s, _) = state.minimize(&self.disk, iterations, reweight)?;
            self.alternative = Some((uv, s));
        }
        Ok(())
    }
}

fn square_map(
    disk: &Disk,
    vertex_normals: &[[f64; 3]],
    opts: &ConvertOptions,
    method: ParamMethod,
    iterations: usize,
) -> Result<SquareMap> {
    let mut disk = disk.clone();
    let mut normals: Vec<[f64; 3]> = disk
        .orig
        .iter()
        .map(|&o| vertex_normals[o as usize])
        .collect();
    // Paths too short to give the corners vertices to sit on are refined, more if no rotation works yet.
    let mut min_len = 8;
    let boundary = loop {
        disk.refine_short_paths(min_len, &mut normals);
        match square::map_to_square(&disk, opts.size, opts.coarse) {
            Ok(b) => break b,
            Err(e) if min_len >= 64 => return Err(ConvertError::Boundary(e).into()),
            Err(_) => min_len *= 2,
        }
    };
    let mut uv = vec![[0.5, 0.5]; disk.positions.len()];
    for (q, &v) in disk.boundary.iter().enumerate() {
        uv[v as usize] = boundary.uv[q];
    }
    split_flat(&mut disk, &mut uv, &mut normals);
    let (stretch, state) = parametrize(&disk, &mut uv, method, iterations)?;
    Ok(SquareMap {
        disk,
        uv,
        alternative: None,
        normals,
        boundary,
        stretch,
        state,
    })
}

/// A cut the augmentation settled on: its trial stretch, the opened disk, the paths added and the trial's map.
struct CutChoice {
    score: f64,
    disk: Disk,
    steps: usize,
    map: Option<SquareMap>,
}

/// Stretch iterations of each trial map of the cut augmentation.
const TRIAL_ITERATIONS: usize = 8;

/// The initial cut from `seed`, augmented while a trial stretch parametrization improves; returns the best cut with
/// its trial map. `overlap`: each step's two maps are made on two threads.
fn augmented_cut(
    topo: &Topo,
    vn: &[[f64; 3]],
    opts: &ConvertOptions,
    closed_genus0: bool,
    seed: usize,
    overlap: bool,
    progress: Progress<'_>,
) -> Result<CutChoice> {
    let cutset = cut::initial_cut(topo, seed);
    let disk = cut::open(topo, &cutset)
        .map_err(|e| Error::from(ConvertError::Cut(format!("initial cut: {}", e.0))))?;
    progress("cut", 0.0);
    // Augment the cut toward the worst-stretched region of the Floater map on the circle (where protrusions show),
    // judging each addition by a short geometric-stretch parametrization on the square. One more path can make the
    // stretch worse before the next ones make it better (a leg opened alone), so the loop looks a few steps past the
    // best cut so far before it stops, and keeps that best cut.
    const PATIENCE: usize = 3;
    let (uv_c, _) = circle_param(&disk, 0)?;
    let trial =
        |disk: &Disk| square_map(disk, vn, opts, ParamMethod::Stretch, TRIAL_ITERATIONS).ok();
    let score = |map: &Option<SquareMap>| map.as_ref().map_or(f64::INFINITY, |m| m.stretch.l2);
    // The best trial's map is kept to become the final map (going on from where its minimization stopped).
    let keep = |map: Option<SquareMap>| map.filter(|m| m.state.is_some());
    // A closed genus-0 mesh's arbitrary initial cut is replaced at the first step whatever it scores, so its trial
    // is made only if no step is taken.
    let first = if closed_genus0 { None } else { trial(&disk) };
    // The best trial's map is kept: when its minimization converged it is the final L2 map already, else it goes on.
    let mut best = CutChoice {
        score: score(&first),
        disk,
        steps: 0,
        map: keep(first),
    };
    // The cut a step proposes depends on the circle maps alone (each from the previous step's cut), never on a
    // trial's score: the trials only pick the best cut and decide when to stop.
    let propose = |step: usize, cutset: &[bool], disk: &Disk, uv_c: &[[f64; 2]]| {
        let v = extremum(disk, uv_c);
        let mut candidate = cutset.to_vec();
        if closed_genus0 && step == 0 {
            // The first extremum replaces the arbitrary initial cut: two adjacent edges there.
            candidate.iter_mut().for_each(|c| *c = false);
            let nb = topo.neighbours(v);
            if nb.len() < 2 {
                return None;
            }
            candidate[nb[0].1 as usize] = true;
            candidate[nb[1].1 as usize] = true;
        } else {
            let path = cut::path_to_cut(topo, cutset, v);
            if path.is_empty() {
                return None;
            }
            for e in path {
                candidate[e as usize] = true;
            }
        }
        let next = cut::open(topo, &candidate).ok()?;
        Some((candidate, next))
    };
    let mut proposal = (opts.max_augment > 0)
        .then(|| propose(0, &cutset, &best.disk, &uv_c))
        .flatten();
    // A trial made during the step before, beside that step's own.
    let mut ahead: Option<Option<SquareMap>> = None;
    let mut since_best = 0;
    for step in 0..opts.max_augment {
        let Some((candidate, next)) = proposal.take() else {
            break;
        };
        let replace = closed_genus0 && step == 0;
        let more = step + 1 < opts.max_augment;
        // Two lanes: this cut's trial, and its circle map with the next proposal from it. Alone on its seed's
        // thread (one seed), the second lane runs on a second thread, and while the first lane is busy with a
        // trial it also makes the next proposal's trial (wasted only at the last step).
        let made = ahead.take();
        let busy = made.is_none();
        let second_lane = || {
            let circle = circle_param(&next, 0);
            let proposal = match (&circle, more) {
                (Ok((uv, _)), true) => propose(step + 1, &candidate, &next, uv),
                _ => None,
            };
            let ahead = (overlap && busy)
                .then(|| proposal.as_ref().map(|(_, d)| trial(d)))
                .flatten();
            (circle, proposal, ahead)
        };
        let (trial_map, (circle, next_proposal, next_trial)) = if overlap {
            std::thread::scope(|s| {
                let lane = s.spawn(second_lane);
                let t = made.unwrap_or_else(|| trial(&next));
                (t, lane.join().expect("circle map worker"))
            })
        } else {
            (made.unwrap_or_else(|| trial(&next)), second_lane())
        };
        let current = score(&trial_map);
        // An infinite trial (a map that collapsed numerically, as long protrusions do behind a short cut) is just the
        // worst score: the next path usually opens the protrusion up.
        circle?;
        proposal = next_proposal;
        ahead = next_trial;
        progress("cut", (step + 1) as f64 / opts.max_augment as f64);
        if current < best.score || replace {
            best = CutChoice {
                score: current,
                disk: next,
                steps: step + 1,
                map: keep(trial_map),
            };
            since_best = 0;
        } else {
            since_best += 1;
            if since_best >= PATIENCE {
                break;
            }
        }
    }
    if closed_genus0 && best.steps == 0 {
        let map = trial(&best.disk);
        best.score = score(&map);
        best.map = keep(map);
    }
    Ok(best)
}

/// Runs `job` for 0..`count` on `workers` threads, each taking the next index, and folds the (index, result) pairs
/// with `better`, which must choose as if the jobs had run in order, so that the answer does not depend on threads.
fn best_of<T: Send>(
    count: usize,
    workers: usize,
    job: impl Fn(usize) -> Option<T> + Sync,
    better: impl Fn(Option<(usize, T)>, Option<(usize, T)>) -> Option<(usize, T)> + Sync,
) -> Option<(usize, T)> {
    let next = std::sync::atomic::AtomicUsize::new(0);
    std::thread::scope(|s| {
        let handles: Vec<_> = (0..workers.max(1))
            .map(|_| {
                s.spawn(|| {
                    let mut mine = None;
                    loop {
                        let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        if k >= count {
                            return mine;
                        }
                        mine = better(mine, job(k).map(|r| (k, r)));
                    }
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
            })
            .fold(None, &better)
    })
}

/// `ParamMethod::Auto` tries the octahedron on closed genus-0 meshes of at most this many faces: its six trials cost
/// about as much again as the disk cut (igea, 269K faces: 7.4 → 13.0 s), and beyond it they would break the
/// converter's bound for a million faces (igea subdivided, 1.07M: 58 s and 2.6 GB instead of under 30 s and 2 GB).
const AUTO_MAX_FACES: usize = 300_000;

/// Above this many faces the octahedral trials run one at a time: two at once hold two factorizations.
const OCTAHEDRAL_PARALLEL_FACES: usize = 500_000;

/// The octahedral cut (`ParamMethod::Spherical`) whose trial map stretches least among the candidate octahedra
/// (the earlier on a tie), their trials on as many threads as there are cores.
fn octahedral_cut(topo: &Topo, vn: &[[f64; 3]], opts: &ConvertOptions) -> Result<CutChoice> {
    let candidates = octahedral::candidates(topo);
    let trial = |k: usize| -> Option<CutChoice> {
        let disk = octahedral::cut_open(topo, &candidates[k])?;
        let map = square_map(&disk, vn, opts, ParamMethod::Stretch, TRIAL_ITERATIONS).ok();
        let score = map.as_ref().map_or(f64::INFINITY, |m| m.stretch.l2);
        Some(CutChoice {
            score,
            disk,
            steps: 0,
            map: map.filter(|m| m.state.as_ref().is_some_and(|s| s.converged)),
        })
    };
    type Found = Option<(usize, CutChoice)>;
    let better = |a: Found, b: Found| -> Found {
        match (a, b) {
            (Some(a), Some(b)) => Some(if (b.1.score, b.0) < (a.1.score, a.0) {
                b
            } else {
                a
            }),
            (a, b) => a.or(b),
        }
    };
    let workers = if topo.faces.len() > OCTAHEDRAL_PARALLEL_FACES {
        1
    } else {
        std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .clamp(1, candidates.len().max(1))
    };
    let found = best_of(candidates.len(), workers, trial, better);
    found.map(|(_, c)| c).ok_or_else(|| {
        ConvertError::Cut("no octahedron's lower edges could be laid on the surface".into()).into()
    })
}

/// Converts a validated mesh into a geometry image, its sideband and a normal map.
pub fn convert(
    mesh: &Validated,
    opts: &ConvertOptions,
    progress: Progress<'_>,
) -> Result<Conversion> {
    convert_coloured(mesh, None, opts, progress)
}

/// `convert`, with the base colour image of `colour` (the source mesh as read, with its texture or vertex colours)
/// resampled on the same parametrization at the normal map's size.
pub fn convert_coloured(
    mesh: &Validated,
    colour: Option<&ColourSource>,
    opts: &ConvertOptions,
    progress: Progress<'_>,
) -> Result<Conversion> {
    convert_in_frame(mesh, colour, None, opts, progress)
}

/// `convert_coloured` with the samples quantized in `frame` (which must hold the mesh) instead of the frame fitted
/// to them: the charts of one file share a frame (§3).
pub fn convert_in_frame(
    mesh: &Validated,
    colour: Option<&ColourSource>,
    frame: Option<Frame>,
    opts: &ConvertOptions,
    progress: Progress<'_>,
) -> Result<Conversion> {
    if let Some(c) = colour {
        c.validate()
            .map_err(|e| Error::Parameter(format!("the colour source does not fit: {e}")))?;
    }
    let n = opts.size;
    if n < 9 || !(n - 1).is_power_of_two() {
        return param_err(format!("image size {n} must be 2^k + 1 (for example 257)"));
    }
    let Some((refined, k)) = refine::refine_coarse(&mesh.mesh) else {
        return convert_faces(mesh, &mesh.mesh, 0, colour, frame, opts, progress);
    };
    // A coarse mesh converts both as it is and subdivided, and the one nearer the surface is kept (the paper's
    // metric on a quick sample): subdividing wins on most such meshes (a lone triangle 85.5 → 91.6 dB at 257²,
    // a 12-triangle box 74.7 → 77.3 dB), not on all (a tetrahedron 85.4 → 82.2 dB). Both are cheap at this size.
    let fine = convert_faces(mesh, &refined, k, colour, frame, opts, progress);
    let plain = convert_faces(mesh, &mesh.mesh, 0, colour, frame, opts, &mut |_, _| {});
    match (plain, fine) {
        (Ok(p), Ok(f)) => Ok(if quick_psnr(mesh, &p) > quick_psnr(mesh, &f) {
            p
        } else {
            f
        }),
        (Ok(p), Err(_)) => Ok(p),
        (Err(_), f) => f,
    }
}

/// The paper's PSNR of a conversion's lossless remesh against `mesh`, from few samples: enough to rank two
/// conversions of a coarse mesh.
fn quick_psnr(mesh: &Validated, c: &Conversion) -> f64 {
    let n = c.image.n();
    let remeshed =
        crate::reconstruct::remesh(n, &c.image.positions(), Some(&c.sideband.fuse_map()));
    crate::metric::surface_distance(&mesh.mesh, &remeshed, 20_000, 1).psnr()
}

/// `convert` of `source`: `mesh` itself, or `mesh` after `subdivisions` midpoint subdivisions, which keep its genus
/// and boundary loops (so `mesh`'s topology still describes what is cut).
fn convert_faces(
    mesh: &Validated,
    source: &Mesh,
    subdivisions: usize,
    colour: Option<&ColourSource>,
    frame: Option<Frame>,
    opts: &ConvertOptions,
    progress: Progress<'_>,
) -> Result<Conversion> {
    let n = opts.size;
    let mut times = StageTimes::default();
    let t0 = Instant::now();
    let topo = Topo::new(source.positions.clone(), source.triangles.clone());
    let vn = sample::vertex_normals(&source.positions, &source.triangles);
    let closed_genus0 = mesh.genus == 0 && mesh.boundary_loops == 0;
    // The initial cut depends on its seed, and so does everything after it: try a few seeds spread over the mesh and
    // keep the cut whose trial parametrization stretches least. (A closed genus-0 cut is replaced at the first
    // extremum, so one seed is enough there.)
    let seeds = if closed_genus0 { 1 } else { opts.seeds.max(1) };
    let nf = source.triangles.len();
    if opts.param == ParamMethod::Spherical && !closed_genus0 {
        return param_err(format!(
            "a spherical geometry image needs a closed genus-0 surface, and this one has genus {} and {} boundary \
             loops (convert it with the disk cut: --param auto or stretch)",
            mesh.genus, mesh.boundary_loops
        ));
    }
    // Seeds run on as many threads as there are cores (more would only hold more factorizations at once: a 1M-face
    // mesh's is 450 MB); each result is deterministic, and the least stretched wins, the earlier seed on a tie, an
    // error of the earliest failing seed before any.
    let best: Result<CutChoice> = if opts.param == ParamMethod::Spherical {
        octahedral_cut(&topo, &vn, opts)
    } else if seeds == 1 {
        augmented_cut(&topo, &vn, opts, closed_genus0, 0, true, &mut *progress)
    } else {
        let workers = std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .clamp(1, seeds);
        type Found = Option<(usize, Result<CutChoice>)>;
        // What the seeds in order would give: the first error, else the first of the least stretched.
        let better = |a: Found, b: Found| -> Found {
            let (a, b) = match (a, b) {
                (Some(a), Some(b)) => (a, b),
                (a, b) => return a.or(b),
            };
            let (first, later) = if a.0 < b.0 { (a, b) } else { (b, a) };
            let later_wins = match (&first.1, &later.1) {
                (Err(_), _) => false,
                (Ok(_), Err(_)) => true,
                (Ok(p), Ok(q)) => q.score < p.score,
            };
            Some(if later_wins { later } else { first })
        };
        let job = |k: usize| {
            Some(augmented_cut(
                &topo,
                &vn,
                opts,
                closed_genus0,
                k * nf / seeds,
                false,
                &mut |_, _| {},
            ))
        };
        let found = best_of(seeds, workers, job, better);
        found.expect("at least one seed").1
    };
    let best = match best {
        Ok(disk_cut)
            if opts.param == ParamMethod::Auto && closed_genus0 && nf <= AUTO_MAX_FACES =>
        {
            match octahedral_cut(&topo, &vn, opts) {
                Ok(o) if o.score < disk_cut.score => Ok(o),
                _ => Ok(disk_cut),
            }
        }
        other => other,
    };
    let CutChoice {
        disk,
        steps,
        map: trial_map,
        ..
    } = best?;
    times.cut = t0.elapsed().as_secs_f64();
    progress("parametrize", 0.0);
    let t2 = Instant::now();
    // Reweighting that also counts the worst direction's stretch bounds anisotropy, which removes folded quads where
    // the mean-stretch map leaves long thin cells over a bend; elsewhere it can add folds and cost PSNR (fertility
    // with the L∞ weights: 723 → 2,526 folds), so it is kept only where it removes a meaningful number of folds.
    let bounded = match opts.param {
        ParamMethod::Stretch | ParamMethod::Spherical | ParamMethod::Auto => {
            Some(param::Reweight::Mixed)
        }
        ParamMethod::StretchLinf => Some(param::Reweight::Worst),
        ParamMethod::Floater => None,
    };
    // The best trial's L2 map is the final one when its minimization stopped by itself: more iterations would
    // retrace it (on a 1M-face mesh that is 12 s of 105); one that stopped at its cap goes on from there.
    let reusable = trial_map.filter(|m| {
        opts.param != ParamMethod::Floater
            && opts.stretch_iterations >= TRIAL_ITERATIONS
            && m.state.is_some()
    });
    // The bounded map replaces the L2 one only where it removes at least one fold in a thousand cells, so it is not
    // wanted for a map with fewer folds than that (igea at 1M faces: 7 solves, 10 s).
    let min_gain = (n - 1) * (n - 1) / 1000;
    // Where it may be wanted it is made on a second thread while the L2 map resumes (it starts from the mean-value
    // map, not from the L2 one; bunny: its 0.76 s beside the resumption's 0.5–0.7), and abandoned as soon as the
    // resumed map shows too few folds to want it.
    let mut speculative = None;
    let mut sampled = None;
    let mut map = match reusable {
        Some(mut m) => {
            // A trial stopped at its cap goes on from there, to the final map's cap in all (the bunny: 1.2 s less
            // than starting over).
            let SquareMap {
                disk,
                state,
                uv: m_uv,
                stretch: m_stretch,
                boundary,
                ..
            } = &mut m;
            if let Some(state) = state.as_mut().filter(|s| !s.converged) {
                let more = opts.stretch_iterations - TRIAL_ITERATIONS;
                let beside =
                    bounded.filter(|_| disk.faces.len() <= CONCURRENT_ALTERNATIVE_MAX_FACES);
                let abandon = Arc::new(AtomicBool::new(false));
                let resumed = std::thread::scope(|s| {
                    let other = beside.map(|r| {
                        let mut fork = state.fork(Some(Arc::clone(&abandon)));
                        let disk = &*disk;
                        s.spawn(move || fork.minimize(disk, opts.stretch_iterations, r))
                    });
                    let resumed = state.resume(disk, more);
                    if other.is_some() {
                        let uv = match &resumed {
                            Ok(Some((uv, _, _))) => uv,
                            _ => &*m_uv,
                        };
                        let positions = sample::sample_geometry(disk, uv, boundary, n);
                        let folds = crate::metric::folded_quads(n, &positions);
                        if folds < min_gain.max(1) {
                            abandon.store(true, Ordering::Relaxed);
                        }
                        sampled = Some((positions, folds));
                    }
                    speculative = other.map(|h| {
                        h.join()
                            .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
                    });
                    resumed
                })?;
                if let Some((uv, s, converged)) = resumed {
                    *m_uv = uv;
                    *m_stretch = s;
                    state.converged = converged;
                }
            }
            m
        }
        None => square_map(&disk, &vn, opts, opts.param, opts.stretch_iterations)?,
    };
    let (mut positions, before) = sampled.unwrap_or_else(|| {
        let positions = sample::sample_geometry(&map.disk, &map.uv, &map.boundary, n);
        let folds = crate::metric::folded_quads(n, &positions);
        (positions, folds)
    });
    if let Some(r) = bounded.filter(|_| before >= min_gain.max(1)) {
        match speculative {
            Some(made) => {
                let (uv, s, _) = made?;
                map.alternative = Some((uv, s));
            }
            None => map.add_alternative(opts.stretch_iterations, r)?,
        }
    }
    if let Some((uv, s)) = map.alternative.take().filter(|(_, s)| s.flipped == 0) {
        let other = sample::sample_geometry(&map.disk, &uv, &map.boundary, n);
        let after = crate::metric::folded_quads(n, &other);
        if after + after / 9 < before && before - after >= min_gain {
            map.uv = uv;
            map.stretch = s;
            positions = other;
        }
    }
    if opts.relax_steps > 0 {
        relax_map(&mut map, &mut positions, opts.relax_steps, n)?;
    }
    if map.stretch.flipped > 0 {
        return Err(ConvertError::Flipped {
            triangles: map.stretch.flipped,
        }
        .into());
    }
    times.param = t2.elapsed().as_secs_f64();
    progress("sample", 0.0);
    let t3 = Instant::now();
    let frame = match frame {
        Some(f) => {
            f.validate().map_err(Error::Parameter)?;
            f
        }
        None => Frame::fit(&positions, 12)?,
    };
    let image = GeometryImage {
        grid: SampleGrid::new(n, 12, sample::quantize_unfolded(n, &positions, &frame, 12))?,
        frame,
        fine: None,
    };
    let normal_map = sample::sample_normals(&map.disk, &map.uv, &map.normals, opts.normal_map);
    let colour_map = colour.map(|c| {
        let m = opts.normal_map;
        colour::colour_image(c, &sample::surface_points(&map.disk, &map.uv, m), m)
    });
    times.sample = t3.elapsed().as_secs_f64();
    Ok(Conversion {
        image,
        cut_paths: map.boundary.sideband.paths().len(),
        octahedral: map.disk.octahedral,
        sideband: map.boundary.sideband,
        normal_map,
        colour_map,
        stretch: map.stretch,
        augment_steps: steps,
        subdivisions,
        times,
    })
}
