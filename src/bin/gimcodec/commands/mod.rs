//! One module per subcommand, each a few dozen lines over library calls, and what several of them share: reading
//! what `encode` codes, converting a mesh with a progress bar, writing meshes.

pub mod convert;
pub mod decode;
pub mod demo;
pub mod encode;
pub mod generate;
pub mod info;
pub mod psnr;

use crate::cli::MeshArgs;
use crate::output::{extension, read_input, write_atomic_with};
use anyhow::{Context, Result};
use gimcodec::convert::{convert_mesh_coloured, ColourSource, Colours, ConvertedMesh, Texture};
use gimcodec::image::GeometryImage;
use gimcodec::{export, ChartInput, DecodeOptions, EncodeInput, Mesh, SampleGrid, Sideband};
use std::path::Path;

/// A geometry image and what travels with it, read from .gim or .exr or converted from a mesh.
pub struct Source {
    pub image: GeometryImage,
    pub sideband: Option<Sideband>,
    pub normal_map: Option<SampleGrid>,
    pub colour_map: Option<SampleGrid>,
    pub metadata: Vec<(String, String)>,
    /// The original mesh's vertex count, when known (for `--bpv`).
    pub vertices: Option<usize>,
    /// Charts 1 … C − 1 of a mesh of several parts (same frame as `image`), with their sidebands.
    pub extra_charts: Vec<(GeometryImage, Option<Sideband>)>,
}

impl Source {
    /// The metadata a file of this source carries: its own with the generator recorded when `meta` is set,
    /// none otherwise (at a few hundred bytes metadata would be half the file).
    pub fn metadata(&self, meta: bool) -> Vec<(String, String)> {
        if !meta {
            return Vec::new();
        }
        let mut m = self.metadata.clone();
        m.retain(|(k, _)| k != "generator");
        m.push((
            "generator".into(),
            format!("gimcodec {}", env!("CARGO_PKG_VERSION")),
        ));
        m
    }

    /// The further charts as `EncodeInput::extra_charts` takes them.
    pub fn chart_inputs(&self) -> Vec<ChartInput<'_>> {
        self.extra_charts
            .iter()
            .map(|(image, sideband)| ChartInput {
                image,
                sideband: sideband.as_ref(),
            })
            .collect()
    }

    /// What to encode, with `metadata` and the further charts of `chart_inputs`. A file of several charts
    /// carries no attribute images (`spec/gim.md` §2.1).
    pub fn input<'a>(
        &'a self,
        metadata: &'a [(String, String)],
        charts: &'a [ChartInput<'a>],
    ) -> EncodeInput<'a> {
        let single = charts.is_empty();
        EncodeInput {
            image: &self.image,
            sideband: self.sideband.as_ref(),
            normal_map: self.normal_map.as_ref().filter(|_| single),
            colour_map: self.colour_map.as_ref().filter(|_| single),
            metadata,
            extra_charts: charts,
        }
    }

    fn from_conversion(c: ConvertedMesh) -> Source {
        let metadata = c.metadata();
        let vertices = Some(c.totals().1);
        let extra_charts = c
            .extra_parts
            .into_iter()
            .map(|p| (p.conversion.image, Some(p.conversion.sideband)))
            .collect();
        let c = c.conversion;
        Source {
            image: c.image,
            sideband: Some(c.sideband),
            normal_map: Some(c.normal_map),
            colour_map: c.colour_map,
            metadata,
            vertices,
            extra_charts,
        }
    }
}

/// Whether a path names a mesh file rather than a geometry image.
pub fn is_mesh(path: &Path) -> bool {
    gimcodec::mesh::MeshFormat::from_path(path).is_some()
}

/// Reads what `encode` codes: a .gim (its normal map decoded only when `normal_map` says it will be coded), an
/// .exr, or a mesh converted at `n`.
pub fn read_source(path: &Path, mesh: &MeshArgs, n: usize, normal_map: bool) -> Result<Source> {
    if is_mesh(path) {
        return Ok(Source::from_conversion(convert_mesh(path, mesh, n)?));
    }
    let ext = extension(path, &["gim", "exr", "obj", "ply", "off", "stl"])?;
    let bytes = read_input(path)?;
    if ext == "exr" {
        let (image, sideband) =
            export::read_exr(&bytes).with_context(|| format!("reading {}", path.display()))?;
        return Ok(Source {
            image,
            sideband,
            normal_map: None,
            colour_map: None,
            metadata: Vec::new(),
            vertices: None,
            extra_charts: Vec::new(),
        });
    }
    let opts = DecodeOptions::default().with_normal_map(normal_map);
    let d =
        gimcodec::decode(&bytes, &opts).with_context(|| format!("decoding {}", path.display()))?;
    if d.truncated {
        eprintln!(
            "gimcodec: warning: {} is cut short; re-encoding what it holds",
            path.display()
        );
    }
    let vertices = d.meta("source.vertices").and_then(|v| v.parse().ok());
    Ok(Source {
        image: d.image,
        sideband: d.sideband,
        normal_map: d.normal_map,
        colour_map: d.colour_map,
        metadata: d.metadata,
        vertices,
        extra_charts: d
            .extra_charts
            .into_iter()
            .map(|c| (c.image, c.sideband))
            .collect(),
    })
}

/// The mesh's colour for the converter: a PLY's vertex colours, or its texture coordinates (OBJ `vt`) with
/// `--texture` or the texture its material names, unless `--no-colour`. A material texture that cannot be read is left out with a warning; a
/// `--texture` that cannot be used is an error.
fn colour_source(path: &Path, raw: &Mesh, o: &MeshArgs) -> Result<Option<ColourSource>> {
    if o.no_colour {
        return Ok(None);
    }
    let format = gimcodec::mesh::MeshFormat::from_path(path);
    type ReadColours = fn(&[u8]) -> Result<Option<Vec<[u8; 3]>>, gimcodec::mesh::MeshError>;
    let vertex_colours: Option<ReadColours> = match format {
        Some(gimcodec::mesh::MeshFormat::Ply) => Some(gimcodec::mesh::read_ply_colours),
        Some(gimcodec::mesh::MeshFormat::Off) => Some(gimcodec::mesh::read_off_colours),
        _ => None,
    };
    if let Some(read_colours) = vertex_colours.filter(|_| o.texture.is_none()) {
        let bytes = read_input(path)?;
        let colours =
            read_colours(&bytes).with_context(|| format!("reading {}", path.display()))?;
        // The colours belong to the vertices as read; `load` read the same vertices in the same order.
        return Ok(colours
            .filter(|c| c.len() == raw.positions.len())
            .map(|c| ColourSource {
                mesh: raw.clone(),
                colours: Colours::Vertex(c),
            }));
    }
    if format == Some(gimcodec::mesh::MeshFormat::Gltf) && o.texture.is_none() {
        let Some(c) = gimcodec::mesh::gltf_colour(path)
            .with_context(|| format!("reading {}", path.display()))?
        else {
            // No texture: vertex colours, if every primitive has them.
            let colours = gimcodec::mesh::gltf_vertex_colours(path)
                .with_context(|| format!("reading {}", path.display()))?;
            return Ok(colours.map(|c| ColourSource {
                mesh: raw.clone(),
                colours: Colours::Vertex(c),
            }));
        };
        let texture = match decode_texture(
            &c.image,
            &format!("the base colour image of {}", path.display()),
        ) {
            Ok(t) => t,
            Err(e) => {
                eprintln!("gimcodec: warning: {e:#}; converting without colour");
                return Ok(None);
            }
        };
        return Ok(Some(ColourSource {
            mesh: raw.clone(),
            colours: Colours::Texture {
                uvs: c.uvs,
                uv_triangles: raw.triangles.clone(),
                texture,
            },
        }));
    }
    let is_obj = format == Some(gimcodec::mesh::MeshFormat::Obj);
    let texcoords = if is_obj {
        gimcodec::mesh::obj_texcoords(path)
            .with_context(|| format!("reading {}", path.display()))?
    } else {
        None
    };
    // With no texture to look up, an OBJ's vertex colours, if every vertex has one.
    let obj_vertex_colours = || -> Result<Option<ColourSource>> {
        let colours = gimcodec::mesh::read_obj_colours(&read_input(path)?)
            .with_context(|| format!("reading {}", path.display()))?;
        Ok(colours
            .filter(|c| c.len() == raw.positions.len())
            .map(|c| ColourSource {
                mesh: raw.clone(),
                colours: Colours::Vertex(c),
            }))
    };
    let Some(tc) = texcoords else {
        if let Some(t) = &o.texture {
            anyhow::bail!(
                "--texture {}: {} has no texture coordinates (OBJ vt on every face) to look it up with",
                t.display(),
                path.display()
            );
        }
        return if is_obj {
            obj_vertex_colours()
        } else {
            Ok(None)
        };
    };
    let texture_path = match (&o.texture, &tc.texture) {
        (Some(t), _) => t.clone(),
        (None, Some(name)) => {
            let relative = Path::new(name);
            if relative.is_absolute()
                || relative
                    .components()
                    .any(|c| matches!(c, std::path::Component::ParentDir))
            {
                eprintln!(
                    "gimcodec: warning: {}: its material's texture {name} is outside its folder; converting without colour",
                    path.display()
                );
                return Ok(None);
            }
            path.parent().unwrap_or(Path::new(".")).join(relative)
        }
        (None, None) => return obj_vertex_colours(),
    };
    let texture = match load_texture(&texture_path) {
        Ok(t) => t,
        Err(e) if o.texture.is_none() => {
            eprintln!(
                "gimcodec: warning: {}: {e:#}; converting without colour",
                path.display()
            );
            return Ok(None);
        }
        Err(e) => return Err(e),
    };
    Ok(Some(ColourSource {
        mesh: raw.clone(),
        colours: Colours::Texture {
            uvs: tc.uvs,
            uv_triangles: tc.uv_triangles,
            texture,
        },
    }))
}

/// A PNG or JPEG texture as RGB8 (alpha dropped, 16-bit channels rounded to 8).
pub fn load_texture(path: &Path) -> Result<Texture> {
    let bytes =
        std::fs::read(path).with_context(|| format!("reading texture {}", path.display()))?;
    decode_texture(&bytes, &format!("texture {}", path.display()))
}

/// `load_texture` of encoded bytes; `what` names them in errors.
fn decode_texture(bytes: &[u8], what: &str) -> Result<Texture> {
    let img = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .with_context(|| format!("reading {what}"))?;
    let mut limits = image::Limits::default();
    // 16384² RGBA at 8 bits: a gigabyte; larger is refused before decoding.
    limits.max_image_width = Some(16384);
    limits.max_image_height = Some(16384);
    limits.max_alloc = Some(1 << 30);
    let mut img = img;
    img.limits(limits);
    let rgb = img
        .decode()
        .with_context(|| format!("decoding {what}"))?
        .to_rgb8();
    let (width, height) = (rgb.width() as usize, rgb.height() as usize);
    Ok(Texture {
        width,
        height,
        texels: rgb.pixels().map(|p| p.0).collect(),
    })
}

/// A progress bar on stderr (hidden when stderr is not a terminal).
pub fn stage_bar() -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(100);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg:>12} {bar:40} {percent}%")
            .expect("valid progress template"),
    );
    bar
}

/// Converts a mesh file at `n` with a progress bar and prints what the conversion did and cost.
pub fn convert_mesh(path: &Path, o: &MeshArgs, n: usize) -> Result<ConvertedMesh> {
    let start = std::time::Instant::now();
    let raw = gimcodec::mesh::load(path).with_context(|| format!("reading {}", path.display()))?;
    let colour = colour_source(path, &raw, o)?;
    let name = path
        .file_name()
        .map(|f| f.to_string_lossy().to_string())
        .unwrap_or_default();
    let bar = stage_bar();
    let mut c = convert_mesh_coloured(
        &name,
        &raw,
        colour.as_ref(),
        &o.convert_options(n),
        &mut |stage, f| {
            bar.set_message(stage.to_string());
            bar.set_position((f * 100.0) as u64);
        },
    )
    .with_context(|| format!("converting {}", path.display()))?;
    c.seconds = start.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let (v, r) = (&c.original, &c.cleaning);
    if c.repair.changed() {
        eprintln!("{}: repaired: {}", path.display(), c.repair.summary());
    }
    if !c.extra_parts.is_empty() {
        print_parts(path, &c, colour.is_some());
        return Ok(c);
    }
    eprintln!(
        "{}: {} faces{}, genus {}, {} boundary loops, {}{} cut-paths ({}), {}, remesh PSNR {:.2} dB, {:.2} s{}",
        path.display(),
        v.faces,
        match c.conversion.subdivisions {
            0 => String::new(),
            k => format!(
                " (coarse: parametrized after {k} midpoint subdivision{}, {} faces)",
                if k == 1 { "" } else { "s" },
                v.faces << (2 * k)
            ),
        },
        v.genus,
        v.boundary_loops,
        if c.conversion.octahedral {
            "spherical (octahedral cut), "
        } else {
            ""
        },
        c.conversion.cut_paths,
        c.conversion.sideband.label_string(),
        conversion_quality(&c),
        c.remesh_psnr,
        c.seconds,
        if r.welded + r.degenerate + r.duplicate + r.unreferenced > 0 {
            format!(
                " (cleaning: {} welded, {} degenerate, {} duplicate faces, {} unreferenced vertices dropped)",
                r.welded, r.degenerate, r.duplicate, r.unreferenced
            )
        } else {
            String::new()
        }
    );
    Ok(c)
}

/// What the conversion of a mesh of several parts did: a line per chart (the first dozen), then the totals.
fn print_parts(path: &Path, c: &ConvertedMesh, had_colour: bool) {
    const SHOWN: usize = 12;
    let parts: Vec<(
        &gimcodec::mesh::Validated,
        &gimcodec::convert::Conversion,
        usize,
    )> = std::iter::once((&c.original, &c.conversion, c.folded_quads))
        .chain(
            c.extra_parts
                .iter()
                .map(|p| (&p.original, &p.conversion, p.folded_quads)),
        )
        .collect();
    for (k, (v, conv, folds)) in parts.iter().enumerate().take(SHOWN) {
        let n = conv.image.n();
        eprintln!(
            "  chart {k}: {n}×{n}, {} faces, genus {}, {} boundary loops, {}{} cut-paths ({}), L2 stretch {:.3}, L∞ {:.1}, {} flipped triangles, {} folded quads ({:.2} %)",
            v.faces,
            v.genus,
            v.boundary_loops,
            if conv.octahedral { "spherical, " } else { "" },
            conv.cut_paths,
            conv.sideband.label_string(),
            conv.stretch.l2,
            conv.stretch.linf,
            conv.stretch.flipped,
            folds,
            100.0 * *folds as f64 / ((n - 1) * (n - 1)) as f64
        );
    }
    if parts.len() > SHOWN {
        eprintln!(
            "  … {} more charts, {} faces",
            parts.len() - SHOWN,
            parts[SHOWN..].iter().map(|p| p.0.faces).sum::<usize>()
        );
    }
    let (faces, _) = c.totals();
    let samples: usize = parts.iter().map(|p| p.1.image.n().pow(2)).sum();
    eprintln!(
        "{}: {faces} faces in {} parts, one chart each ({samples} samples in all), remesh PSNR {:.2} dB, {:.2} s",
        path.display(),
        parts.len(),
        c.remesh_psnr,
        c.seconds
    );
    if had_colour {
        eprintln!(
            "gimcodec: note: files of several charts carry no base colour in this version; the colour was left out"
        );
    }
}

/// Stretch, flipped parameter triangles and folded quads of a conversion, as `convert` and `check` print them.
pub fn conversion_quality(c: &ConvertedMesh) -> String {
    let n = c.conversion.image.n();
    let s = &c.conversion.stretch;
    format!(
        "stretch efficiency {:.3} (L2 {:.3}, L∞ {:.1}, {} flipped triangles), {} folded quads ({:.2} %)",
        s.efficiency,
        s.l2,
        s.linf,
        s.flipped,
        c.folded_quads,
        100.0 * c.folded_quads as f64 / ((n - 1) * (n - 1)) as f64
    )
}

/// The cleaned mesh of a mesh file.
pub fn load_mesh(path: &Path) -> Result<Mesh> {
    let raw = gimcodec::mesh::load(path).with_context(|| format!("reading {}", path.display()))?;
    Ok(gimcodec::mesh::clean(&raw).0)
}

/// A mesh from a mesh file, or the fused reconstruction of a .gim (with its metadata).
pub fn load_any_mesh(path: &Path) -> Result<(Mesh, Vec<(String, String)>)> {
    if is_mesh(path) {
        return Ok((load_mesh(path)?, Vec::new()));
    }
    extension(path, &["gim", "obj", "ply", "off", "stl"])?;
    let d = gimcodec::decode(&read_input(path)?, &DecodeOptions::default())
        .with_context(|| format!("decoding {}", path.display()))?;
    let mesh = d.mesh(true, 0)?;
    Ok((mesh, d.metadata))
}

/// Writes a mesh as .obj or .ply (by `ext`) to `path`, streamed and atomic.
pub fn write_mesh(path: &Path, mesh: &Mesh, ext: &str) -> Result<()> {
    write_atomic_with(path, |w| match ext {
        "obj" => export::write_obj(mesh, w),
        _ => export::write_ply(mesh, w),
    })
}

/// A PSNR as the CLI prints it.
pub fn fmt_db(v: f64) -> String {
    if v.is_infinite() {
        "∞ (exact)".into()
    } else {
        format!("{v:.2} dB")
    }
}
