//! Mesh file readers. Faces are indexed by position only (texture seams in an OBJ must not become boundaries);
//! polygons are split into fans. Every count in a header is checked against the bytes that follow before anything
//! is allocated.

use super::{Mesh, MeshError};
use std::path::Path;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshFormat {
    Obj,
    Ply,
    Off,
    Stl,
    /// glTF 2.0: `.gltf` (JSON) or `.glb` (binary), told apart by their first bytes.
    Gltf,
}

impl MeshFormat {
    pub fn from_path(path: &Path) -> Option<MeshFormat> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "obj" => Some(MeshFormat::Obj),
            "ply" => Some(MeshFormat::Ply),
            "off" => Some(MeshFormat::Off),
            "stl" => Some(MeshFormat::Stl),
            "gltf" | "glb" => Some(MeshFormat::Gltf),
            _ => None,
        }
    }
}

/// Reads a mesh file, choosing the reader by extension.
pub fn load(path: &Path) -> crate::Result<Mesh> {
    let format = MeshFormat::from_path(path).ok_or_else(|| {
        crate::Error::Parameter(format!(
            "{}: not a mesh file (use .obj, .ply, .off, .stl, .gltf or .glb)",
            path.display()
        ))
    })?;
    let bytes = std::fs::read(path)?;
    if format == MeshFormat::Gltf {
        let dir = path.parent().unwrap_or(Path::new("."));
        return Ok(super::gltf::read_gltf(&bytes, &mut |uri| {
            read_beside(dir, uri)
        })?);
    }
    Ok(read_mesh(&bytes, format)?)
}

/// An external glTF buffer: a relative URI naming a file in the .gltf's folder or below it (never an absolute path
/// or one that climbs out with "..", so a stranger's file cannot make the converter read elsewhere).
fn read_beside(dir: &Path, uri: &str) -> Result<Vec<u8>, MeshError> {
    let mut decoded = Vec::with_capacity(uri.len());
    let b = uri.as_bytes();
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = b
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok());
            match hex {
                Some(v) => decoded.push(v),
                None => return Err(parse_err("glTF", uri, "bad percent-encoding")),
            }
            i += 3;
        } else {
            decoded.push(b[i]);
            i += 1;
        }
    }
    let rel = String::from_utf8(decoded).map_err(|_| parse_err("glTF", uri, "not UTF-8"))?;
    let p = Path::new(&rel);
    if rel.contains(':')
        || p.is_absolute()
        || p.components().any(|c| {
            !matches!(
                c,
                std::path::Component::Normal(_) | std::path::Component::CurDir
            )
        })
    {
        return Err(parse_err(
            "glTF",
            uri,
            "external buffers must be relative paths inside the .gltf's folder",
        ));
    }
    std::fs::read(dir.join(p))
        .map_err(|e| parse_err("glTF", uri, format!("cannot read the buffer: {e}")))
}

pub fn read_mesh(bytes: &[u8], format: MeshFormat) -> Result<Mesh, MeshError> {
    match format {
        MeshFormat::Obj => read_obj(bytes),
        MeshFormat::Ply => read_ply(bytes),
        MeshFormat::Off => read_off(bytes),
        MeshFormat::Stl => read_stl(bytes),
        MeshFormat::Gltf => super::gltf::read_gltf(bytes, &mut |uri| {
            Err(parse_err(
                "glTF",
                uri,
                "an external buffer: load the .gltf from its file so its folder is known",
            ))
        }),
    }
}

fn parse_err(format: &'static str, at: impl Into<String>, msg: impl Into<String>) -> MeshError {
    MeshError::Parse {
        format,
        at: Some(at.into()),
        msg: msg.into(),
    }
}

/// Appends a polygon as a fan of triangles, checking its indices.
fn push_polygon(
    out: &mut Vec<[u32; 3]>,
    poly: &[u32],
    nverts: usize,
    format: &'static str,
    at: &dyn Fn() -> String,
) -> Result<(), MeshError> {
    if poly.len() < 3 {
        return Err(parse_err(
            format,
            at(),
            format!("a face with {} vertices", poly.len()),
        ));
    }
    if let Some(&bad) = poly.iter().find(|&&v| v as usize >= nverts) {
        return Err(parse_err(
            format,
            at(),
            format!("vertex index {bad} but the file has {nverts} vertices"),
        ));
    }
    for k in 1..poly.len() - 1 {
        out.push([poly[0], poly[k], poly[k + 1]]);
    }
    Ok(())
}

fn read_obj(bytes: &[u8]) -> Result<Mesh, MeshError> {
    read_obj_coloured(bytes).map(|(mesh, _)| mesh)
}

/// The vertex colours of an OBJ file (`v x y z r g b`, 0–1), one per vertex of the mesh [`read_mesh`] reads from
/// it, when every vertex has one.
pub fn read_obj_colours(bytes: &[u8]) -> Result<Option<Vec<[u8; 3]>>, MeshError> {
    read_obj_coloured(bytes).map(|(_, colours)| colours)
}

fn read_obj_coloured(bytes: &[u8]) -> Result<ColouredMesh, MeshError> {
    let opts = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ..Default::default()
    };
    let mut reader = std::io::BufReader::new(bytes);
    let (models, _) =
        tobj::load_obj_buf(&mut reader, &opts, |_| Err(tobj::LoadError::OpenFileFailed)).map_err(
            |e| MeshError::Parse {
                // tobj does not say where.
                format: "OBJ",
                at: None,
                msg: e.to_string(),
            },
        )?;
    let mut mesh = Mesh::default();
    let mut colours = Some(Vec::new());
    for m in models {
        let base = mesh.positions.len() as u32;
        let nverts = m.mesh.positions.len() / 3;
        if m.mesh.vertex_color.len() == 3 * nverts && nverts > 0 {
            if let Some(cs) = colours.as_mut() {
                cs.extend(m.mesh.vertex_color.chunks_exact(3).map(|c| {
                    [c[0], c[1], c[2]]
                        .map(|x| (f64::from(x) * 255.0).round().clamp(0.0, 255.0) as u8)
                }));
            }
        } else {
            colours = None;
        }
        mesh.positions.extend(
            m.mesh
                .positions
                .chunks_exact(3)
                .map(|p| [p[0], p[1], p[2]].map(f64::from)),
        );
        for (k, t) in m.mesh.indices.chunks_exact(3).enumerate() {
            push_polygon(&mut mesh.triangles, t, nverts, "OBJ", &|| {
                format!("face {k} of object {:?}", m.name)
            })?;
            let last = mesh.triangles.len() - 1;
            mesh.triangles[last] = mesh.triangles[last].map(|v| v + base);
        }
    }
    let colours = colours.filter(|c| !c.is_empty());
    Ok((mesh, colours))
}

/// The base colour of a glTF/GLB file (see [`GltfColour`](super::GltfColour)): texture coordinates per vertex of the mesh [`load`]
/// reads from it, and the encoded image, from the file, a data URI or a file in its folder.
pub fn gltf_colour(path: &Path) -> crate::Result<Option<super::gltf::GltfColour>> {
    let bytes = std::fs::read(path)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    Ok(super::gltf::read_gltf_coloured(&bytes, &mut |uri| read_beside(dir, uri))?.1)
}

/// The vertex colours (`COLOR_0`, as sRGB) of a glTF/GLB file, one per vertex of the mesh [`load`] reads from it,
/// when every triangle primitive has them.
pub fn gltf_vertex_colours(path: &Path) -> crate::Result<Option<Vec<[u8; 3]>>> {
    let bytes = std::fs::read(path)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    Ok(super::gltf::vertex_colours(&bytes, &mut |uri| {
        read_beside(dir, uri)
    })?)
}

/// An OBJ's texture coordinates, corner by corner, parallel to the triangles [`load`] reads from it.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjTexcoords {
    pub uvs: Vec<[f64; 2]>,
    /// `uv_triangles[t]`: the `uvs` of triangle t's corners.
    pub uv_triangles: Vec<[u32; 3]>,
    /// The first `map_Kd` of the materials the OBJ's `mtllib` names (a path relative to the OBJ's folder), if any.
    pub texture: Option<String>,
}

/// The texture coordinates of an OBJ file, when every face has them (`None` when some face has none). The `.mtl`
/// files it names are read from its folder (relative names only, as for glTF buffers) for a `map_Kd`.
pub fn obj_texcoords(path: &Path) -> crate::Result<Option<ObjTexcoords>> {
    let bytes = std::fs::read(path)?;
    let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    Ok(read_obj_texcoords(&bytes, &|name| {
        read_beside(&dir, name).ok()
    })?)
}

/// `obj_texcoords` of OBJ bytes; `mtl` gives the bytes of a material library by the name `mtllib` uses (`None`:
/// not available, and the texture stays unnamed).
pub fn read_obj_texcoords(
    bytes: &[u8],
    mtl: &dyn Fn(&str) -> Option<Vec<u8>>,
) -> Result<Option<ObjTexcoords>, MeshError> {
    // Most OBJ files have no texture coordinates: spare them a second parse.
    if !bytes.windows(3).any(|w| w == b"vt " || w == b"vt\t") {
        return Ok(None);
    }
    let opts = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ..Default::default()
    };
    let mut reader = std::io::BufReader::new(bytes);
    let (models, materials) = tobj::load_obj_buf(&mut reader, &opts, |name| {
        let data = mtl(&name.to_string_lossy()).ok_or(tobj::LoadError::OpenFileFailed)?;
        tobj::load_mtl_buf(&mut std::io::BufReader::new(data.as_slice()))
    })
    .map_err(|e| MeshError::Parse {
        format: "OBJ",
        at: None,
        msg: e.to_string(),
    })?;
    let mut out = ObjTexcoords {
        uvs: Vec::new(),
        uv_triangles: Vec::new(),
        texture: materials
            .ok()
            .and_then(|m| m.into_iter().find_map(|m| m.diffuse_texture)),
    };
    for m in &models {
        let mesh = &m.mesh;
        if mesh.texcoord_indices.len() != mesh.indices.len() || mesh.texcoords.is_empty() {
            return Ok(None);
        }
        let base = out.uvs.len() as u32;
        let count = mesh.texcoords.len() / 2;
        out.uvs.extend(
            mesh.texcoords
                .chunks_exact(2)
                .map(|t| [f64::from(t[0]), f64::from(t[1])]),
        );
        for t in mesh.texcoord_indices.chunks_exact(3) {
            if let Some(&bad) = t.iter().find(|&&i| i as usize >= count) {
                return Err(MeshError::Parse {
                    format: "OBJ",
                    at: Some(format!("object {:?}", m.name)),
                    msg: format!("texture coordinate {bad} but the file has {count}"),
                });
            }
            out.uv_triangles.push([t[0], t[1], t[2]].map(|i| i + base));
        }
    }
    Ok(Some(out))
}

/// Whitespace-separated tokens of a text format, skipping `#` comments, with line numbers for errors.
struct Tokens<'a> {
    lines: std::iter::Enumerate<std::str::Lines<'a>>,
    current: std::str::SplitWhitespace<'a>,
    line: usize,
}

impl<'a> Tokens<'a> {
    fn new(text: &'a str) -> Self {
        Tokens {
            lines: text.lines().enumerate(),
            current: "".split_whitespace(),
            line: 0,
        }
    }

    fn next(&mut self) -> Option<&'a str> {
        loop {
            if let Some(t) = self.current.next() {
                return Some(t);
            }
            let (k, l) = self.lines.next()?;
            self.line = k + 1;
            self.current = l.split('#').next().unwrap_or("").split_whitespace();
        }
    }

    fn parse<T: std::str::FromStr>(
        &mut self,
        format: &'static str,
        what: &str,
    ) -> Result<T, MeshError> {
        let line = self.line;
        let t = self.next().ok_or_else(|| {
            parse_err(
                format,
                format!("line {line}"),
                format!("file ends before {what}"),
            )
        })?;
        t.parse().map_err(|_| {
            parse_err(
                format,
                format!("line {}", self.line),
                format!("{what}: {t:?} is not a number"),
            )
        })
    }
}

fn read_off(bytes: &[u8]) -> Result<Mesh, MeshError> {
    read_off_coloured(bytes).map(|(mesh, _)| mesh)
}

/// The vertex colours of an OFF file whose header says it has them (`COFF`, `CNOFF`, …: r g b and an optional
/// alpha after x y z and any normal; integers 0–255, or floats 0–1), one per vertex, in file order.
pub fn read_off_colours(bytes: &[u8]) -> Result<Option<Vec<[u8; 3]>>, MeshError> {
    read_off_coloured(bytes).map(|(_, colours)| colours)
}

/// The r g b columns of one OFF vertex (after x y z and the normal).
fn off_colour_columns<'a>(columns: &[&'a str], line: usize) -> Result<[&'a str; 3], MeshError> {
    match columns {
        [r, g, b, ..] => Ok([r, g, b]),
        _ => Err(parse_err(
            "OFF",
            format!("line {line}"),
            format!(
                "the header says vertices have colours, but this one has {} colour values",
                columns.len()
            ),
        )),
    }
}

/// OFF vertex colours from their columns: integers 0–255, unless any of the file's is written as a real number,
/// in which case all are 0–1 (so that a float file's "0 1 0" is green, not black).
fn off_colours(columns: &[([&str; 3], usize)]) -> Result<Vec<[u8; 3]>, MeshError> {
    let floats = columns
        .iter()
        .any(|(c, _)| c.iter().any(|t| t.contains(['.', 'e', 'E'])));
    columns
        .iter()
        .map(|&(rgb, line)| {
            let err = |what: String| parse_err("OFF", format!("line {line}"), what);
            let mut out = [0u8; 3];
            for (o, c) in out.iter_mut().zip(rgb) {
                let v: f64 = c
                    .parse()
                    .ok()
                    .filter(|v: &f64| v.is_finite())
                    .ok_or_else(|| err(format!("a vertex colour {c:?} is not a number")))?;
                *o = if floats {
                    (v * 255.0).round().clamp(0.0, 255.0) as u8
                } else if (0.0..=255.0).contains(&v) {
                    v as u8
                } else {
                    return Err(err(format!("a vertex colour {c} is outside 0–255")));
                };
            }
            Ok(out)
        })
        .collect()
}

fn read_off_coloured(bytes: &[u8]) -> Result<ColouredMesh, MeshError> {
    let text = std::str::from_utf8(bytes)
        .map_err(|e| parse_err("OFF", format!("byte {}", e.valid_up_to()), "not text"))?;
    let mut t = Tokens::new(text);
    let magic = t
        .next()
        .ok_or_else(|| parse_err("OFF", "line 1", "empty file"))?;
    if !magic.ends_with("OFF") {
        return Err(parse_err(
            "OFF",
            "line 1",
            format!("expected OFF, found {magic:?}"),
        ));
    }
    // The header's prefix names what each vertex line holds after x y z: N a normal, C a colour (Geomview's order).
    let prefix = &magic[..magic.len() - 3];
    let (has_normal, has_colour) = (prefix.contains('N'), prefix.contains('C'));
    let nv: usize = t.parse("OFF", "the vertex count")?;
    let nf: usize = t.parse("OFF", "the face count")?;
    let _ne: usize = t.parse("OFF", "the edge count")?;
    // Each vertex takes at least 6 bytes of text ("0 0 0\n"), each face at least 8.
    if nv.saturating_mul(6) > bytes.len() || nf.saturating_mul(8) > bytes.len() {
        return Err(MeshError::TooLarge(format!(
            "the header claims {nv} vertices and {nf} faces in {} bytes",
            bytes.len()
        )));
    }
    let mut mesh = Mesh {
        positions: Vec::with_capacity(nv),
        triangles: Vec::with_capacity(nf),
    };
    let mut colour_columns = has_colour.then(|| Vec::with_capacity(nv));
    for _ in 0..nv {
        let p = [
            t.parse("OFF", "x")?,
            t.parse("OFF", "y")?,
            t.parse("OFF", "z")?,
        ];
        mesh.positions.push(p);
        // OFF puts one vertex per line: what follows x y z is its normal, colour or texture coordinates.
        if let Some(cs) = colour_columns.as_mut() {
            let rest: Vec<&str> = t.current.by_ref().collect();
            let skip = if has_normal { 3 } else { 0 };
            cs.push((
                off_colour_columns(rest.get(skip..).unwrap_or(&[]), t.line)?,
                t.line,
            ));
        }
        t.current = "".split_whitespace();
    }
    let mut poly = Vec::new();
    for f in 0..nf {
        let k: usize = t.parse("OFF", "a face's vertex count")?;
        if k > nv.max(3) {
            return Err(parse_err(
                "OFF",
                format!("line {}", t.line),
                format!("a face with {k} vertices"),
            ));
        }
        poly.clear();
        for _ in 0..k {
            poly.push(t.parse::<u32>("OFF", "a vertex index")?);
        }
        t.current = "".split_whitespace();
        let line = t.line;
        push_polygon(&mut mesh.triangles, &poly, nv, "OFF", &|| {
            format!("line {line} (face {f})")
        })?;
    }
    let colours = colour_columns.map(|c| off_colours(&c)).transpose()?;
    Ok((mesh, colours))
}

fn read_stl(bytes: &[u8]) -> Result<Mesh, MeshError> {
    let binary_count = bytes
        .get(80..84)
        .map(|c| u32::from_le_bytes(c.try_into().expect("4 bytes")) as usize);
    let is_binary = binary_count
        .is_some_and(|n| n.checked_mul(50).and_then(|b| b.checked_add(84)) == Some(bytes.len()));
    let mut mesh = Mesh::default();
    if is_binary {
        let n = binary_count.unwrap_or(0);
        mesh.positions.reserve(3 * n);
        for k in 0..n {
            let rec = &bytes[84 + 50 * k..84 + 50 * (k + 1)];
            for v in 0..3 {
                let at = 12 + 12 * v;
                let p = [0, 1, 2].map(|a| {
                    f64::from(f32::from_le_bytes(
                        rec[at + 4 * a..at + 4 * a + 4].try_into().expect("4 bytes"),
                    ))
                });
                mesh.positions.push(p);
            }
            let b = 3 * k as u32;
            mesh.triangles.push([b, b + 1, b + 2]);
        }
        return Ok(mesh);
    }
    let text = std::str::from_utf8(bytes).map_err(|_| {
        parse_err(
            "STL",
            "start",
            "neither binary STL (size does not match its triangle count) nor text",
        )
    })?;
    let mut t = Tokens::new(text);
    if t.next() != Some("solid") {
        return Err(parse_err(
            "STL",
            "line 1",
            "ASCII STL must start with \"solid\"",
        ));
    }
    while let Some(tok) = t.next() {
        if tok == "vertex" {
            let p = [
                t.parse("STL", "x")?,
                t.parse("STL", "y")?,
                t.parse("STL", "z")?,
            ];
            mesh.positions.push(p);
        } else if tok == "endfacet" {
            let n = mesh.positions.len();
            if n % 3 != 0 || n == 0 {
                return Err(parse_err(
                    "STL",
                    format!("line {}", t.line),
                    "a facet without exactly three vertices",
                ));
            }
            let b = (n - 3) as u32;
            if mesh.triangles.len() * 3 != n - 3 {
                return Err(parse_err(
                    "STL",
                    format!("line {}", t.line),
                    "a facet without exactly three vertices",
                ));
            }
            mesh.triangles.push([b, b + 1, b + 2]);
        }
    }
    Ok(mesh)
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(s: &str) -> Option<Scalar> {
        Some(match s {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
}

struct Property {
    name: String,
    /// `Some(count type)` for a list property.
    list: Option<Scalar>,
    ty: Scalar,
}

struct Element {
    name: String,
    count: usize,
    props: Vec<Property>,
}

/// Reads values of one PLY body, ASCII or binary.
struct PlyBody<'a> {
    data: &'a [u8],
    pos: usize,
    mode: u8, // 0 ascii, 1 little endian, 2 big endian
    tokens: Option<Tokens<'a>>,
}

impl PlyBody<'_> {
    fn value(&mut self, ty: Scalar) -> Result<f64, MeshError> {
        if self.mode == 0 {
            let t = self.tokens.as_mut().expect("ascii body has tokens");
            return t.parse("PLY", "a value");
        }
        let n = ty.size();
        let b = self.data.get(self.pos..self.pos + n).ok_or_else(|| {
            parse_err(
                "PLY",
                format!("byte {}", self.pos),
                "the file ends inside the data",
            )
        })?;
        self.pos += n;
        let mut a = [0u8; 8];
        a[..n].copy_from_slice(b);
        if self.mode == 2 {
            a[..n].reverse();
        }
        Ok(match ty {
            Scalar::I8 => f64::from(a[0] as i8),
            Scalar::U8 => f64::from(a[0]),
            Scalar::I16 => f64::from(i16::from_le_bytes([a[0], a[1]])),
            Scalar::U16 => f64::from(u16::from_le_bytes([a[0], a[1]])),
            Scalar::I32 => f64::from(i32::from_le_bytes([a[0], a[1], a[2], a[3]])),
            Scalar::U32 => f64::from(u32::from_le_bytes([a[0], a[1], a[2], a[3]])),
            Scalar::F32 => f64::from(f32::from_le_bytes([a[0], a[1], a[2], a[3]])),
            Scalar::F64 => f64::from_le_bytes(a),
        })
    }
}

fn read_ply(bytes: &[u8]) -> Result<Mesh, MeshError> {
    read_ply_coloured(bytes).map(|(mesh, _)| mesh)
}

/// The vertex colours of a PLY file (`red`, `green`, `blue` vertex properties: integers 0–255, or floats 0–1), one
/// per vertex of the mesh [`read_mesh`] reads from it; `None` when it has none.
pub fn read_ply_colours(bytes: &[u8]) -> Result<Option<Vec<[u8; 3]>>, MeshError> {
    read_ply_coloured(bytes).map(|(_, colours)| colours)
}

/// A mesh and its vertex colours, if it has them.
type ColouredMesh = (Mesh, Option<Vec<[u8; 3]>>);

fn read_ply_coloured(bytes: &[u8]) -> Result<ColouredMesh, MeshError> {
    let end = bytes
        .windows(10)
        .position(|w| w == b"end_header")
        .ok_or_else(|| parse_err("PLY", "header", "no end_header line"))?;
    let header = std::str::from_utf8(&bytes[..end])
        .map_err(|_| parse_err("PLY", "header", "the header is not text"))?;
    let mut body_start = end + 10;
    while body_start < bytes.len() && bytes[body_start] != b'\n' {
        body_start += 1;
    }
    body_start += 1;
    let mut lines = header.lines();
    if lines.next().map(str::trim) != Some("ply") {
        return Err(parse_err(
            "PLY",
            "line 1",
            "the file does not start with \"ply\"",
        ));
    }
    let mut mode = None;
    let mut elements: Vec<Element> = Vec::new();
    for (k, line) in lines.enumerate() {
        let at = || format!("header line {}", k + 2);
        let w: Vec<&str> = line.split_whitespace().collect();
        match w.as_slice() {
            ["format", f, _] => {
                mode = Some(match *f {
                    "ascii" => 0,
                    "binary_little_endian" => 1,
                    "binary_big_endian" => 2,
                    _ => return Err(parse_err("PLY", at(), format!("unknown format {f}"))),
                })
            }
            ["element", name, count] => {
                let count = count
                    .parse()
                    .map_err(|_| parse_err("PLY", at(), format!("bad count {count}")))?;
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    props: Vec::new(),
                });
            }
            ["property", "list", ct, ty, name] => {
                let (ct, ty) = (Scalar::parse(ct), Scalar::parse(ty));
                let el = elements
                    .last_mut()
                    .ok_or_else(|| parse_err("PLY", at(), "property before any element"))?;
                match (ct, ty) {
                    (Some(ct), Some(ty)) => el.props.push(Property {
                        name: name.to_string(),
                        list: Some(ct),
                        ty,
                    }),
                    _ => return Err(parse_err("PLY", at(), "unknown property type")),
                }
            }
            ["property", ty, name] => {
                let ty = Scalar::parse(ty)
                    .ok_or_else(|| parse_err("PLY", at(), format!("unknown type {ty}")))?;
                let el = elements
                    .last_mut()
                    .ok_or_else(|| parse_err("PLY", at(), "property before any element"))?;
                el.props.push(Property {
                    name: name.to_string(),
                    list: None,
                    ty,
                });
            }
            ["comment", ..] | ["obj_info", ..] | [] => {}
            _ => {
                return Err(parse_err(
                    "PLY",
                    at(),
                    format!("unexpected header line {line:?}"),
                ))
            }
        }
    }
    let mode = mode.ok_or_else(|| parse_err("PLY", "header", "no format line"))?;
    let body = &bytes[body_start.min(bytes.len())..];
    // Every element record takes at least one byte (binary) or two (text): refuse absurd counts up front.
    let total: usize = elements
        .iter()
        .map(|e| e.count)
        .fold(0usize, |a, b| a.saturating_add(b));
    if total > body.len() {
        return Err(MeshError::TooLarge(format!(
            "the header claims {total} records in {} bytes",
            body.len()
        )));
    }
    let tokens = if mode == 0 {
        Some(Tokens::new(std::str::from_utf8(body).map_err(|_| {
            parse_err("PLY", "body", "ASCII body is not text")
        })?))
    } else {
        None
    };
    let mut r = PlyBody {
        data: body,
        pos: 0,
        mode,
        tokens,
    };
    let mut mesh = Mesh::default();
    let mut colours: Option<Vec<[u8; 3]>> = None;
    let mut nverts = 0;
    let mut poly = Vec::new();
    for el in &elements {
        let is_vertex = el.name == "vertex";
        let is_face = el.name == "face";
        let xyz: Vec<Option<usize>> = ["x", "y", "z"]
            .iter()
            .map(|n| el.props.iter().position(|p| &p.name == n))
            .collect();
        if is_vertex && xyz.iter().any(Option::is_none) {
            return Err(parse_err(
                "PLY",
                "header",
                "the vertex element lacks x, y or z",
            ));
        }
        let rgb: Vec<Option<usize>> = ["red", "green", "blue"]
            .iter()
            .map(|n| {
                el.props
                    .iter()
                    .position(|p| &p.name == n && p.list.is_none())
            })
            .collect();
        let coloured = is_vertex && rgb.iter().all(Option::is_some);
        if is_vertex {
            nverts = el.count;
            mesh.positions.reserve(el.count);
            if coloured {
                colours = Some(Vec::with_capacity(el.count));
            }
        }
        for rec in 0..el.count {
            let mut p = [0.0; 3];
            let mut c = [0u8; 3];
            for (k, prop) in el.props.iter().enumerate() {
                match prop.list {
                    Some(ct) => {
                        let len = r.value(ct)?;
                        if !(0.0..=1e6).contains(&len) {
                            return Err(parse_err(
                                "PLY",
                                format!("{} {rec}", el.name),
                                format!("list length {len}"),
                            ));
                        }
                        let wanted = is_face
                            && (prop.name == "vertex_indices" || prop.name == "vertex_index");
                        poly.clear();
                        for _ in 0..len as usize {
                            let v = r.value(prop.ty)?;
                            if wanted {
                                if !(0.0..4.0e9).contains(&v) {
                                    return Err(parse_err(
                                        "PLY",
                                        format!("face {rec}"),
                                        format!("vertex index {v}"),
                                    ));
                                }
                                poly.push(v as u32);
                            }
                        }
                        if wanted {
                            push_polygon(&mut mesh.triangles, &poly, nverts, "PLY", &|| {
                                format!("face {rec}")
                            })?;
                        }
                    }
                    None => {
                        let v = r.value(prop.ty)?;
                        if is_vertex {
                            if let Some(a) = xyz.iter().position(|&i| i == Some(k)) {
                                p[a] = v;
                            }
                            if let Some(a) = rgb.iter().position(|&i| i == Some(k)) {
                                let scaled = match prop.ty {
                                    Scalar::F32 | Scalar::F64 => v * 255.0,
                                    _ => v,
                                };
                                c[a] = scaled.round().clamp(0.0, 255.0) as u8;
                            }
                        }
                    }
                }
            }
            if is_vertex {
                mesh.positions.push(p);
                if let Some(cs) = colours.as_mut().filter(|_| coloured) {
                    cs.push(c);
                }
            }
            if mode == 0 {
                // One record per line: skip anything past the properties we know.
                if let Some(t) = r.tokens.as_mut() {
                    t.current = "".split_whitespace();
                }
            }
        }
    }
    Ok((mesh, colours))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ply_vertex_colours_as_bytes_or_unit_floats() {
        let bytes = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0 255 0 10\n1 0 0 0 255 20\n0 1 0 0 0 255\n3 0 1 2\n";
        assert_eq!(
            read_ply_colours(bytes).unwrap(),
            Some(vec![[255, 0, 10], [0, 255, 20], [0, 0, 255]])
        );
        let floats = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nproperty float red\nproperty float green\nproperty float blue\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0 1 0 0.5\n1 0 0 0 1 2\n0 1 0 0 0 -1\n3 0 1 2\n";
        assert_eq!(
            read_ply_colours(floats).unwrap(),
            Some(vec![[255, 0, 128], [0, 255, 255], [0, 0, 0]])
        );
        let plain = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
        assert_eq!(read_ply_colours(plain).unwrap(), None);
    }

    #[test]
    fn obj_vertex_colours_only_when_every_vertex_has_one() {
        let obj = b"v 0 0 0 1 0 0.5\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nf 1 2 3\n";
        assert_eq!(
            read_obj_colours(obj).unwrap(),
            Some(vec![[255, 0, 128], [0, 255, 0], [0, 0, 255]])
        );
        let plain = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
        assert_eq!(read_obj_colours(plain).unwrap(), None);
    }

    #[test]
    fn off_vertex_colours_after_the_normal_as_bytes_or_unit_floats() {
        let coff =
            b"COFF\n3 1 0\n0 0 0 255 0 10 255\n1 0 0 0 255 20 255\n0 1 0 0 0 255 255\n3 0 1 2\n";
        assert_eq!(
            read_off_colours(coff).unwrap(),
            Some(vec![[255, 0, 10], [0, 255, 20], [0, 0, 255]])
        );
        // With a normal the colour comes after it; floats are 0–1, clamped.
        let cnoff = b"CNOFF\n3 1 0\n0 0 0 0 0 1 1 0 0.5 1\n1 0 0 0 0 1 0 1 2 1\n0 1 0 0 0 1 0 0 -1 1\n3 0 1 2\n";
        assert_eq!(
            read_off_colours(cnoff).unwrap(),
            Some(vec![[255, 0, 128], [0, 255, 255], [0, 0, 0]])
        );
        let plain = b"OFF\n3 1 0\n0 0 0 9 9 9\n1 0 0\n0 1 0\n3 0 1 2\n";
        assert_eq!(read_off_colours(plain).unwrap(), None);
        for (bad, says) in [
            (
                &b"COFF\n3 1 0\n0 0 0 255 0\n1 0 0 0 0 0\n0 1 0 0 0 0\n3 0 1 2\n"[..],
                "line 3: the header says vertices have colours, but this one has 2 colour values",
            ),
            (
                b"COFF\n3 1 0\n0 0 0 256 0 0\n1 0 0 0 0 0\n0 1 0 0 0 0\n3 0 1 2\n",
                "line 3: a vertex colour 256 is outside 0–255",
            ),
            (
                b"COFF\n3 1 0\n0 0 0 red 0 0\n1 0 0 0 0 0\n0 1 0 0 0 0\n3 0 1 2\n",
                "line 3: a vertex colour \"red\" is not a number",
            ),
        ] {
            let e = read_off_colours(bad).unwrap_err().to_string();
            assert!(e.contains(says), "{e}");
            // The mesh alone is refused the same way: the header promised colours.
            assert!(read_mesh(bad, MeshFormat::Off).is_err());
        }
    }

    #[test]
    fn reads_every_format_of_a_tetrahedron() {
        let off = b"OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
        let m = read_mesh(off, MeshFormat::Off).unwrap();
        assert_eq!((m.positions.len(), m.triangles.len()), (4, 4));
        let ply = b"ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";
        let m = read_mesh(ply, MeshFormat::Ply).unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        let obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\n";
        let m = read_mesh(obj, MeshFormat::Obj).unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2]]);
        let stl = b"solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
        let m = read_mesh(stl, MeshFormat::Stl).unwrap();
        assert_eq!(m.triangles.len(), 1);
        let mut bin = vec![0u8; 80];
        bin.extend_from_slice(&1u32.to_le_bytes());
        bin.extend_from_slice(&[0u8; 12]);
        for v in [[0f32, 0., 0.], [1., 0., 0.], [0., 1., 0.]] {
            for c in v {
                bin.extend_from_slice(&c.to_le_bytes());
            }
        }
        bin.extend_from_slice(&[0, 0]);
        assert_eq!(
            read_mesh(&bin, MeshFormat::Stl).unwrap().positions[1],
            [1.0, 0.0, 0.0]
        );
    }

    #[test]
    fn bad_files_give_errors() {
        assert!(read_mesh(b"OFF\n99999999 1 0\n", MeshFormat::Off).is_err());
        assert!(read_mesh(
            b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n",
            MeshFormat::Off
        )
        .is_err());
        assert!(read_mesh(b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nend_header\n", MeshFormat::Ply).is_err());
        assert!(read_mesh(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2\n", MeshFormat::Ply).is_err());
        assert!(read_mesh(b"\xff\xfe", MeshFormat::Off).is_err());
        assert!(read_mesh(b"v 0 0 0\nf 1 2 3\n", MeshFormat::Obj).is_err());
        assert!(read_mesh(b"solid\nvertex 1 2\n", MeshFormat::Stl).is_err());
    }
}
