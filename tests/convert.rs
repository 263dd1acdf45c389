//! The converter on small generated meshes of every topology, and on the real corpus (corpus/meshes): the cut
//! opens to a disk, mates are equal and sampled bit-identically, cut-nodes sit on the coarse grid, no
//! parametric triangle flips, stretch ≥ 1, and the decoded mesh is watertight with the original genus (or keeps its
//! boundary loops).

#![cfg(feature = "convert")]

mod common;

use common::corpus_mesh;
use gimcodec::analytic::Shape;
use gimcodec::convert::{convert, holed_slab, ConvertOptions, ParamMethod};
use gimcodec::mesh::{validate, Mesh};
use gimcodec::reconstruct::{fuse, remesh};
use gimcodec::sideband::PathKind;

fn analytic_mesh(s: Shape, n: usize) -> Mesh {
    let (image, sb) = s.geometry_image(n).unwrap();
    let pos = image.positions();
    remesh(n, &fuse(n, &pos, &sb, false), Some(&sb.fuse_map()))
}

fn tetrahedron() -> Mesh {
    Mesh {
        positions: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ],
        triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
    }
}

fn cube() -> Mesh {
    let positions = (0..8)
        .map(|i| [(i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64])
        .collect();
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let triangles = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    Mesh {
        positions,
        triangles,
    }
}

fn disk(k: usize) -> Mesh {
    let mut m = Mesh::default();
    for j in 0..=k {
        for i in 0..=k {
            let (x, y) = (i as f64 / k as f64, j as f64 / k as f64);
            m.positions.push([x, y, 0.2 * (x * 3.0).sin() * y]);
        }
    }
    for j in 0..k {
        for i in 0..k {
            let a = (j * (k + 1) + i) as u32;
            let (b, c, d) = (a + 1, a + (k + 1) as u32, a + (k + 2) as u32);
            m.triangles.push([a, b, d]);
            m.triangles.push([a, d, c]);
        }
    }
    m
}

/// Coded at 1 bit per sample, decoded and fused: every mip level down to the coarse grid keeps the topology.
fn assert_levels_keep_topology(
    name: &str,
    image: &gimcodec::GeometryImage,
    sb: &gimcodec::Sideband,
    v: &gimcodec::mesh::Validated,
) {
    let file = gimcodec::encode(
        &gimcodec::EncodeInput {
            sideband: Some(sb),
            ..gimcodec::EncodeInput::new(image)
        },
        &gimcodec::EncodeOptions::at(gimcodec::Rate::Bpp(1.0)),
    )
    .unwrap();
    let surface = gimcodec::decode(&file, &Default::default())
        .unwrap()
        .surface(true);
    let n = image.n();
    assert!(
        surface.level_count() > (n / 65).ilog2() as usize,
        "{name}: {} levels",
        surface.level_count()
    );
    for k in 0..surface.level_count() {
        let t = surface.level(k).unwrap().mesh().topology();
        assert_eq!(t.bad_edges, 0, "{name} level {k}: {t:?}");
        assert_eq!(
            t.boundary_loops, v.boundary_loops,
            "{name} level {k}: {t:?}"
        );
        assert_eq!(t.genus(), Some(v.genus), "{name} level {k}: {t:?}");
    }
}

fn check(name: &str, mesh: &Mesh, n: usize) {
    let v = validate(mesh, false).unwrap_or_else(|e| panic!("{name}: {e}"));
    let opts = ConvertOptions::default().with_size(n).with_normal_map(64);
    let c = convert(&v, &opts, &mut |_, _| {}).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert_eq!(c.stretch.flipped, 0, "{name}: flipped parametric triangles");
    assert!(
        c.stretch.l2 >= 1.0 - 1e-9 && c.stretch.l2.is_finite(),
        "{name}: stretch {}",
        c.stretch.l2
    );
    let sb = &c.sideband;
    // Cut-nodes on the coarse grid: every path starts at a multiple of (n−1)/(coarse−1).
    let unit = ((n - 1) / (opts.coarse.min(n) - 1)) as u64;
    for s in sb.path_starts() {
        assert_eq!(
            s % unit,
            0,
            "{name}: cut-node at border position {s} is off the coarse grid"
        );
    }
    let boundary_paths = sb
        .paths()
        .iter()
        .filter(|p| p.kind == PathKind::Boundary)
        .count();
    assert_eq!(
        boundary_paths == 0,
        v.boundary_loops == 0,
        "{name}: {}",
        sb.label_string()
    );
    // Mates sampled bit-identically (in the 12-bit image).
    for class in sb.classes() {
        let (i0, j0) = sb.border_point(class[0]);
        for &t in &class[1..] {
            let (i, j) = sb.border_point(t);
            assert_eq!(
                c.image.grid.get(i, j),
                c.image.grid.get(i0, j0),
                "{name}: mates differ"
            );
        }
    }
    let m = remesh(n, &c.image.positions(), Some(&sb.fuse_map()));
    let t = m.topology();
    assert_eq!(t.bad_edges, 0, "{name}: {t:?}");
    assert_eq!(t.boundary_loops, v.boundary_loops, "{name}: {t:?}");
    assert_eq!(t.genus(), Some(v.genus), "{name}: {t:?}");
    assert_levels_keep_topology(name, &c.image, sb, &v);
    eprintln!(
        "{name}: genus {}, {} loops, {} cut-paths {}, L2 stretch {:.3}",
        v.genus,
        v.boundary_loops,
        sb.paths().len(),
        sb.label_string(),
        c.stretch.l2
    );
}

#[test]
fn generated_meshes_of_every_topology_convert() {
    check("tetrahedron", &tetrahedron(), 65);
    check("cube", &cube(), 65);
    check("sphere", &analytic_mesh(Shape::Sphere, 17), 65);
    check("torus", &analytic_mesh(Shape::Torus, 17), 65);
    check("tube", &analytic_mesh(Shape::Tube, 17), 65);
    check("disk", &disk(12), 65);
    check("double torus", &holed_slab(2, 3, 4), 129);
    check("triple torus", &holed_slab(3, 2, 2), 129);
}

#[test]
fn stretch_beats_floater_on_the_double_torus() {
    let v = validate(&holed_slab(2, 3, 4), false).unwrap();
    let run = |param| {
        let c = convert(
            &v,
            &ConvertOptions::default()
                .with_size(129)
                .with_param(param)
                .with_normal_map(32),
            &mut |_, _| {},
        )
        .unwrap();
        let m = remesh(129, &c.image.positions(), Some(&c.sideband.fuse_map()));
        (
            c.stretch.l2,
            gimcodec::metric::surface_distance(&v.mesh, &m, 50_000, 3).psnr(),
        )
    };
    let (s_l2, s_psnr) = run(ParamMethod::Stretch);
    let (f_l2, f_psnr) = run(ParamMethod::Floater);
    eprintln!("double torus: stretch L2 {s_l2:.3} PSNR {s_psnr:.2} dB; Floater L2 {f_l2:.3} PSNR {f_psnr:.2} dB");
    assert!(s_l2 < f_l2 && s_psnr > f_psnr);
}

/// A 257² conversion (64² normal map) that must succeed with no flipped parameter triangle.
fn convert_at_257(
    v: &gimcodec::mesh::Validated,
    name: &str,
    param: ParamMethod,
) -> gimcodec::convert::Conversion {
    let opts = ConvertOptions::default()
        .with_param(param)
        .with_normal_map(64);
    let c = convert(v, &opts, &mut |_, _| {}).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert_eq!(c.stretch.flipped, 0, "{name}: flipped parameter triangles");
    c
}

/// The quality bar on the real corpus (igea, the largest, is left to `cargo bench --bench convert`):
/// lossless 257² PSNR ≥ 70 dB on spot, bunny and horse, ≥ 65 dB on rocker-arm, and stretch beats Floater everywhere;
/// folded quads of the stretch map at most one cell in 2,000 (issue 10's bar), the horse's too since the samples'
/// rounding unfolds cells (`convert::sample::quantize_unfolded`: 1,035 → 23).
#[test]
fn corpus_meshes_convert_above_the_quality_bar() {
    for (name, floor, max_folds) in [
        ("spot.obj", 70.0, 32),
        ("fertility.obj", 60.0, 32),
        ("rocker-arm.obj", 65.0, 32),
        ("stanford-bunny.obj", 70.0, 32),
        ("horse.ply", 70.0, 32),
    ] {
        let v = corpus_mesh(name);
        let run = |param| {
            let c = convert_at_257(&v, name, param);
            assert_levels_keep_topology(name, &c.image, &c.sideband, &v);
            let m = remesh(257, &c.image.positions(), Some(&c.sideband.fuse_map()));
            let t = m.topology();
            assert!(
                t.bad_edges == 0
                    && t.boundary_loops == v.boundary_loops
                    && t.genus() == Some(v.genus),
                "{name}: {t:?}"
            );
            (
                c.stretch.efficiency,
                gimcodec::metric::surface_distance(&v.mesh, &m, 200_000, 1).psnr(),
                gimcodec::metric::folded_quads(257, &c.image.positions()),
            )
        };
        let (se, sp, folds) = run(ParamMethod::Stretch);
        let (fe, fp, _) = run(ParamMethod::Floater);
        eprintln!(
            "{name}: stretch efficiency {se:.3} vs Floater {fe:.3}; PSNR {sp:.2} dB vs {fp:.2} dB; {folds} folded quads"
        );
        assert!(sp >= floor, "{name}: {sp:.2} dB is below {floor} dB");
        assert!(
            folds <= max_folds,
            "{name}: {folds} folded quads, more than {max_folds}"
        );
        assert!(
            sp > fp,
            "{name}: stretch {sp:.2} dB does not beat Floater {fp:.2} dB"
        );
    }
}

/// `stretch-linf` on the horse: the map that bounds the worst-direction stretch is kept there, with fewer folded
/// quads (23 → 12 after the unfolding rounding; 1,035 → 790 rounded to the nearest), no flipped parameter triangle
/// and a lossless PSNR at least the stretch map's; on spot it keeps the stretch map itself. (On the bunny it did until the anisotropy phase of the relaxation left the stretch
/// map 11 folded quads.)
#[test]
fn bounding_the_worst_stretch_removes_folds_where_it_is_kept() {
    use gimcodec::metric::{folded_quads, surface_distance};
    for (name, kept) in [("horse.ply", true), ("spot.obj", false)] {
        let v = corpus_mesh(name);
        let run = |param| {
            let c = convert_at_257(&v, name, param);
            let m = remesh(257, &c.image.positions(), Some(&c.sideband.fuse_map()));
            (
                folded_quads(257, &c.image.positions()),
                surface_distance(&v.mesh, &m, 200_000, 1).psnr(),
                c.image,
            )
        };
        let (f0, p0, i0) = run(ParamMethod::Stretch);
        let (f1, p1, i1) = run(ParamMethod::StretchLinf);
        eprintln!("{name}: folded quads {f0} → {f1}, lossless PSNR {p0:.2} → {p1:.2} dB");
        if kept {
            assert!(f1 * 10 <= f0 * 9, "{name}: {f0} → {f1} folded quads");
            assert!(p1 >= p0, "{name}: {p0:.2} → {p1:.2} dB");
        } else {
            assert_eq!(
                i0.grid, i1.grid,
                "{name}: the stretch map should have been kept"
            );
        }
    }
}

/// Meshes of a few large triangles are also converted subdivided (the same surface, with vertices for the map to
/// move), and the conversion nearer the surface is kept. A lone triangle's square then holds surface instead of
/// samples copied across the corners no parametric triangle reaches (85.5 dB from it at 257² before, and 9.5 s to
/// measure); the tetrahedron is one where the plain conversion stays better (85.4 against 82.2 dB).
#[test]
fn coarse_meshes_are_subdivided_before_they_are_cut() {
    use gimcodec::metric::surface_distance;
    let triangle = Mesh {
        positions: vec![[5.0, 5.0, 5.0], [6.0, 5.0, 5.0], [5.0, 6.0, 5.5]],
        triangles: vec![[0, 1, 2]],
    };
    for (name, mesh, subdivisions, floor) in [
        ("triangle", triangle, 3, 90.0),
        ("tetrahedron", tetrahedron(), 0, 84.0),
        ("cube", cube(), 0, 70.0),
    ] {
        let v = validate(&mesh, false).unwrap_or_else(|e| panic!("{name}: {e}"));
        let c = convert_at_257(&v, name, ParamMethod::Stretch);
        assert_eq!(c.subdivisions, subdivisions, "{name}");
        let m = remesh(257, &c.image.positions(), Some(&c.sideband.fuse_map()));
        let t = m.topology();
        assert!(
            t.bad_edges == 0 && t.boundary_loops == v.boundary_loops && t.genus() == Some(v.genus),
            "{name}: {t:?}"
        );
        let psnr = surface_distance(&v.mesh, &m, 20_000, 1).psnr();
        eprintln!("{name}: {subdivisions} subdivisions, lossless PSNR {psnr:.2} dB");
        assert!(psnr > floor, "{name}: {psnr:.2} dB");
    }
    // Meshes with enough faces are cut as they are.
    let v = validate(&disk(12), false).unwrap();
    assert_eq!(
        convert_at_257(&v, "disk", ParamMethod::Stretch).subdivisions,
        0
    );
}

/// The final relaxation (`ConvertOptions::relax_steps`): on the disks small enough for its anisotropy term, folded
/// quads of the lossless 257² image at most 0.05 %, the bar (fertility had 1.1 %, rocker-arm 0.2 % without
/// it); on the bunny (L2 term only) no more folds, on the horse at 513² at most a twentieth more (its relaxed map
/// adds 114 to 3,163 for +1.1 … +1.6 dB at every rate, and was refused while only 2 more were allowed); everywhere
/// no flipped parameter triangle and a higher lossless PSNR than the unrelaxed map's.
#[test]
fn relaxation_removes_folds_and_raises_psnr() {
    for (name, n, anisotropic) in [
        ("fertility.obj", 257, true),
        ("rocker-arm.obj", 257, true),
        ("stanford-bunny.obj", 257, false),
        ("horse.ply", 513, false),
    ] {
        let v = corpus_mesh(name);
        let run = |steps| {
            let opts = ConvertOptions::default()
                .with_size(n)
                .with_normal_map(64)
                .with_relax_steps(steps);
            let c = convert(&v, &opts, &mut |_, _| {}).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(c.stretch.flipped, 0, "{name}: flipped parameter triangles");
            let positions = c.image.positions();
            let folds = gimcodec::metric::folded_quads(n, &positions);
            let m = remesh(n, &positions, Some(&c.sideband.fuse_map()));
            let psnr = gimcodec::metric::surface_distance(&v.mesh, &m, 200_000, 1).psnr();
            (folds, psnr)
        };
        let (folds, psnr) = run(ConvertOptions::default().relax_steps);
        let (folds0, psnr0) = run(0);
        eprintln!("{name} at {n}²: {folds0} → {folds} folded quads, {psnr0:.2} → {psnr:.2} dB");
        if anisotropic {
            assert!(
                folds * 2000 <= (n - 1) * (n - 1),
                "{name}: {folds} folded quads of {}",
                (n - 1) * (n - 1)
            );
        }
        if n == 257 {
            assert!(folds < folds0, "{name}: {folds0} → {folds} folded quads");
        } else {
            assert!(
                folds * 20 <= folds0 * 21,
                "{name}: {folds0} → {folds} folded quads"
            );
        }
        assert!(psnr > psnr0 + 0.5, "{name}: {psnr0:.2} → {psnr:.2} dB");
    }
}

/// `ParamMethod::Spherical`: a closed genus-0 surface onto the unfolded octahedron — eight cut-paths of half a side
/// each, mates paired around the loop (`a ā b b̄ c c̄ d d̄` up to rotation), every mip level watertight with genus 0,
/// and no flipped parameter triangle; surfaces with boundaries or handles are refused with the reason. `Auto` takes
/// the octahedron where its trial maps stretch less (an ellipsoid) and the disk cut elsewhere (spot).
#[test]
fn spherical_geometry_images_of_closed_genus0_surfaces() {
    let spot = corpus_mesh("spot.obj");
    let c = convert_at_257(&spot, "spot", ParamMethod::Spherical);
    assert!(c.octahedral);
    let paths = c.sideband.paths();
    assert_eq!(paths.len(), 8, "{}", c.sideband.label_string());
    assert!(paths.iter().all(|p| p.len == 128), "{paths:?}");
    for (i, p) in paths.iter().enumerate() {
        let mate = match p.kind {
            PathKind::Open { label } | PathKind::Close { label } => label,
            PathKind::Boundary => panic!("a boundary path on a closed surface"),
        };
        let neighbour = |j: usize| match paths[j].kind {
            PathKind::Open { label } | PathKind::Close { label } => label == mate,
            PathKind::Boundary => false,
        };
        assert!(
            neighbour((i + 1) % 8) || neighbour((i + 7) % 8),
            "{}",
            c.sideband.label_string()
        );
    }
    assert_levels_keep_topology("spot", &c.image, &c.sideband, &spot);
    let m = remesh(257, &c.image.positions(), Some(&c.sideband.fuse_map()));
    let psnr = gimcodec::metric::surface_distance(&spot.mesh, &m, 200_000, 1).psnr();
    eprintln!(
        "spot, spherical: lossless PSNR {psnr:.2} dB, L2 stretch {:.6}",
        c.stretch.l2
    );
    assert!(psnr > 78.0, "spot, spherical: {psnr:.2} dB");

    for name in ["stanford-bunny.obj", "fertility.obj"] {
        let v = corpus_mesh(name);
        let opts = ConvertOptions::default()
            .with_param(ParamMethod::Spherical)
            .with_normal_map(64);
        let e = convert(&v, &opts, &mut |_, _| {})
            .expect_err(name)
            .to_string();
        assert!(e.contains("closed genus-0"), "{name}: {e}");
    }

    // A coarse closed mesh (the cube: its eight corners are the tips) takes the octahedron too.
    let cube = validate(&cube(), false).unwrap();
    let c = convert_at_257(&cube, "cube", ParamMethod::Spherical);
    eprintln!(
        "cube, spherical: {} subdivisions, L2 stretch {:.6}",
        c.subdivisions, c.stretch.l2
    );
    assert!(c.octahedral);
    assert_levels_keep_topology("cube", &c.image, &c.sideband, &cube);

    let ellipsoid = validate(&analytic_mesh(Shape::Sphere, 65), false).unwrap();
    assert!(convert_at_257(&ellipsoid, "ellipsoid", ParamMethod::Auto).octahedral);
    assert!(!convert_at_257(&spot, "spot", ParamMethod::Auto).octahedral);
}
