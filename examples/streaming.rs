//! A streaming client: a `.gim` file arrives in small pieces, as over a network, and the engine shows a better
//! mesh after each one. Prints, per stage, the bytes received, the decisions decoded and the mesh PSNR (the paper's
//! metric: symmetric rms surface distance over the bounding-box diagonal) against the surface before coding — or,
//! for a given file, against its complete decode.
//!
//! `cargo run --release --example streaming [FILE.gim] [PIECE_BYTES]` — without a file it streams a 257² octahedral sphere
//! coded at 12 KB in 512-byte segments. The engine's vertex and index buffers are allocated once and refilled.

use gimcodec::analytic::Shape;
use gimcodec::metric::surface_distance;
use gimcodec::reconstruct::remesh;
use gimcodec::Mesh;
use gimcodec::{Decoder, MeshBuffers, Status, Surface};
use gimcodec::{EncodeInput, EncodeOptions, Encoder, Rate};

fn main() -> gimcodec::Result<()> {
    let mut args = std::env::args().skip(1);
    let (file, reference, against): (Vec<u8>, Mesh, &str) = match args.next() {
        Some(path) => {
            let file = std::fs::read(&path)?;
            let whole = Surface::from(Decoder::from_bytes(&file, Default::default())?.decode()?);
            (file, whole.level(0)?.mesh(), "the complete decode")
        }
        None => {
            let (image, sideband) = Shape::Sphere.geometry_image(257)?;
            let mut opts = EncodeOptions::at(Rate::Bytes(12_000));
            opts.coder.segment_bytes = 512;
            let input = EncodeInput {
                sideband: Some(&sideband),
                ..EncodeInput::new(&image)
            };
            let file = Encoder::new(opts)?.encode(&input)?;
            let original = remesh(257, &image.positions(), Some(&sideband.fuse_map()));
            (file, original, "the surface before coding")
        }
    };
    let piece: usize = args
        .next()
        .and_then(|a| a.parse().ok())
        .unwrap_or(700)
        .max(1);

    let mut decoder = Decoder::new(Default::default());
    let mut buffers = MeshBuffers::default();
    let mut received = 0;
    let mut shown_header = false;
    println!("PSNR against {against}");
    println!(
        "{:>8} {:>12} {:>12} {:>9} {:>10}",
        "bytes", "decisions", "status", "PSNR dB", "triangles"
    );
    for bytes in file.chunks(piece) {
        received += bytes.len();
        let status = decoder.feed(bytes)?;
        // A piece can complete the header and a segment at once (the status is then BetterImage), so look at
        // the header itself.
        if let (false, Some(h)) = (shown_header, decoder.header()) {
            if decoder.level_count().is_some() {
                shown_header = true;
                println!(
                    "{received:>8} {:>12} {:>12}   {}×{} grid, {} mip levels, sideband {}",
                    0,
                    "header",
                    h.stream.n,
                    h.stream.n,
                    decoder.level_count().unwrap_or(1),
                    decoder
                        .sideband()
                        .map_or("none".into(), |s| s.label_string())
                );
            }
        }
        match status {
            status @ (Status::BetterImage | Status::Complete) => {
                let surface = decoder.current()?.expect("the header came first");
                let level = surface.level(0)?;
                level.fill(&mut buffers); // reuses the buffers' memory after the first stage
                let psnr = surface_distance(&level.mesh(), &reference, 100_000, 1).psnr();
                println!(
                    "{received:>8} {:>12} {:>12} {psnr:>9.2} {:>10}",
                    decoder.stats().map_or(0, |s| s.decisions),
                    format!("{status:?}"),
                    buffers.indices.len() / 3
                );
            }
            Status::HeaderReady | Status::NeedMoreData => {}
        }
    }
    decoder.finish()?;
    println!(
        "{} bytes in {} pieces of {piece}",
        file.len(),
        file.len().div_ceil(piece)
    );
    Ok(())
}
