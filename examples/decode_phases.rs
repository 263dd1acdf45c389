//! Where the time of `gimcodec decode FILE -o x.ply` goes: decode, fuse, level 0, welding and the PLY file, each
//! the fastest of REPS runs in this process (the minimum, as the machine is noisy).
//!
//!     cargo run --release --example decode_phases -- FILE.gim [REPS]
//!
//! REPS = 1 measures a cold process (first-touch page faults included) and prints the decisions decoded.

use gimcodec::{decode, DecodeOptions};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args.next().ok_or("usage: decode_phases FILE.gim [REPS]")?;
    let reps: usize = args.next().map_or(Ok(50), |s| s.parse())?;
    let bytes = std::fs::read(&path)?;
    let out_path = std::env::temp_dir().join("decode_phases.ply");
    let names = ["decode", "fuse", "level 0", "weld", "PLY file"];
    let mut best = [f64::MAX; 5];
    let mut totals = Vec::new();
    for _ in 0..reps.max(1) {
        let start = Instant::now();
        let mut marks = Vec::with_capacity(5);
        let d = decode(&bytes, &DecodeOptions::default().with_colour_map(true))?;
        marks.push(start.elapsed());
        if reps == 1 {
            eprintln!("decisions {}", d.stats.decisions);
        }
        let surface = d.into_surface(true);
        marks.push(start.elapsed());
        let level = surface.into_level(0)?;
        marks.push(start.elapsed());
        let mesh = level.into_mesh();
        marks.push(start.elapsed());
        let file = std::io::BufWriter::with_capacity(1 << 16, std::fs::File::create(&out_path)?);
        gimcodec::export::write_ply_coloured(&mesh, None, file)?;
        marks.push(start.elapsed());
        totals.push(marks[2].as_secs_f64());
        let mut last = 0.0;
        for (b, m) in best.iter_mut().zip(&marks) {
            let t = m.as_secs_f64();
            *b = b.min(t - last);
            last = t;
        }
    }
    for (name, t) in names.iter().zip(best) {
        println!("{name:10} {:.3} ms", t * 1e3);
    }
    println!("sum        {:.3} ms", best.iter().sum::<f64>() * 1e3);
    totals.sort_by(f64::total_cmp);
    println!(
        "decode to level 0: median {:.3} ms, mean {:.3} ms",
        totals[totals.len() / 2] * 1e3,
        totals.iter().sum::<f64>() / totals.len() as f64 * 1e3
    );
    std::fs::remove_file(&out_path).ok();
    Ok(())
}
