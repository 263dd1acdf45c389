//! Conversion of the real corpus, end to end, once per mesh and method: prints seconds per stage, peak memory,
//! cut-paths, stretch efficiency, L∞ stretch, flipped parameter triangles, folded quads and the lossless 257² PSNR (10^6 samples each way):
//! the default (auto), the disk cut and the octahedron (closed genus-0 meshes) alone, and Floater.
//! `cargo bench --bench convert [-- MESH...]` on corpus/meshes; `igea-1m` is igea midpoint-subdivided once (1.07M
//! faces, the scale bound of issue 13: ≤ 30 s and ≤ 2 GB), converted by the default only.

use gimcodec::convert::{convert, ConvertOptions, ParamMethod};
use gimcodec::mesh::{clean, load, validate};
use std::time::Instant;

fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM"))
                .map(|l| l.to_string())
        })
        .and_then(|l| {
            l.split_whitespace()
                .nth(1)
                .and_then(|v| v.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

fn main() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus/meshes");
    assert!(dir.is_dir(), "{} is missing", dir.display());
    let wanted: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    let all = [
        "spot.obj",
        "fertility.obj",
        "rocker-arm.obj",
        "stanford-bunny.obj",
        "horse.ply",
        "igea.obj",
        "igea-1m",
    ];
    println!(
        "| mesh | faces | genus | method | cut-paths | stretch eff. | L∞ stretch | flipped | folded quads | PSNR dB | load s | cut s | param s | sample s | total s | peak MB |"
    );
    println!("|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for name in all
        .iter()
        .filter(|n| wanted.is_empty() || wanted.iter().any(|w| n.contains(w.as_str())))
    {
        let subdivide = *name == "igea-1m";
        // The default (`auto`: the disk cut, or the octahedron on a closed genus-0 surface where it stretches less),
        // each domain alone, and the paper's Floater baseline.
        let methods: &[(&str, ParamMethod)] = if subdivide {
            &[("auto", ParamMethod::Auto)]
        } else {
            &[
                ("auto", ParamMethod::Auto),
                ("stretch", ParamMethod::Stretch),
                ("spherical", ParamMethod::Spherical),
                ("floater", ParamMethod::Floater),
            ]
        };
        for &(label, param) in methods {
            let t0 = Instant::now();
            let file = if subdivide { "igea.obj" } else { name };
            let (mut mesh, _) = clean(&load(&dir.join(file)).expect("corpus mesh loads"));
            if subdivide {
                mesh = mesh.subdivided();
            }
            let v = validate(&mesh, false).expect("corpus mesh is valid");
            if param == ParamMethod::Spherical && (v.genus != 0 || v.boundary_loops != 0) {
                continue;
            }
            let load_s = t0.elapsed().as_secs_f64();
            let c = convert(
                &v,
                &ConvertOptions::default().with_param(param),
                &mut |_, _| {},
            )
            .expect("converts");
            let total = t0.elapsed().as_secs_f64();
            let m = gimcodec::reconstruct::remesh(
                257,
                &c.image.positions(),
                Some(&c.sideband.fuse_map()),
            );
            let psnr = gimcodec::metric::surface_distance(&v.mesh, &m, 1_000_000, 1).psnr();
            let folds = gimcodec::metric::folded_quads(257, &c.image.positions());
            println!(
                "| {name} | {} | {} | {label}{} | {} | {:.3} | {:.1} | {} | {} ({:.2} %) | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.0} |",
                v.faces,
                v.genus,
                if c.octahedral { " (octahedral)" } else { "" },
                c.cut_paths,
                c.stretch.efficiency,
                c.stretch.linf,
                c.stretch.flipped,
                folds,
                100.0 * folds as f64 / (256.0 * 256.0),
                psnr,
                load_s,
                c.times.cut,
                c.times.param,
                c.times.sample,
                total,
                peak_rss_mb()
            );
        }
    }
}
