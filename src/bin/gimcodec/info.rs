//! `gimcodec info`: what a file holds, without decoding coefficients.

use crate::output::read_input;
use anyhow::{Context, Result};
use gimcodec::container;
use gimcodec::Limits;
use std::fmt::Write as _;
use std::path::Path;

fn json_str(s: &str) -> String {
    let mut o = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => o.push_str("\\\""),
            '\\' => o.push_str("\\\\"),
            c if (c as u32) < 0x20 => {
                let _ = write!(o, "\\u{:04x}", c as u32);
            }
            c => o.push(c),
        }
    }
    o.push('"');
    o
}

fn json_num(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        "null".into()
    }
}

pub fn run(path: &Path, json: bool) -> Result<()> {
    let bytes = read_input(path)?;
    let f = container::parse(&bytes, false, &Limits::default())
        .with_context(|| format!("reading {}", path.display()))?;
    let h = &f.header;
    let s = &h.stream;
    let geo_bytes: usize = f
        .chunks
        .iter()
        .filter(|c| c.ty == "GDAT")
        .map(|c| c.length as usize + 12)
        .sum();
    let nrm_bytes: usize = f
        .chunks
        .iter()
        .filter(|c| c.ty == "nDAT" || c.ty == "nHDR")
        .map(|c| c.length as usize + 12)
        .sum();
    let side_bytes = f.sideband.as_ref().map_or(0, |sb| sb.pack().len());
    let bps = bytes.len() as f64 * 8.0 / (s.n * s.n) as f64;
    let mip: Vec<String> = (0..gimcodec::reconstruct::level_count(s.n, f.sideband.as_ref()))
        .map(|k| ((s.n - 1) / (1 << k) + 1).to_string())
        .collect();
    if json {
        let mut o = String::from("{\n");
        let _ = writeln!(o, "  \"file\": {},", json_str(&path.display().to_string()));
        let _ = writeln!(o, "  \"bytes\": {},", bytes.len());
        let _ = writeln!(o, "  \"bits_per_sample\": {},", json_num(bps));
        let _ = writeln!(o, "  \"truncated\": {},", f.truncated);
        let _ = writeln!(o, "  \"version\": {},", h.version);
        let _ = writeln!(o, "  \"n\": {},", s.n);
        let _ = writeln!(o, "  \"bit_depth\": {},", s.bit_depth);
        let _ = writeln!(o, "  \"filter\": {},", json_str(s.filter.name()));
        let _ = writeln!(o, "  \"levels\": {},", s.levels);
        let _ = writeln!(o, "  \"planes\": {},", s.planes);
        let _ = writeln!(o, "  \"mip_levels\": [{}],", mip.join(", "));
        let _ = writeln!(o, "  \"step\": {},", json_num(s.step));
        let _ = writeln!(
            o,
            "  \"recon_offset\": {},",
            json_num(f64::from(s.recon_offset) / 256.0)
        );
        let _ = writeln!(o, "  \"contexts\": {},", s.contexts);
        let _ = writeln!(o, "  \"frame_levels\": {},", s.frame_levels);
        if s.frame_levels > 0 {
            let _ = writeln!(
                o,
                "  \"tangent_weight\": {},",
                json_num(f64::from(s.tangent_weight + 1) / 16.0)
            );
        }
        let _ = writeln!(
            o,
            "  \"frame\": {{\"origin\": [{}, {}, {}], \"scale\": {}}},",
            json_num(h.frame.origin[0]),
            json_num(h.frame.origin[1]),
            json_num(h.frame.origin[2]),
            json_num(h.frame.scale)
        );
        match &f.sideband {
            Some(sb) => {
                let lens: Vec<String> = sb.paths().iter().map(|p| p.len.to_string()).collect();
                let _ = writeln!(
                    o,
                    "  \"sideband\": {{\"labels\": {}, \"lengths\": [{}], \"start\": {}, \"bytes\": {}}},",
                    json_str(&sb.label_string()),
                    lens.join(", "),
                    sb.start(),
                    side_bytes
                );
            }
            None => o.push_str("  \"sideband\": null,\n"),
        }
        let _ = writeln!(o, "  \"geometry_bytes\": {geo_bytes},");
        let _ = writeln!(o, "  \"normal_map_bytes\": {nrm_bytes},");
        match &f.normal {
            Some((p, _)) => {
                let _ = writeln!(
                    o,
                    "  \"normal_map\": {{\"size\": {}, \"bit_depth\": {}}},",
                    p.n, p.bit_depth
                );
            }
            None => o.push_str("  \"normal_map\": null,\n"),
        }
        let meta: Vec<String> = f
            .metadata
            .iter()
            .map(|(k, v)| format!("{}: {}", json_str(k), json_str(v)))
            .collect();
        let _ = writeln!(o, "  \"metadata\": {{{}}},", meta.join(", "));
        let chunks: Vec<String> = f
            .chunks
            .iter()
            .map(|c| {
                format!(
                    "{{\"type\": {}, \"offset\": {}, \"length\": {}, \"complete\": {}, \"crc_ok\": {}}}",
                    json_str(&c.ty),
                    c.offset,
                    c.length,
                    c.complete,
                    c.crc_ok
                )
            })
            .collect();
        let _ = writeln!(o, "  \"chunks\": [\n    {}\n  ],", chunks.join(",\n    "));
        let warnings: Vec<String> = f.warnings.iter().map(|w| json_str(w)).collect();
        let _ = writeln!(o, "  \"warnings\": [{}]", warnings.join(", "));
        o.push('}');
        outln!("{o}");
        return Ok(());
    }
    outln!(
        "{}: .gim version {}{}",
        path.display(),
        h.version,
        if f.truncated {
            " (CUT SHORT: progressive decode only)"
        } else {
            ""
        }
    );
    outln!(
        "  size          {} bytes, {:.4} bits per grid sample",
        bytes.len(),
        bps
    );
    outln!(
        "  grid          {0}×{0}, {1} bits × 3 channels (x, y, z)",
        s.n,
        s.bit_depth
    );
    outln!(
        "  transform     {}, {} levels, low band {}×{}",
        s.filter.name(),
        s.levels,
        gimcodec::wavelet::low_size(s.n, s.levels),
        gimcodec::wavelet::low_size(s.n, s.levels)
    );
    outln!(
        "  coder         {} bit planes, step {}, reconstruction offset {}, {}",
        s.planes,
        s.step,
        f64::from(s.recon_offset) / 256.0,
        if s.contexts {
            "context modelling"
        } else {
            "plain per-layer models"
        }
    );
    if s.frame_levels > 0 {
        outln!(
            "  local frames  {} finest levels as normal + tangents, tangent weight {}",
            s.frame_levels,
            f64::from(s.tangent_weight + 1) / 16.0
        );
    }
    outln!(
        "  frame         origin ({}, {}, {}), scale {} per step",
        h.frame.origin[0],
        h.frame.origin[1],
        h.frame.origin[2],
        h.frame.scale
    );
    match &f.sideband {
        Some(sb) => {
            let lens: Vec<String> = sb.paths().iter().map(|p| p.len.to_string()).collect();
            outln!(
                "  sideband      {} ({} bytes)",
                sb.label_string(),
                side_bytes
            );
            outln!(
                "                lengths {} from border position {}",
                lens.join(" "),
                sb.start()
            );
        }
        None => outln!("  sideband      none (the cut cannot be fused)"),
    }
    outln!(
        "  mip levels    {}: {} samples a side",
        mip.len(),
        mip.join(", ")
    );
    outln!(
        "  geometry      {} bytes in {} segments",
        geo_bytes,
        f.geometry.len()
    );
    if let Some((p, segs)) = &f.normal {
        outln!(
            "  normal map    {0}×{0}, {1} bits, {2} bytes in {3} segments",
            p.n,
            p.bit_depth,
            nrm_bytes,
            segs.len()
        );
    }
    for (k, v) in &f.metadata {
        outln!("  meta          {k} = {v}");
    }
    outln!("  chunks");
    for c in &f.chunks {
        outln!(
            "    {:>8}  {}  {:>8} bytes{}{}",
            c.offset,
            c.ty,
            c.length,
            if c.complete { "" } else { "  (cut)" },
            if c.complete && !c.crc_ok {
                "  (BAD CRC)"
            } else {
                ""
            }
        );
    }
    for w in &f.warnings {
        outln!("  warning       {w}");
    }
    Ok(())
}
