//! `gimcodec info`: what a file holds, without decoding coefficients.

use crate::json::{obj, Json};
use crate::output::read_input;
use anyhow::{Context, Result};
use gimcodec::container;
use gimcodec::Limits;
use std::path::Path;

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
    let [nrm_bytes, colour_bytes] = f.attribute_bytes;
    let side_bytes = f.sideband.as_ref().map_or(0, |sb| sb.pack().len());
    let samples: usize = (0..h.chart_count())
        .map(|k| h.chart_stream(k).n.pow(2))
        .sum();
    let bps = bytes.len() as f64 * 8.0 / samples as f64;
    // Charts after the first: size, bit planes, sideband and segments (a file of several, one per part of a mesh).
    let extra: Vec<(usize, u8, String, usize)> = h
        .extra_charts
        .iter()
        .zip(f.geometry.iter().skip(1))
        .map(|(c, segs)| {
            (
                c.stream.n,
                c.stream.planes,
                c.sideband
                    .as_ref()
                    .map_or_else(|| "no sideband".into(), |sb| sb.label_string()),
                segs.len(),
            )
        })
        .collect();
    let mip: Vec<usize> = (0..gimcodec::reconstruct::level_count(s.n, f.sideband.as_ref()))
        .map(|k| (s.n - 1) / (1 << k) + 1)
        .collect();
    if json {
        let sideband = f.sideband.as_ref().map(|sb| {
            obj([
                ("labels", sb.label_string().into()),
                (
                    "lengths",
                    Json::Arr(sb.paths().iter().map(|p| p.len.into()).collect()),
                ),
                ("start", sb.start().into()),
                ("bytes", side_bytes.into()),
            ])
        });
        let normal_map = f
            .normal
            .as_ref()
            .map(|(p, _)| obj([("size", p.n.into()), ("bit_depth", p.bit_depth.into())]));
        let colour_map = f
            .colour
            .as_ref()
            .map(|(p, _)| obj([("size", p.n.into()), ("bit_depth", p.bit_depth.into())]));
        let chunks = f
            .chunks
            .iter()
            .map(|c| {
                obj([
                    ("type", c.ty.as_str().into()),
                    ("offset", c.offset.into()),
                    ("length", c.length.into()),
                    ("complete", c.complete.into()),
                    ("crc_ok", c.crc_ok.into()),
                ])
            })
            .collect();
        let mut fields = vec![
            ("file", path.display().to_string().into()),
            ("bytes", bytes.len().into()),
            ("bits_per_sample", bps.into()),
            ("truncated", f.truncated.into()),
            ("version", h.version.into()),
            ("n", s.n.into()),
            ("bit_depth", s.bit_depth.into()),
            ("filter", s.filter.name().into()),
            ("levels", s.levels.into()),
            ("planes", s.planes.into()),
            (
                "mip_levels",
                Json::Arr(mip.iter().map(|&m| m.into()).collect()),
            ),
            ("step", s.step.into()),
            ("recon_offset", (f64::from(s.recon_offset) / 256.0).into()),
            ("contexts", s.contexts.into()),
            ("frame_levels", s.frame_levels.into()),
        ];
        if s.frame_levels > 0 {
            fields.push((
                "tangent_weight",
                (f64::from(s.tangent_weight + 1) / 16.0).into(),
            ));
        }
        fields.extend([
            (
                "frame",
                obj([
                    (
                        "origin",
                        Json::Arr(h.frame.origin.iter().map(|&v| v.into()).collect()),
                    ),
                    ("scale", h.frame.scale.into()),
                ]),
            ),
            ("sideband", sideband.unwrap_or(Json::Null)),
            ("charts", h.chart_count().into()),
            (
                "extra_charts",
                Json::Arr(
                    extra
                        .iter()
                        .map(|(n, planes, labels, segs)| {
                            obj([
                                ("n", (*n).into()),
                                ("planes", (*planes).into()),
                                ("sideband", labels.as_str().into()),
                                ("segments", (*segs).into()),
                            ])
                        })
                        .collect(),
                ),
            ),
            ("geometry_bytes", geo_bytes.into()),
            ("normal_map_bytes", nrm_bytes.into()),
            ("normal_map", normal_map.unwrap_or(Json::Null)),
            ("colour_map_bytes", colour_bytes.into()),
            ("colour_map", colour_map.unwrap_or(Json::Null)),
            (
                "metadata",
                Json::Obj(
                    f.metadata
                        .iter()
                        .map(|(k, v)| (k.clone(), v.as_str().into()))
                        .collect(),
                ),
            ),
            ("chunks", Json::Arr(chunks)),
            (
                "warnings",
                Json::Arr(f.warnings.iter().map(|w| w.as_str().into()).collect()),
            ),
        ]);
        let doc = Json::Obj(
            fields
                .into_iter()
                .map(|(k, v)| (k.to_string(), v))
                .collect(),
        );
        outln!("{}", doc.pretty());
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
        s.low_band_size(),
        s.low_band_size()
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
        mip.iter()
            .map(|m| m.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    if !extra.is_empty() {
        outln!(
            "  charts        {} (one per part of a mesh); chart 0 is described above",
            h.chart_count()
        );
        for (k, (n, planes, labels, segs)) in extra.iter().enumerate() {
            outln!(
                "    chart {:<4}  {n}×{n}, {planes} bit planes, {labels}, {segs} segments",
                k + 1
            );
        }
    }
    outln!(
        "  geometry      {} bytes in {} segments",
        geo_bytes,
        f.geometry.iter().map(Vec::len).sum::<usize>()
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
    if let Some((p, segs)) = &f.colour {
        outln!(
            "  base colour   {0}×{0}, 8-bit sRGB coded as YCoCg-R, {1} bytes in {2} segments",
            p.n,
            colour_bytes,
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
