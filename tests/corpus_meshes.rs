//! The real test meshes of corpus/meshes (copied from the project's shared corpus with its README): each imports,
//! cleans and validates with the topology its README states; the non-manifold cow is refused with an error naming
//! the pinched vertex. A missing file is a failure.

#![cfg(feature = "convert")]

mod common;

use common::corpus_mesh_path;
use gimcodec::mesh::{clean, load, validate, MeshError};

#[test]
fn corpus_meshes_validate_with_their_stated_topology() {
    // file, faces, vertices, genus, boundary loops (from corpus/meshes/README.md)
    let table = [
        ("spot.obj", 5856, 2930, 0, 0),
        ("fertility.obj", 9000, 4494, 4, 0),
        ("rocker-arm.obj", 20088, 10044, 1, 0),
        ("stanford-bunny.obj", 69451, 34834, 0, 5),
        ("horse.ply", 96966, 48485, 0, 0),
        ("igea.obj", 268686, 134345, 0, 0),
    ];
    for (name, faces, vertices, genus, loops) in table {
        let t = std::time::Instant::now();
        let raw = load(&corpus_mesh_path(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        let (mesh, report) = clean(&raw);
        let v = validate(&mesh, false).unwrap_or_else(|e| panic!("{name}: {e}"));
        eprintln!(
            "{name}: {report:?}; {} flipped; {:.2} s",
            v.flipped_faces,
            t.elapsed().as_secs_f64()
        );
        assert_eq!(
            (v.faces, v.vertices, v.genus, v.boundary_loops as i64),
            (faces, vertices, genus, loops),
            "{name}"
        );
        assert!(
            v.mesh.signed_volume() > 0.0 || loops > 0,
            "{name} is not oriented outward"
        );
    }
}

/// The real-world assets repair: the pinched cow to one genus-0 part; the teapot (a pinch) and suzanne (eyes
/// touching the head along an edge) to manifold parts whose largest is the body or the head. Without repair each is
/// refused with the error naming its problem.
#[test]
fn real_world_assets_repair_to_manifold_parts() {
    use gimcodec::mesh::repair;
    for (name, largest, split, nonmanifold, faces, genus, loops, refused) in [
        ("bad/cow.obj", false, 1, 0, 5804, 0, 0, "pinch"),
        ("teapot.obj", true, 1, 0, 3160, 0, 1, "pinch"),
        (
            "suzanne.obj",
            true,
            4,
            1,
            854,
            0,
            2,
            "more than two triangles",
        ),
    ] {
        let (mesh, _) = clean(&load(&corpus_mesh_path(name)).unwrap());
        let e = validate(&mesh, largest).unwrap_err();
        assert!(e.to_string().contains(refused), "{name}: {e}");
        let (fixed, report) = repair(&mesh);
        assert_eq!(
            (report.split_vertices, report.nonmanifold_edges),
            (split, nonmanifold),
            "{name}: {}",
            report.summary()
        );
        let v = validate(&fixed, largest).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(
            (v.faces, v.genus, v.boundary_loops),
            (faces, genus, loops),
            "{name}"
        );
    }
}

#[test]
fn the_non_manifold_cow_is_refused_by_name() {
    let (mesh, _) = clean(&load(&corpus_mesh_path("bad/cow.obj")).unwrap());
    match validate(&mesh, false) {
        Err(e @ MeshError::NonManifoldVertex { count: 1, .. }) => eprintln!("cow: {e}"),
        other => panic!("cow must fail as a non-manifold vertex, got {other:?}"),
    }
}
