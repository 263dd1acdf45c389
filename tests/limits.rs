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
