//! A streaming client: a `.gim` file arrives in small pieces, as over a network, and the engine shows a better
//! mesh after each one. Prints, per stage, the bytes received, the decisions decoded and the mesh PSNR (the paper's
//! metric: symmetric rms surface distance over the bounding-box diagonal) against the fully decoded surface.
//!
//! `cargo run --release --example streaming [FILE.gim] [PIECE_BYTES]` — without a file it streams a 257² torus
//! coded at 24 KB in 1 KB segments. The engine's vertex and index buffers are allocated once and refilled.

use gimcodec::analytic::Surface as Analytic;
use gimcodec::codec::{EncodeInput, EncodeOptions, Encoder, Rate};
use gimcodec::decode::{Decoder, MeshBuffers, Status};
use gimcodec::metric::surface_distance;

fn main() -> gimcodec::Result<()> {
    let mut args = std::env::args().skip(1);
    let file = match args.next() {
        Some(path) => std::fs::read(&path)?,
        None => {
            let (image, sideband) = Analytic::Torus.geometry_image(257)?;
            let mut opts = EncodeOptions::at(Rate::Bytes(24_000));
            opts.coder.segment_bytes = 1024;
            Encoder::new(opts)?.encode(&EncodeInput {
                sideband: Some(&sideband),
                ..EncodeInput::new(&image)
            })?
        }
    };
    let piece: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(700);

    let reference = Decoder::from_bytes(&file, Default::default())?
        .decode()
        .map(|d| gimcodec::decode::Surface::new(&d))?;
    let reference_mesh = reference.level(0)?.mesh();

    let mut decoder = Decoder::new(Default::default());
    let mut buffers = MeshBuffers::default();
    let mut received = 0;
    println!(
        "{:>8} {:>12} {:>10} {:>9} {:>10}",
        "bytes", "decisions", "status", "PSNR dB", "triangles"
    );
    for bytes in file.chunks(piece.max(1)) {
        received += bytes.len();
        let status = decoder.feed(bytes)?;
        match status {
            Status::HeaderReady => {
                let h = decoder.header().expect("header ready");
                println!(
                    "{received:>8} {:>12} {:>10}   {}×{} grid, {} mip levels, sideband {}",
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
            Status::BetterImage | Status::Complete => {
                let surface = decoder.current()?.expect("the header came first");
                let level = surface.level(0)?;
                level.fill(&mut buffers); // reuses the buffers' memory after the first stage
                let psnr = surface_distance(&level.mesh(), &reference_mesh, 100_000, 1).psnr();
                println!(
                    "{received:>8} {:>12} {:>10} {:>9.2} {:>10}",
                    decoder.stats().map_or(0, |s| s.decisions),
                    format!("{status:?}"),
                    psnr,
                    buffers.indices.len() / 3
                );
            }
            Status::NeedMoreData => {}
        }
    }
    decoder.finish()?;
    println!(
        "{} bytes in {} pieces of {piece}",
        file.len(),
        file.len().div_ceil(piece.max(1))
    );
    Ok(())
}
