//! The plots of `gimcodec rd`, drawn with plotters: per mesh one panel of file size against mesh PSNR, with
//! gimcodec's first configuration, its prefix curve and the anchors (`rd.svg`, `rd.png`), and the other
//! configurations in a figure of their own (`rd-ablation.svg`, `rd-ablation.png`). Titles, axis labels, units and a
//! legend outside the data are in both; the PNG's text comes from an embedded DejaVu Sans.

use super::report::first_config;
use super::sweep::{config_name, Row};
use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

/// Curves per mesh: (config name, dashed, points sorted by bytes).
/// A plotted curve: its label, whether it is dashed, and its (KB, dB) points.
pub(super) type Curve = (String, bool, Vec<(f64, f64)>);

pub(super) fn curves(rows: &[Row], mesh: &str) -> Vec<Curve> {
    let mut names: Vec<(String, &'static str)> = Vec::new();
    for r in rows
        .iter()
        .filter(|r| r.mesh == mesh && r.mode != "lossless" && r.mode != "anchor")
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

/// Which figure.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum Figure {
    /// gimcodec's first configuration, its prefix curve, OpenJPEG and Draco.
    Anchors,
    /// Every configuration's dedicated encodes.
    Ablation,
}

const PANEL: (u32, u32) = (460, 330);
const COLUMNS: usize = 3;
const TITLE_HEIGHT: u32 = 44;
const LEGEND_ROW: u32 = 26;

/// Distinct colours (the Tableau 10 palette), in the order curves get them.
const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

#[derive(Clone, Copy)]
enum Marker {
    Circle,
    Square,
    Triangle,
    None,
}

/// One curve of a panel: (KB, dB) points sorted by size.
struct Series {
    label: String,
    color: RGBColor,
    dashed: bool,
    marker: Marker,
    points: Vec<(f64, f64)>,
}

/// Points of the rows that `keep` selects, as (KB, dB) sorted by size.
fn points(rows: &[Row], keep: impl Fn(&Row) -> bool) -> Vec<(f64, f64)> {
    let mut pts: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| keep(r) && r.psnr.is_finite() && r.bytes > 0)
        .map(|r| (r.bytes as f64 / 1000.0, r.psnr))
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    pts
}

/// The curves of one mesh's panel in `figure`; the same labels and styles for every mesh, so one legend serves all.
fn series(rows: &[Row], mesh: &str, figure: Figure) -> Vec<Series> {
    let Some((size, param, coder)) = first_config(rows, mesh) else {
        return Vec::new();
    };
    let first = |r: &Row| r.size == size && r.param == param;
    match figure {
        Figure::Anchors => vec![
            Series {
                label: format!("gimcodec {size}² {param} {coder}"),
                color: PALETTE[0],
                dashed: false,
                marker: Marker::Circle,
                points: points(rows, |r| {
                    r.mesh == mesh && r.mode == "dedicated" && first(r) && r.coder == coder
                }),
            },
            Series {
                label: "gimcodec, prefixes of one stream".into(),
                color: PALETTE[4],
                dashed: true,
                marker: Marker::None,
                points: points(rows, |r| {
                    r.mesh == mesh && r.mode == "prefix" && first(r) && r.coder == coder
                }),
            },
            Series {
                label: format!("OpenJPEG, same {size}² image"),
                color: PALETTE[1],
                dashed: false,
                marker: Marker::Square,
                points: points(rows, |r| {
                    r.mesh == mesh && r.coder == "openjpeg" && first(r)
                }),
            },
            Series {
                label: "Draco, qp 6–14".into(),
                color: PALETTE[2],
                dashed: false,
                marker: Marker::Triangle,
                points: points(rows, |r| r.mesh == mesh && r.coder == "draco"),
            },
        ],
        Figure::Ablation => {
            let mut configs: Vec<(usize, String, String)> = Vec::new();
            for r in rows.iter().filter(|r| r.mode == "dedicated") {
                let c = (r.size, r.param.clone(), r.coder.clone());
                if !configs.contains(&c) {
                    configs.push(c);
                }
            }
            configs
                .iter()
                .enumerate()
                .map(|(k, (size, param, coder))| Series {
                    label: config_name(*size, param, coder),
                    color: PALETTE[k % PALETTE.len()],
                    dashed: coder != "context",
                    marker: if param == "stretch" {
                        Marker::Circle
                    } else {
                        Marker::Square
                    },
                    points: points(rows, |r| {
                        r.mesh == mesh
                            && r.mode == "dedicated"
                            && r.size == *size
                            && &r.param == param
                            && &r.coder == coder
                    }),
                })
                .collect()
        }
    }
}

/// DejaVu Sans for the PNG's text (plotters draws it with ab_glyph; the SVG names the family).
fn register_font() -> Result<()> {
    static FONT: &[u8] = include_bytes!("fonts/DejaVuSans.ttf");
    static ONCE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *ONCE.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(anyhow!("the embedded plot font does not load"))
    }
}

fn figure_size(meshes: usize, legend_rows: u32) -> (u32, u32) {
    let cols = COLUMNS.min(meshes.max(1));
    let rows = meshes.max(1).div_ceil(cols) as u32;
    (
        PANEL.0 * cols as u32,
        TITLE_HEIGHT + PANEL.1 * rows + LEGEND_ROW * legend_rows + 16,
    )
}

fn legend_rows(entries: usize, width: u32) -> u32 {
    let per_row = (width / 300).max(1) as usize;
    entries.div_ceil(per_row).max(1) as u32
}

/// The whole figure onto `root`.
fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    rows: &[Row],
    meshes: &[String],
    figure: Figure,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing the plot: {e:?}");
    root.fill(&WHITE).map_err(err)?;
    let (w, _) = root.dim_in_pixel();
    let title = match figure {
        Figure::Anchors => "Mesh PSNR against file size: gimcodec, OpenJPEG and Draco",
        Figure::Ablation => "Mesh PSNR against file size: gimcodec's configurations",
    };
    let (top, rest) = root.split_vertically(TITLE_HEIGHT);
    top.draw(&Text::new(
        title,
        (14, 12),
        ("sans-serif", 20).into_font().color(&BLACK),
    ))
    .map_err(err)?;
    let legend: Vec<Series> = meshes
        .iter()
        .map(|m| series(rows, m, figure))
        .find(|s| !s.is_empty())
        .unwrap_or_default();
    let legend_height = LEGEND_ROW * legend_rows(legend.len(), w) + 16;
    let (_, rh) = rest.dim_in_pixel();
    let (panels, legend_area) = rest.split_vertically(rh - legend_height);
    let cols = COLUMNS.min(meshes.len().max(1));
    let nrows = meshes.len().max(1).div_ceil(cols);
    let areas = panels.split_evenly((nrows, cols));
    for (mesh, area) in meshes.iter().zip(areas.iter()) {
        let curves = series(rows, mesh, figure);
        let all: Vec<(f64, f64)> = curves
            .iter()
            .flat_map(|c| c.points.iter().copied())
            .collect();
        if all.is_empty() {
            continue;
        }
        let (x0, x1) = all
            .iter()
            .fold((f64::INFINITY, 0f64), |(a, b), p| (a.min(p.0), b.max(p.0)));
        let (y0, y1) = all
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.1), b.max(p.1))
            });
        let (x0, x1) = (x0 / 1.3, x1 * 1.3);
        let (y0, y1) = ((y0 / 5.0).floor() * 5.0, (y1 / 5.0).ceil() * 5.0 + 1.0);
        let mut chart = ChartBuilder::on(area)
            .caption(mesh, ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(38)
            .y_label_area_size(46)
            .build_cartesian_2d((x0..x1).log_scale(), y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("file size (KB, log scale)")
            .y_desc("mesh PSNR (dB)")
            .x_label_formatter(&|v| {
                if *v >= 10.0 {
                    format!("{v:.0}")
                } else {
                    format!("{v:.1}")
                }
            })
            .y_label_formatter(&|v| format!("{v:.0}"))
            .x_labels(6)
            .x_max_light_lines(1)
            .y_max_light_lines(1)
            .light_line_style(RGBColor(240, 240, 240))
            .label_style(("sans-serif", 12))
            .axis_desc_style(("sans-serif", 13))
            .draw()
            .map_err(err)?;
        for c in &curves {
            if c.points.is_empty() {
                continue;
            }
            let style = c.color.stroke_width(2);
            if c.dashed {
                chart
                    .draw_series(DashedLineSeries::new(c.points.iter().copied(), 7, 5, style))
                    .map_err(err)?;
            } else {
                chart
                    .draw_series(LineSeries::new(c.points.iter().copied(), style))
                    .map_err(err)?;
            }
            let filled = c.color.filled();
            match c.marker {
                Marker::Circle => chart
                    .draw_series(c.points.iter().map(|&p| Circle::new(p, 3, filled)))
                    .map(|_| ()),
                Marker::Square => {
                    chart
                        .draw_series(c.points.iter().map(|&p| {
                            EmptyElement::at(p) + Rectangle::new([(-3, -3), (3, 3)], filled)
                        }))
                        .map(|_| ())
                }
                Marker::Triangle => chart
                    .draw_series(c.points.iter().map(|&p| TriangleMarker::new(p, 5, filled)))
                    .map(|_| ()),
                Marker::None => Ok(()),
            }
            .map_err(err)?;
        }
    }
    // The legend, outside every panel's data.
    let per_row = (w / 300).max(1) as usize;
    for (k, c) in legend.iter().enumerate() {
        let (x, y) = (
            16 + (k % per_row) as i32 * 300,
            8 + (k / per_row) as i32 * LEGEND_ROW as i32 + LEGEND_ROW as i32 / 2,
        );
        let style = c.color.stroke_width(2);
        if c.dashed {
            for s in 0..3 {
                legend_area
                    .draw(&PathElement::new(
                        vec![(x + s * 11, y), (x + s * 11 + 7, y)],
                        style,
                    ))
                    .map_err(err)?;
            }
        } else {
            legend_area
                .draw(&PathElement::new(vec![(x, y), (x + 30, y)], style))
                .map_err(err)?;
        }
        let label = match figure {
            // The first configuration is each mesh's own; name it without the size.
            Figure::Anchors => c.label.clone(),
            Figure::Ablation => format!(
                "{} ({})",
                c.label,
                if c.dashed { "dashed" } else { "solid" }
            ),
        };
        legend_area
            .draw(&Text::new(
                label,
                (x + 38, y - 8),
                ("sans-serif", 13).into_font().color(&BLACK),
            ))
            .map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// The figure as SVG.
pub(super) fn plot_svg(rows: &[Row], meshes: &[String], figure: Figure) -> Result<String> {
    register_font()?;
    let legend = series_count(rows, meshes, figure);
    let (w, h) = figure_size(
        meshes.len(),
        legend_rows(legend, figure_size(meshes.len(), 1).0),
    );
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (w, h)).into_drawing_area();
        draw(&root, rows, meshes, figure)?;
    }
    Ok(out)
}

/// The figure as PNG bytes.
pub(super) fn plot_png(rows: &[Row], meshes: &[String], figure: Figure) -> Result<Vec<u8>> {
    register_font()?;
    let legend = series_count(rows, meshes, figure);
    let (w, h) = figure_size(
        meshes.len(),
        legend_rows(legend, figure_size(meshes.len(), 1).0),
    );
    let mut rgb = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        draw(&root, rows, meshes, figure)?;
    }
    Ok(gimcodec::export::picture_png(&gimcodec::render::Picture {
        width: w as usize,
        height: h as usize,
        rgb,
    })?)
}

fn series_count(rows: &[Row], meshes: &[String], figure: Figure) -> usize {
    meshes
        .iter()
        .map(|m| series(rows, m, figure).len())
        .max()
        .unwrap_or(1)
}
