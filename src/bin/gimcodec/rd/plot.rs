//! The plots of `gimcodec rd`: one panel per mesh, bytes against mesh PSNR, as SVG and as a PNG picture.

use super::sweep::{config_name, Row};
use std::fmt::Write as _;

/// Curves per mesh: (config name, dashed, points sorted by bytes).
/// A plotted curve: its label, whether it is dashed, and its (KB, dB) points.
pub(super) type Curve = (String, bool, Vec<(f64, f64)>);

pub(super) fn curves(rows: &[Row], mesh: &str) -> Vec<Curve> {
    let mut names: Vec<(String, &'static str)> = Vec::new();
    for r in rows
        .iter()
        .filter(|r| r.mesh == mesh && r.mode != "lossless")
    {
        let key = (config_name(r.size, &r.param, &r.coder), r.mode);
        if !names.contains(&key) {
            names.push(key);
        }
    }
    names
        .into_iter()
        .map(|(cfg, mode)| {
            let mut pts: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| {
                    r.mesh == mesh
                        && r.mode == mode
                        && config_name(r.size, &r.param, &r.coder) == cfg
                        && r.psnr.is_finite()
                })
                .map(|r| (r.bytes as f64 / 1000.0, r.psnr))
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let label = if mode == "prefix" {
                format!("{cfg} (prefix)")
            } else {
                cfg
            };
            (label, mode == "prefix", pts)
        })
        .collect()
}

const COLORS: [&str; 8] = [
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf",
];
const RGB: [[u8; 3]; 8] = [
    [31, 119, 180],
    [214, 39, 40],
    [44, 160, 44],
    [255, 127, 14],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [23, 190, 207],
];
const PANEL: (f64, f64) = (420.0, 300.0);

/// Panel geometry shared by the SVG and PNG plots: x = log10(KB), y = dB.
pub(super) struct Axes {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

pub(super) fn axes(rows: &[Row], mesh: &str) -> Axes {
    let pts: Vec<(f64, f64)> = curves(rows, mesh).into_iter().flat_map(|c| c.2).collect();
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (x, y) in pts {
        x0 = x0.min(x.log10());
        x1 = x1.max(x.log10());
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if !x0.is_finite() {
        return Axes {
            x0: -1.0,
            x1: 2.0,
            y0: 30.0,
            y1: 90.0,
        };
    }
    Axes {
        x0: x0.floor(),
        x1: x1.ceil().max(x0.floor() + 1.0),
        y0: (y0 / 5.0).floor() * 5.0,
        y1: (y1 / 5.0).ceil() * 5.0,
    }
}

pub(super) fn to_px(ax: &Axes, ox: f64, oy: f64, x: f64, y: f64) -> (f64, f64) {
    let (l, r, t, b) = (50.0, 10.0, 25.0, 35.0);
    let px = ox + l + (x.log10() - ax.x0) / (ax.x1 - ax.x0) * (PANEL.0 - l - r);
    let py = oy + t + (ax.y1 - y) / (ax.y1 - ax.y0).max(1e-9) * (PANEL.1 - t - b);
    (px, py)
}

pub(super) fn plot_svg(rows: &[Row], meshes: &[String]) -> String {
    let cols = 2.min(meshes.len().max(1));
    let nrows = meshes.len().div_ceil(cols);
    let (w, h) = (PANEL.0 * cols as f64, PANEL.1 * nrows as f64);
    let mut o = format!("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n");
    for (k, mesh) in meshes.iter().enumerate() {
        let (ox, oy) = ((k % cols) as f64 * PANEL.0, (k / cols) as f64 * PANEL.1);
        let ax = axes(rows, mesh);
        let _ = writeln!(
            o,
            "<text x=\"{}\" y=\"{}\" font-size=\"13\" font-weight=\"bold\">{mesh}</text>",
            ox + 50.0,
            oy + 16.0
        );
        // Grid and ticks.
        let mut e = ax.x0;
        while e <= ax.x1 + 1e-9 {
            let (px, _) = to_px(&ax, ox, oy, 10f64.powf(e), ax.y0);
            let (_, top) = to_px(&ax, ox, oy, 1.0, ax.y1);
            let (_, bot) = to_px(&ax, ox, oy, 1.0, ax.y0);
            let _ = writeln!(o, "<line x1=\"{px:.1}\" y1=\"{top:.1}\" x2=\"{px:.1}\" y2=\"{bot:.1}\" stroke=\"#ddd\"/><text x=\"{px:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>", bot + 14.0, 10f64.powf(e));
            e += 1.0;
        }
        let mut y = ax.y0;
        while y <= ax.y1 + 1e-9 {
            let (left, py) = to_px(&ax, ox, oy, 10f64.powf(ax.x0), y);
            let (right, _) = to_px(&ax, ox, oy, 10f64.powf(ax.x1), y);
            let _ = writeln!(o, "<line x1=\"{left:.1}\" y1=\"{py:.1}\" x2=\"{right:.1}\" y2=\"{py:.1}\" stroke=\"#ddd\"/><text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{y}</text>", left - 4.0, py + 4.0);
            y += 5.0;
        }
        let _ = writeln!(
            o,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">KB (log)</text>",
            ox + PANEL.0 / 2.0,
            oy + PANEL.1 - 4.0
        );
        let _ = writeln!(o, "<text x=\"{}\" y=\"{}\" transform=\"rotate(-90 {} {})\" text-anchor=\"middle\">PSNR dB</text>", ox + 12.0, oy + PANEL.1 / 2.0, ox + 12.0, oy + PANEL.1 / 2.0);
        for (ci, (label, dashed, pts)) in curves(rows, mesh).iter().enumerate() {
            let color = COLORS[ci % COLORS.len()];
            let path: Vec<String> = pts
                .iter()
                .map(|&(x, y)| {
                    let (px, py) = to_px(&ax, ox, oy, x, y);
                    format!("{px:.1},{py:.1}")
                })
                .collect();
            let _ = writeln!(
                o,
                "<polyline fill=\"none\" stroke=\"{color}\" stroke-width=\"1.6\"{} points=\"{}\"/>",
                if *dashed {
                    " stroke-dasharray=\"4 3\""
                } else {
                    ""
                },
                path.join(" ")
            );
            let _ = writeln!(
                o,
                "<text x=\"{}\" y=\"{}\" fill=\"{color}\">{label}</text>",
                ox + 60.0,
                oy + 38.0 + 13.0 * ci as f64
            );
        }
    }
    o.push_str("</svg>\n");
    o
}

/// The same plot as a PNG: curves, grid and axes (labels are in the SVG and the report).
pub(super) fn plot_png(rows: &[Row], meshes: &[String]) -> gimcodec::render::Picture {
    let cols = 2.min(meshes.len().max(1));
    let nrows = meshes.len().div_ceil(cols);
    let (w, h) = (
        (PANEL.0 * cols as f64) as usize,
        (PANEL.1 * nrows as f64) as usize,
    );
    let mut pic = gimcodec::render::Picture {
        width: w,
        height: h,
        rgb: vec![255; w * h * 3],
    };
    let line = |pic: &mut gimcodec::render::Picture,
                (x0, y0): (f64, f64),
                (x1, y1): (f64, f64),
                c: [u8; 3],
                dashed: bool| {
        let steps = ((x1 - x0).abs().max((y1 - y0).abs()) * 2.0).ceil().max(1.0) as usize;
        for s in 0..=steps {
            if dashed && (s / 8) % 2 == 1 {
                continue;
            }
            let t = s as f64 / steps as f64;
            let (x, y) = (
                (x0 + t * (x1 - x0)).round() as i64,
                (y0 + t * (y1 - y0)).round() as i64,
            );
            for (dx, dy) in [(0, 0), (1, 0), (0, 1)] {
                let (px, py) = (x + dx, y + dy);
                if px >= 0 && py >= 0 && (px as usize) < pic.width && (py as usize) < pic.height {
                    let k = 3 * (py as usize * pic.width + px as usize);
                    pic.rgb[k..k + 3].copy_from_slice(&c);
                }
            }
        }
    };
    for (k, mesh) in meshes.iter().enumerate() {
        let (ox, oy) = ((k % cols) as f64 * PANEL.0, (k / cols) as f64 * PANEL.1);
        let ax = axes(rows, mesh);
        let grey = [215, 215, 215];
        let mut e = ax.x0;
        while e <= ax.x1 + 1e-9 {
            let a = to_px(&ax, ox, oy, 10f64.powf(e), ax.y0);
            let b = to_px(&ax, ox, oy, 10f64.powf(e), ax.y1);
            line(&mut pic, a, b, grey, false);
            e += 1.0;
        }
        let mut y = ax.y0;
        while y <= ax.y1 + 1e-9 {
            let a = to_px(&ax, ox, oy, 10f64.powf(ax.x0), y);
            let b = to_px(&ax, ox, oy, 10f64.powf(ax.x1), y);
            line(&mut pic, a, b, grey, false);
            y += 5.0;
        }
        for (ci, (_, dashed, pts)) in curves(rows, mesh).iter().enumerate() {
            for w2 in pts.windows(2) {
                let a = to_px(&ax, ox, oy, w2[0].0, w2[0].1);
                let b = to_px(&ax, ox, oy, w2[1].0, w2[1].1);
                line(&mut pic, a, b, RGB[ci % RGB.len()], *dashed);
            }
        }
    }
    pic
}
