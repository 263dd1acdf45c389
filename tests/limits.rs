//! `Limits::max_alloc` is a promise about the whole decode: a file decoded to a mesh and written out never needs
//! more than what the limits count from its header, and a small file claiming a huge grid is refused before
//! anything is allocated for it. A global allocator tracks this thread's peak heap.

use gimcodec::analytic::Shape;
use gimcodec::image::{Frame, GeometryImage};
use gimcodec::Limits;
use gimcodec::Rate;
use gimcodec::{
    decode, encode, DecodeOptions, EncodeInput, EncodeOptions, Error, SampleGrid, Surface,
};

mod common;
use common::peak::{self, peak_during};

#[global_allocator]
static GLOBAL: peak::Tracking = peak::Tracking;

#[test]
fn decoding_to_a_mesh_needs_no_more_than_the_limits_count() {
    for (n, rate) in [(129, Rate::Bpp(4.0)), (257, Rate::Bpp(1.0))] {
        let file = common::coded(Shape::Torus, n, rate);
        let (ply, peak) = peak_during(|| {
            let d = decode(&file, &DecodeOptions::default()).unwrap();
            let m = d.normal_map.as_ref().map_or(0, |g| g.n());
            let mesh = Surface::from(d).into_level(0).unwrap().into_mesh();
            let mut ply = Vec::new();
            gimcodec::export::write_ply(&mesh, &mut ply).unwrap();
            (ply.len(), m)
        });
        let (ply_bytes, m) = ply;
        assert!(ply_bytes > 0);
        let counted = Limits::decode_bytes(n, (m > 0).then_some(m));
        assert!(
            peak as u64 <= counted,
            "{n}²: the decode peaked at {peak} bytes, the limits count {counted}"
        );
    }
}

#[test]
fn a_small_file_claiming_a_huge_grid_is_refused_before_it_allocates() {
    let n = 2049;
    let image = GeometryImage {
        grid: SampleGrid::new(n, 12, vec![[2048; 3]; n * n]).unwrap(),
        frame: Frame {
            origin: [0.0; 3],
            scale: 1.0,
        },
        fine: None,
    };
    let file = encode(
        &EncodeInput::new(&image),
        &EncodeOptions::at(Rate::Bytes(600)),
    )
    .unwrap();
    drop(image);
    assert!(file.len() <= 600);
    let (r, peak) = peak_during(|| decode(&file, &DecodeOptions::default()));
    match r {
        Err(Error::LimitsExceeded(msg)) => assert!(msg.contains("2049"), "{msg}"),
        other => panic!(
            "a 2049² file decoded under the default limits: {:?}",
            other.map(|_| ())
        ),
    }
    assert!(peak < 1 << 20, "refusing it allocated {peak} bytes");
    // Raised limits let the same file through.
    let limits = Limits::default().with_max_alloc(1 << 30);
    assert!(decode(&file, &DecodeOptions::default().with_limits(limits)).is_ok());
}

/// A writer that only counts, standing in for the output file.
#[cfg(all(feature = "gltf", feature = "exr"))]
struct CountingSink(usize);

#[cfg(all(feature = "gltf", feature = "exr"))]
impl std::io::Write for CountingSink {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        self.0 += b.len();
        Ok(b.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// The other outputs the CLI writes: a glTF binary with its normal-map texture, and an EXR of the level's positions.
#[cfg(all(feature = "gltf", feature = "exr"))]
#[test]
fn decoding_to_gltf_or_exr_needs_no_more_than_the_limits_count() {
    let n = 257;
    let (image, sideband) = Shape::Torus.geometry_image(n).unwrap();
    let nm = Shape::Torus.normal_map(256, 8).unwrap();
    let input = EncodeInput {
        sideband: Some(&sideband),
        normal_map: Some(&nm),
        ..EncodeInput::new(&image)
    };
    let file = encode(&input, &EncodeOptions::at(Rate::Bpp(2.0))).unwrap();
    let counted = Limits::decode_bytes(n, Some(256));
    let (glb, peak_glb) = peak_during(|| {
        let d = decode(&file, &DecodeOptions::default()).unwrap();
        // As `gimcodec decode -o x.glb` does it: the normal map kept, the samples given to the surface, the asset
        // streamed to the file.
        let normal_map = d.normal_map.clone();
        let level = d.into_surface(true).into_level(0).unwrap();
        let asset = gimcodec::export::Gltf::new(&level, normal_map.as_ref()).unwrap();
        let mut out = CountingSink(0);
        asset.write_glb(&mut out).unwrap();
        out.0
    });
    let (exr, peak_exr) = peak_during(|| {
        let d = decode(&file, &DecodeOptions::default().with_normal_map(false)).unwrap();
        let frame = d.image.frame;
        let level = Surface::from(d).into_level(0).unwrap();
        gimcodec::export::write_exr(n, level.positions(), &frame, level.sideband())
            .unwrap()
            .len()
    });
    assert!(glb > 0 && exr > 0);
    eprintln!("257² with a 256² normal map: glb peak {peak_glb} B, exr peak {peak_exr} B, counted {counted} B");
    for (what, peak) in [("glb", peak_glb), ("exr", peak_exr)] {
        assert!(
            peak as u64 <= counted,
            "{what}: the decode peaked at {peak} bytes, the limits count {counted}"
        );
    }
}
