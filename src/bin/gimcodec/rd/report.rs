//! What `gimcodec rd` writes: rd.csv, conversions.csv, rd.json and report.md, all from the measured rows.

use super::plot::curves;
use super::sweep::{config_name, ConversionStats, Row};
use super::{DecodeTimes, RdArgs};
use crate::json::{obj, Json};
use std::fmt::Write as _;

/// A CSV number: `inf` for an exact (lossless) PSNR, empty where the value does not apply (Draco's image PSNR).
pub(super) fn fmt_num(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.4}")
    } else if v.is_nan() {
        String::new()
    } else {
        "inf".into()
    }
}

/// A CSV field, quoted when it holds a comma, a quote or a line break (a mesh's file name may).
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Every row; gimcodec's times are in-process (encode; decode to samples), the anchors' whole processes.
pub(super) fn csv(rows: &[Row]) -> String {
    let mut o = String::from("mesh,size,param,coder,mode,target_bytes,bytes,bits_per_vertex,mesh_psnr_db,image_psnr_db,encode_s,decode_s\n");
    for r in rows {
        let _ = writeln!(
            o,
            "{},{},{},{},{},{},{},{:.4},{},{},{:.5},{:.5}",
            csv_field(&r.mesh),
            r.size,
            r.param,
            r.coder,
            r.mode,
            r.target,
            r.bytes,
            r.bpv,
            fmt_num(r.psnr),
            fmt_num(r.image_psnr),
            r.encode_s,
            r.decode_s
        );
    }
    o
}

pub(super) fn conversions_csv(stats: &[ConversionStats]) -> String {
    let mut o = String::from(
        "mesh,size,param,domain,cut_paths,stretch_l2,stretch_linf,flipped_triangles,folded_quads,folded_percent\n",
    );
    for c in stats {
        let _ = writeln!(
            o,
            "{},{},{},{},{},{},{},{},{},{:.4}",
            csv_field(&c.mesh),
            c.size,
            c.param,
            c.domain,
            c.cut_paths,
            fmt_num(c.stretch_l2),
            fmt_num(c.stretch_linf),
            c.flipped,
            c.folded_quads,
            c.fold_percent()
        );
    }
    o
}

pub(super) fn json(rows: &[Row]) -> String {
    let points = rows
        .iter()
        .map(|r| {
            obj([
                ("mesh", r.mesh.as_str().into()),
                ("size", r.size.into()),
                ("param", r.param.as_str().into()),
                ("coder", r.coder.as_str().into()),
                ("mode", r.mode.into()),
                ("target_bytes", r.target.into()),
                ("bytes", r.bytes.into()),
                ("bits_per_vertex", Json::Fixed(r.bpv, 4)),
                ("mesh_psnr_db", Json::Fixed(r.psnr, 4)),
                ("image_psnr_db", Json::Fixed(r.image_psnr, 4)),
                ("encode_s", Json::Fixed(r.encode_s, 5)),
                ("decode_s", Json::Fixed(r.decode_s, 5)),
            ])
        })
        .collect();
    let doc = obj([
        ("schema_version", 1u32.into()),
        (
            "metric",
            "PSNR = 20 log10(bbox diagonal / symmetric rms surface distance)".into(),
        ),
        ("points", Json::Arr(points)),
    ]);
    doc.pretty() + "\n"
}

/// Bytes at which a curve reaches `db`, interpolated in log(bytes) between measured points; `≤ N` when even the
/// first measured point is above it, `—` when no point reaches it.
pub(super) fn bytes_at(pts: &[(f64, f64)], db: f64) -> String {
    match (bytes_to_reach(pts, db), pts.first()) {
        (Some(_), Some(p)) if p.1 >= db => format!("≤ {:.0}", p.0 * 1000.0),
        (Some(kb), _) => format!("{:.0}", kb * 1000.0),
        _ => "—".into(),
    }
}

/// Where a curve of (size, dB) points sorted by size reaches `db`, interpolated in log(size); its first point when
/// that is already above; `None` when no point reaches it.
pub(super) fn bytes_to_reach(pts: &[(f64, f64)], db: f64) -> Option<f64> {
    if let Some(w) = pts.windows(2).find(|w| w[0].1 < db && w[1].1 >= db) {
        let t = (db - w[0].1) / (w[1].1 - w[0].1);
        return Some(10f64.powf(w[0].0.log10() + t * (w[1].0.log10() - w[0].0.log10())));
    }
    pts.first().filter(|p| p.1 >= db).map(|p| p.0)
}

/// The report's "gimcodec" for a mesh: the sweep's first configuration (size, parametrization, coder).
pub(super) fn first_config(rows: &[Row], mesh: &str) -> Option<(usize, String, String)> {
    rows.iter()
        .find(|r| r.mesh == mesh && r.mode == "dedicated")
        .map(|r| (r.size, r.param.clone(), r.coder.clone()))
}

/// (bytes, dB) of the first configuration's dedicated encodes of `mesh` at `size`, by bytes.
pub(super) fn dedicated_curve(rows: &[Row], mesh: &str, size: usize) -> Vec<(f64, f64)> {
    let Some((_, param, coder)) = first_config(rows, mesh) else {
        return Vec::new();
    };
    let mut pts: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| {
            r.mesh == mesh
                && r.mode == "dedicated"
                && r.size == size
                && r.param == param
                && r.coder == coder
                && r.psnr.is_finite()
        })
        .map(|r| (r.bytes as f64, r.psnr))
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    pts
}

/// A Draco row of `mesh` at `qp`.
fn draco_row<'a>(rows: &'a [Row], mesh: &str, qp: u32) -> Option<&'a Row> {
    let param = format!("qp{qp}");
    rows.iter()
        .find(|r| r.mesh == mesh && r.coder == "draco" && r.param == param)
}

/// gimcodec's PSNR minus OpenJPEG's on the same image at `bps` bits per sample (the first configuration).
fn over_openjpeg(rows: &[Row], mesh: &str, size: usize, bps: f64) -> Option<f64> {
    let (_, param, coder) = first_config(rows, mesh)?;
    let target = super::bps_bytes(bps, size);
    let at = |c: &str, mode: &str| {
        rows.iter()
            .find(|r| {
                r.mesh == mesh
                    && r.size == size
                    && r.param == param
                    && r.coder == c
                    && r.mode == mode
                    && r.target == target
            })
            .map(|r| r.psnr)
    };
    Some(at(&coder, "dedicated")? - at("openjpeg", "anchor")?)
}

fn ms(t: Option<f64>) -> String {
    t.map_or("—".into(), |t| format!("{:.1} ms", t * 1e3))
}

fn ratio(a: Option<f64>, b: Option<f64>) -> String {
    match (a, b) {
        (Some(a), Some(b)) if b > 0.0 => format!("{:.2}×", a / b),
        _ => "—".into(),
    }
}

/// The anchors in the report: a summary over the meshes, then (per mesh, in `anchors_section`) the points.
fn anchors_summary(rows: &[Row], meshes: &[String], times: &[DecodeTimes]) -> String {
    let mut o = String::from(
        "## Against the anchors

",
    );
    o.push_str(&format!("gimcodec (each mesh's first configuration below, fused) against OpenJPEG coding the same 12-bit geometry image at the same bytes (`opj_compress -I -mct 0`, levels as gimcodec's, meshed on the grid, unfused; codestream bytes) and Draco coding the original mesh (`draco_encoder -qp Q -cl 10`). *gimcodec at qp8's PSNR*: what gimcodec's dedicated curve needs to reach Draco's PSNR (interpolated in log bytes), and its share of Draco's bytes; *129²*: the smallest file of a 129² image of the same parametrization that reaches it (searched and measured), a mesh of a quarter the vertices. Decode times are whole processes to a mesh file (OpenJPEG to raw samples), medians of {} runs, the decoders compared in one cell run in turn.

", super::TIMING_RUNS));
    let bps: Vec<String> = super::ANCHOR_BPS.iter().map(|b| format!("{b}")).collect();
    let _ = writeln!(
        o,
        "| mesh | Draco qp8 | gimcodec at qp8's PSNR | gimcodec {small}² at qp8's PSNR | Draco qp10 | gimcodec at qp10's PSNR | dB over OpenJPEG at {} b/s | decode: gimcodec / opj_decompress at 1 b/s | decode at qp8's PSNR: gimcodec / gimcodec {small}² / draco_decoder |",
        bps.join(" / "),
        small = super::SMALL_SIZE
    );
    o.push_str(
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|
",
    );
    for mesh in meshes {
        let Some((size, ..)) = first_config(rows, mesh) else {
            continue;
        };
        let curve = dedicated_curve(rows, mesh, size);
        let draco = |qp| match draco_row(rows, mesh, qp) {
            Some(d) => {
                let need = bytes_to_reach(&curve, d.psnr);
                (
                    format!("{} B, {:.2} dB", d.bytes, d.psnr),
                    need.map_or("not reached".into(), |b| {
                        format!("{b:.0} B ({:.2})", b / d.bytes as f64)
                    }),
                )
            }
            None => ("—".into(), "—".into()),
        };
        let (d8, g8) = draco(8);
        let (d10, g10) = draco(10);
        // Every size OpenJPEG coded, the first configuration's first.
        let mut sizes: Vec<usize> = rows
            .iter()
            .filter(|r| r.mesh == *mesh && r.coder == "openjpeg")
            .map(|r| r.size)
            .collect();
        sizes.sort_unstable_by_key(|&s| (s != size, s));
        sizes.dedup();
        let deltas: Vec<String> = sizes
            .iter()
            .map(|&s| {
                let d: Vec<String> = super::ANCHOR_BPS
                    .iter()
                    .map(|&b| {
                        over_openjpeg(rows, mesh, s, b).map_or("—".into(), |d| format!("{d:+.2}"))
                    })
                    .collect();
                format!("{s}²: {}", d.join(" / "))
            })
            .collect();
        let t = times.iter().find(|t| &t.mesh == mesh);
        let small_time = t.and_then(|t| t.gim129_at_qp8).map(|s| s.2);
        let small = match (t.and_then(|t| t.gim129_at_qp8), draco_row(rows, mesh, 8)) {
            (Some((bytes, db, _)), Some(d)) => format!(
                "{bytes} B ({:.2}), {db:.2} dB",
                bytes as f64 / d.bytes as f64
            ),
            _ => "—".into(),
        };
        let (vs_opj, vs_draco) = match t {
            Some(t) => (
                format!(
                    "{} / {} ({})",
                    ms(t.gim_1bps),
                    ms(t.openjpeg_1bps),
                    ratio(t.gim_1bps, t.openjpeg_1bps)
                ),
                format!(
                    "{} / {} / {} ({}, {})",
                    ms(t.gim_at_qp8),
                    ms(small_time),
                    ms(t.draco_qp8),
                    ratio(t.gim_at_qp8, t.draco_qp8),
                    ratio(small_time, t.draco_qp8)
                ),
            ),
            None => ("—".into(), "—".into()),
        };
        let _ = writeln!(
            o,
            "| {mesh} | {d8} | {g8} | {small} | {d10} | {g10} | {} | {vs_opj} | {vs_draco} |",
            deltas.join("<br>")
        );
    }
    o.push('\n');
    o
}

/// One mesh's anchor points: OpenJPEG beside gimcodec at every rate both were coded at, and Draco's sweep.
fn anchors_section(rows: &[Row], mesh: &str) -> String {
    let mut o = String::new();
    let Some((size, param, coder)) = first_config(rows, mesh) else {
        return o;
    };
    let opj: Vec<&Row> = rows
        .iter()
        .filter(|r| r.mesh == mesh && r.coder == "openjpeg" && r.size == size && r.param == param)
        .collect();
    if !opj.is_empty() {
        let _ = writeln!(
            o,
            "OpenJPEG on the same {size}² {param} image ({coder} gimcodec beside it):
"
        );
        o.push_str("| target bytes | gimcodec bytes | gimcodec dB | OpenJPEG bytes | OpenJPEG dB | difference | OpenJPEG encode / decode |
|---:|---:|---:|---:|---:|---:|---:|
");
        for r in opj {
            let g = rows.iter().find(|g| {
                g.mesh == mesh
                    && g.mode == "dedicated"
                    && g.size == size
                    && g.param == param
                    && g.coder == coder
                    && g.target == r.target
            });
            let (gb, gd, diff) = g.map_or(("—".into(), "—".into(), "—".into()), |g| {
                (
                    g.bytes.to_string(),
                    format!("{:.2}", g.psnr),
                    format!("{:+.2}", g.psnr - r.psnr),
                )
            });
            let _ = writeln!(
                o,
                "| {} | {gb} | {gd} | {} | {:.2} | {diff} | {:.1} / {:.1} ms |",
                r.target,
                r.bytes,
                r.psnr,
                r.encode_s * 1e3,
                r.decode_s * 1e3
            );
        }
        o.push('\n');
    }
    let draco: Vec<&Row> = rows
        .iter()
        .filter(|r| r.mesh == mesh && r.coder == "draco")
        .collect();
    if !draco.is_empty() {
        let curve = dedicated_curve(rows, mesh, size);
        o.push_str(
            "Draco on the original mesh:

| quantization | bytes | bits/vertex | PSNR | gimcodec bytes at that PSNR | encode / decode |
|---|---:|---:|---:|---:|---:|
",
        );
        for r in draco {
            let need = bytes_to_reach(&curve, r.psnr).map_or("not reached".into(), |b| {
                format!("{b:.0} ({:.2} of Draco's)", b / r.bytes as f64)
            });
            let _ = writeln!(
                o,
                "| {} | {} | {:.2} | {:.2} dB | {need} | {:.1} / {:.1} ms |",
                r.param,
                r.bytes,
                r.bpv,
                r.psnr,
                r.encode_s * 1e3,
                r.decode_s * 1e3
            );
        }
        o.push('\n');
    }
    o
}

pub(super) fn report_md(
    a: &RdArgs,
    rows: &[Row],
    stats: &[ConversionStats],
    meshes: &[String],
    times: &[DecodeTimes],
) -> String {
    let anchored = rows.iter().any(|r| r.mode == "anchor");
    let mut o = String::from("# Rate-distortion report\n\n");
    let cmd: Vec<String> = std::env::args().collect();
    let _ = writeln!(o, "Generated by `{}` (gimcodec {}). Every number below was measured by that run; nothing is typed by hand.\n", cmd.join(" "), env!("CARGO_PKG_VERSION"));
    let _ = writeln!(o, "PSNR = 20·log10(bbox diagonal / d), d = symmetric rms surface distance ({} area-uniform samples each way). File bytes include headers and sideband; geometry only (no normal map). *prefix* = the first N bytes of one long embedded encode.\n", a.samples);
    o.push_str("![rate-distortion against the anchors](rd.png)\n\n");
    if anchored {
        o.push_str(&anchors_summary(rows, meshes, times));
    }
    o.push_str(
        "Ablations (other sizes, parametrizations and coders): ![ablations](rd-ablation.png)\n\n",
    );
    o.push_str("Conversions (`conversions.csv`): stretch of the parametrization (normalized; L∞ is the worst triangle), triangles flipped in the parameter domain, and folded quads of the lossless image, unfused (cells where both diagonal splits face opposite ways).\n\n| mesh | size | param | domain | cut-paths | L2 stretch | L∞ stretch | flipped | folded quads |\n|---|---:|---|---|---:|---:|---:|---:|---:|\n");
    for c in stats {
        let _ = writeln!(
            o,
            "| {} | {} | {} | {} | {} | {:.3} | {:.1} | {} | {} ({:.2} %) |",
            c.mesh,
            c.size,
            c.param,
            c.domain,
            c.cut_paths,
            c.stretch_l2,
            c.stretch_linf,
            c.flipped,
            c.folded_quads,
            c.fold_percent()
        );
    }
    o.push('\n');
    for mesh in meshes {
        let _ = writeln!(o, "## {mesh}\n");
        let _ = writeln!(o, "| original | geometry image | normal map |\n|---|---|---|\n| ![](thumbs/{mesh}-original.png) | ![](thumbs/{mesh}-gim.png) | ![](thumbs/{mesh}-normals.png) |\n");
        o.push_str(&anchors_section(rows, mesh));
        let configs: Vec<String> = {
            let mut c: Vec<String> = Vec::new();
            for r in rows
                .iter()
                .filter(|r| &r.mesh == mesh && r.mode != "anchor")
            {
                let n = config_name(r.size, &r.param, &r.coder);
                if !c.contains(&n) {
                    c.push(n);
                }
            }
            c
        };
        let mut targets: Vec<usize> = rows
            .iter()
            .filter(|r| &r.mesh == mesh && r.mode == "dedicated")
            .map(|r| r.target)
            .collect();
        targets.sort_unstable();
        targets.dedup();
        let _ = writeln!(o, "| bytes | bits/vertex | {} |", configs.join(" | "));
        let _ = writeln!(
            o,
            "|---:|---:|{}|",
            configs.iter().map(|_| "---:").collect::<Vec<_>>().join("|")
        );
        let find = |cfg: &str, mode: &str, t: usize| {
            rows.iter().find(|r| {
                &r.mesh == mesh
                    && r.mode == mode
                    && config_name(r.size, &r.param, &r.coder) == cfg
                    && (mode == "lossless" || r.target == t)
            })
        };
        for &t in &targets {
            let bpv = find(&configs[0], "dedicated", t).map_or(f64::NAN, |r| r.bpv);
            let cells: Vec<String> = configs
                .iter()
                .map(|c| {
                    find(c, "dedicated", t).map_or("—".into(), |r| format!("{:.2} dB", r.psnr))
                })
                .collect();
            let _ = writeln!(o, "| {t} | {bpv:.2} | {} |", cells.join(" | "));
        }
        let cells: Vec<String> = configs
            .iter()
            .map(|c| {
                find(c, "lossless", 0).map_or("—".into(), |r| {
                    format!("{:.2} dB ({} B)", r.psnr, r.bytes)
                })
            })
            .collect();
        let _ = writeln!(o, "| lossless | | {} |\n", cells.join(" | "));
        // Bytes to reach quality levels, per configuration.
        let _ = writeln!(o, "| bytes to reach | {} |", configs.join(" | "));
        let _ = writeln!(
            o,
            "|---|{}|",
            configs.iter().map(|_| "---:").collect::<Vec<_>>().join("|")
        );
        for db in [60.0, 65.0, 70.0, 75.0] {
            let cells: Vec<String> = configs
                .iter()
                .map(|c| {
                    let pts = curves(rows, mesh)
                        .into_iter()
                        .find(|x| &x.0 == c)
                        .map(|x| x.2)
                        .unwrap_or_default();
                    bytes_at(&pts, db)
                })
                .collect();
            let _ = writeln!(o, "| {db} dB | {} |", cells.join(" | "));
        }
        // The embedded stream: prefix minus dedicated PSNR at equal bytes, its range per configuration.
        let gaps: Vec<String> = configs
            .iter()
            .map(|c| {
                let d: Vec<f64> = targets
                    .iter()
                    .filter_map(|&t| {
                        Some(find(c, "prefix", t)?.psnr - find(c, "dedicated", t)?.psnr)
                    })
                    .filter(|g| g.is_finite())
                    .collect();
                let (lo, hi) = d
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                        (a.min(x), b.max(x))
                    });
                format!("{c}: {lo:+.2} to {hi:+.2} dB")
            })
            .collect();
        let _ = writeln!(
            o,
            "\nPrefix of one long encode minus a dedicated encode of the same size (positive: the prefix is better; it has no END byte, so 1 more byte of data): {}.\n",
            gaps.join("; ")
        );
        // Penalties at equal bytes: what the Floater map and the plain (Davis-style) models cost against stretch with
        // contexts, per size: mean and worst over the rates both have.
        let mut penalties = Vec::new();
        let sizes: Vec<usize> = {
            let mut v: Vec<usize> = rows
                .iter()
                .filter(|r| &r.mesh == mesh)
                .map(|r| r.size)
                .collect();
            v.sort_unstable();
            v.dedup();
            v
        };
        for size in sizes {
            let base = config_name(size, "stretch", "context");
            for (what, other) in [
                ("Floater", config_name(size, "floater", "context")),
                ("contexts off", config_name(size, "stretch", "plain")),
            ] {
                let d: Vec<f64> = targets
                    .iter()
                    .filter_map(|&t| {
                        Some(find(&base, "dedicated", t)?.psnr - find(&other, "dedicated", t)?.psnr)
                    })
                    .filter(|x| x.is_finite())
                    .collect();
                if !d.is_empty() {
                    let mean = d.iter().sum::<f64>() / d.len() as f64;
                    let worst = d.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    penalties.push(format!(
                        "{size}² {what}: {mean:.2} dB on average, {worst:.2} dB at most"
                    ));
                }
            }
        }
        if !penalties.is_empty() {
            let _ = writeln!(
                o,
                "Penalty at equal bytes against stretch with contexts: {}.\n",
                penalties.join("; ")
            );
        }
        let thumbs: Vec<String> = targets
            .iter()
            .map(|t| format!("![{t} B](thumbs/{mesh}-{t}B.png)"))
            .chain([format!("![lossless](thumbs/{mesh}-lossless.png)")])
            .collect();
        let _ = writeln!(
            o,
            "Reconstructions ({}, {} → lossless):\n\n{}\n",
            configs[0],
            targets
                .iter()
                .map(|t| format!("{t} B"))
                .collect::<Vec<_>>()
                .join(", "),
            thumbs.join(" ")
        );
    }
    o
}
