//! Converts one mesh file to a geometry image and reports cut, stretch, times and the decoded topology.
//! `cargo run --release --example convert_one -- MESH [n] [floater]`

use gimcodec::convert::{convert, ConvertOptions, ParamMethod};
use gimcodec::mesh::{clean, load, validate};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let path = std::path::PathBuf::from(&args[1]);
    let n: usize = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(257);
    let param = if args.get(3).is_some_and(|a| a == "floater") {
        ParamMethod::Floater
    } else {
        ParamMethod::Stretch
    };
    let t = std::time::Instant::now();
    let (mesh, _) = clean(&load(&path)?);
    let v = validate(&mesh, true)?;
    let opts = ConvertOptions::default().with_size(n).with_param(param);
    let c = convert(&v, &opts, &mut |_, _| {})?;
    println!(
        "{}: faces {}, genus {}, loops {}, cut-paths {} ({} augment steps), sideband {}, L2 stretch {:.3}, efficiency {:.3}, times {:?}, total {:.2}s",
        path.display(),
        v.faces,
        v.genus,
        v.boundary_loops,
        c.cut_paths,
        c.augment_steps,
        c.sideband.label_string(),
        c.stretch.l2,
        c.stretch.efficiency,
        c.times,
        t.elapsed().as_secs_f64()
    );
    let pos = c.image.positions();
    let fused = gimcodec::reconstruct::fuse(n, &pos, &c.sideband, false);
    let m = gimcodec::reconstruct::remesh(n, &fused, Some(&c.sideband.fuse_map()));
    println!(
        "decoded topology: {:?}, genus {:?}",
        m.topology(),
        m.topology().genus()
    );
    if let Some(out) = args.get(4) {
        let mut f = std::fs::File::create(out)?;
        gimcodec::export::write_ply(&m, &mut f)?;
    }
    Ok(())
}
