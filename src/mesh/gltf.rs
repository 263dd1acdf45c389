//! glTF 2.0 input (`.gltf` with embedded or neighbouring buffers, `.glb`): the triangles of every primitive of every
//! mesh the default scene instantiates, each with its node's world transform applied (a mirroring transform flips the
//! winding back, as glTF says), all into one mesh, and the base colour texture with its coordinates when every
//! primitive uses the same one. UV seams split vertices in glTF, and the welding of `repair` joins them again. Everything is read from untrusted bytes: every index, offset and count is checked
//! against the buffers before use, the JSON nesting and the node tree are bounded, and files that need an extension
//! this reader lacks (Draco, meshopt, quantization) are named in the error.

use super::{Mesh, MeshError};

const FORMAT: &str = "glTF";
/// JSON nesting deeper than this is refused (glTF needs about 6 levels).
const MAX_DEPTH: usize = 64;
/// Node visits while walking the scene (a shared mesh instanced many times counts each time).
const MAX_NODE_VISITS: usize = 1 << 20;
/// Output size bound: instancing could otherwise multiply a small file into an unbounded mesh.
const MAX_OUTPUT: usize = 1 << 26;

fn err(at: impl Into<String>, msg: impl Into<String>) -> MeshError {
    MeshError::Parse {
        format: FORMAT,
        at: Some(at.into()),
        msg: msg.into(),
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Json {
    Null,
    Bool(bool),
    Num(f64),
    Str(String),
    Arr(Vec<Json>),
    Obj(Vec<(String, Json)>),
}

impl Json {
    fn get(&self, key: &str) -> Option<&Json> {
        match self {
            Json::Obj(o) => o.iter().find(|(k, _)| k == key).map(|(_, v)| v),
            _ => None,
        }
    }

    fn arr(&self) -> &[Json] {
        match self {
            Json::Arr(a) => a,
            _ => &[],
        }
    }

    fn num(&self) -> Option<f64> {
        match self {
            Json::Num(v) => Some(*v),
            _ => None,
        }
    }

    fn str(&self) -> Option<&str> {
        match self {
            Json::Str(s) => Some(s),
            _ => None,
        }
    }
}

/// `key` of `obj` as a non-negative integer index (absent: `None`; present but not an index: an error).
fn index(obj: &Json, key: &str, at: &str) -> Result<Option<usize>, MeshError> {
    match obj.get(key) {
        None => Ok(None),
        Some(Json::Num(v)) if *v >= 0.0 && v.fract() == 0.0 && *v < 4_294_967_296.0 => {
            Ok(Some(*v as usize))
        }
        Some(_) => Err(err(at, format!("\"{key}\" is not a non-negative integer"))),
    }
}

fn required(obj: &Json, key: &str, at: &str) -> Result<usize, MeshError> {
    index(obj, key, at)?.ok_or_else(|| err(at, format!("\"{key}\" is missing")))
}

struct Parser<'a> {
    b: &'a [u8],
    i: usize,
}

impl Parser<'_> {
    fn fail(&self, msg: &str) -> MeshError {
        err(format!("JSON byte {}", self.i), msg)
    }

    fn ws(&mut self) {
        while self.i < self.b.len() && matches!(self.b[self.i], b' ' | b'\t' | b'\n' | b'\r') {
            self.i += 1;
        }
    }

    fn value(&mut self, depth: usize) -> Result<Json, MeshError> {
        if depth > MAX_DEPTH {
            return Err(self.fail("nested too deeply"));
        }
        self.ws();
        match self.b.get(self.i) {
            Some(b'{') => {
                self.i += 1;
                let mut out = Vec::new();
                self.ws();
                if self.b.get(self.i) == Some(&b'}') {
                    self.i += 1;
                    return Ok(Json::Obj(out));
                }
                loop {
                    self.ws();
                    if self.b.get(self.i) != Some(&b'"') {
                        return Err(self.fail("expected a key"));
                    }
                    let k = self.string()?;
                    self.ws();
                    if self.b.get(self.i) != Some(&b':') {
                        return Err(self.fail("expected ':'"));
                    }
                    self.i += 1;
                    out.push((k, self.value(depth + 1)?));
                    self.ws();
                    match self.b.get(self.i) {
                        Some(b',') => self.i += 1,
                        Some(b'}') => {
                            self.i += 1;
                            return Ok(Json::Obj(out));
                        }
                        _ => return Err(self.fail("expected ',' or '}'")),
                    }
                }
            }
            Some(b'[') => {
                self.i += 1;
                let mut out = Vec::new();
                self.ws();
                if self.b.get(self.i) == Some(&b']') {
                    self.i += 1;
                    return Ok(Json::Arr(out));
                }
                loop {
                    out.push(self.value(depth + 1)?);
                    self.ws();
                    match self.b.get(self.i) {
                        Some(b',') => self.i += 1,
                        Some(b']') => {
                            self.i += 1;
                            return Ok(Json::Arr(out));
                        }
                        _ => return Err(self.fail("expected ',' or ']'")),
                    }
                }
            }
            Some(b'"') => Ok(Json::Str(self.string()?)),
            Some(b't') => self.literal("true", Json::Bool(true)),
            Some(b'f') => self.literal("false", Json::Bool(false)),
            Some(b'n') => self.literal("null", Json::Null),
            Some(b'-' | b'0'..=b'9') => {
                let start = self.i;
                while self.i < self.b.len()
                    && matches!(
                        self.b[self.i],
                        b'-' | b'+' | b'.' | b'e' | b'E' | b'0'..=b'9'
                    )
                {
                    self.i += 1;
                }
                std::str::from_utf8(&self.b[start..self.i])
                    .ok()
                    .and_then(|s| s.parse::<f64>().ok())
                    .filter(|v| v.is_finite())
                    .map(Json::Num)
                    .ok_or_else(|| self.fail("bad number"))
            }
            Some(_) => Err(self.fail("unexpected character")),
            None => Err(self.fail("unexpected end")),
        }
    }

    fn literal(&mut self, word: &str, v: Json) -> Result<Json, MeshError> {
        if self.b[self.i..].starts_with(word.as_bytes()) {
            self.i += word.len();
            Ok(v)
        } else {
            Err(self.fail("unexpected word"))
        }
    }

    fn hex4(&mut self) -> Result<u32, MeshError> {
        let h = self
            .b
            .get(self.i..self.i + 4)
            .and_then(|h| std::str::from_utf8(h).ok())
            .and_then(|h| u32::from_str_radix(h, 16).ok())
            .ok_or_else(|| self.fail("bad \\u escape"))?;
        self.i += 4;
        Ok(h)
    }

    fn string(&mut self) -> Result<String, MeshError> {
        self.i += 1;
        let mut out = Vec::new();
        loop {
            let Some(&c) = self.b.get(self.i) else {
                return Err(self.fail("unterminated string"));
            };
            self.i += 1;
            match c {
                b'"' => break,
                b'\\' => {
                    let Some(&e) = self.b.get(self.i) else {
                        return Err(self.fail("unterminated string"));
                    };
                    self.i += 1;
                    let ch = match e {
                        b'"' => '"',
                        b'\\' => '\\',
                        b'/' => '/',
                        b'b' => '\u{8}',
                        b'f' => '\u{c}',
                        b'n' => '\n',
                        b'r' => '\r',
                        b't' => '\t',
                        b'u' => {
                            let hi = self.hex4()?;
                            let code = if (0xD800..0xDC00).contains(&hi) {
                                if self.b.get(self.i..self.i + 2) != Some(b"\\u") {
                                    return Err(self.fail("lone surrogate"));
                                }
                                self.i += 2;
                                let lo = self.hex4()?;
                                if !(0xDC00..0xE000).contains(&lo) {
                                    return Err(self.fail("lone surrogate"));
                                }
                                0x10000 + ((hi - 0xD800) << 10) + (lo - 0xDC00)
                            } else {
                                hi
                            };
                            char::from_u32(code).ok_or_else(|| self.fail("lone surrogate"))?
                        }
                        _ => return Err(self.fail("bad escape")),
                    };
                    let mut buf = [0; 4];
                    out.extend_from_slice(ch.encode_utf8(&mut buf).as_bytes());
                }
                0..=0x1F => return Err(self.fail("control character in a string")),
                _ => out.push(c),
            }
        }
        String::from_utf8(out).map_err(|_| self.fail("a string is not UTF-8"))
    }
}

fn parse_json(bytes: &[u8]) -> Result<Json, MeshError> {
    let mut p = Parser { b: bytes, i: 0 };
    // A UTF-8 byte order mark is allowed by some exporters.
    if p.b.starts_with(&[0xEF, 0xBB, 0xBF]) {
        p.i = 3;
    }
    let v = p.value(0)?;
    p.ws();
    if p.i != p.b.len() {
        return Err(p.fail("data after the JSON value"));
    }
    Ok(v)
}

fn base64(s: &str) -> Option<Vec<u8>> {
    let mut out = Vec::with_capacity(s.len() / 4 * 3);
    let (mut acc, mut bits) = (0u32, 0);
    for c in s.bytes() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            b'=' => break,
            _ => return None,
        };
        acc = acc << 6 | u32::from(v);
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
        }
    }
    Some(out)
}

/// Where the bytes of a `.gltf`'s external buffers come from (a `.glb`'s first buffer is its BIN chunk).
pub type Resolver<'a> = dyn FnMut(&str) -> Result<Vec<u8>, MeshError> + 'a;

/// A glTF scene's base colour: texture coordinates per vertex of the mesh `read_gltf` reads (v = 0 at the image's
/// bottom, as OBJ has it) and the encoded image (PNG or JPEG bytes) that every primitive's material names.
#[derive(Debug, Clone, PartialEq)]
pub struct GltfColour {
    pub uvs: Vec<[f64; 2]>,
    pub image: Vec<u8>,
    pub mime_type: Option<String>,
}

/// A glTF scene's vertex colours (`COLOR_0` on every triangle primitive), sRGB 8-bit, one per vertex of the mesh
/// `read_gltf` reads. glTF stores them linear: they are converted.
pub fn vertex_colours(
    bytes: &[u8],
    resolve: &mut Resolver<'_>,
) -> Result<Option<Vec<[u8; 3]>>, MeshError> {
    Ok(read_gltf_scan(bytes, resolve)?.2)
}

/// Reads a `.glb`, or a `.gltf` when `bytes` start with JSON; `resolve` supplies external buffer files by URI.
pub fn read_gltf(bytes: &[u8], resolve: &mut Resolver<'_>) -> Result<Mesh, MeshError> {
    read_gltf_coloured(bytes, resolve).map(|(mesh, _)| mesh)
}

/// `read_gltf` with the base colour texture, when every triangle primitive has `TEXCOORD_0` and a material whose
/// `baseColorTexture` is one and the same image (`None` otherwise: several textures are not one colour image).
pub fn read_gltf_coloured(
    bytes: &[u8],
    resolve: &mut Resolver<'_>,
) -> Result<(Mesh, Option<GltfColour>), MeshError> {
    read_gltf_scan(bytes, resolve).map(|(mesh, colour, _)| (mesh, colour))
}

/// The mesh, its base colour texture and its vertex colours, as far as the file has them.
type Scan = (Mesh, Option<GltfColour>, Option<Vec<[u8; 3]>>);

fn read_gltf_scan(bytes: &[u8], resolve: &mut Resolver<'_>) -> Result<Scan, MeshError> {
    let (json, bin) = if bytes.starts_with(b"glTF") {
        split_glb(bytes)?
    } else {
        (bytes, None)
    };
    let doc = parse_json(json)?;
    if let Some(ext) = doc
        .get("extensionsRequired")
        .map(Json::arr)
        .and_then(<[Json]>::first)
    {
        let name = ext.str().unwrap_or("?");
        return Err(err(
            "extensionsRequired",
            format!(
                "the file needs extension {name}, which gimcodec does not read (export it without)"
            ),
        ));
    }
    let buffers = load_buffers(&doc, bin, resolve)?;
    let mut mesh = Mesh::default();
    // Per primitive added: its texture coordinates and base colour image, when it has both.
    let mut colour = Some(ColourScan::default());
    let mut vertex_colours = Some(Vec::new());
    let meshes = doc.get("meshes").map(Json::arr).unwrap_or(&[]);
    let nodes = doc.get("nodes").map(Json::arr).unwrap_or(&[]);
    let scenes = doc.get("scenes").map(Json::arr).unwrap_or(&[]);
    if scenes.is_empty() {
        // No scene: each mesh once, untransformed.
        for m in 0..meshes.len() {
            add_mesh(
                &doc,
                &buffers,
                m,
                &IDENTITY,
                &mut mesh,
                &mut colour,
                &mut vertex_colours,
            )?;
        }
    } else {
        let s = index(&doc, "scene", "scene")?.unwrap_or(0);
        let scene = scenes
            .get(s)
            .ok_or_else(|| err("scene", format!("scene {s} does not exist")))?;
        let mut stack: Vec<(usize, [f64; 16], usize)> = Vec::new();
        for root in scene.get("nodes").map(Json::arr).unwrap_or(&[]) {
            stack.push((node_index(root, nodes.len())?, IDENTITY, 0));
        }
        let mut visits = 0;
        while let Some((k, parent, depth)) = stack.pop() {
            visits += 1;
            if visits > MAX_NODE_VISITS || depth > MAX_DEPTH {
                return Err(err(
                    format!("node {k}"),
                    "the node tree is too deep or has a cycle",
                ));
            }
            let node = &nodes[k];
            let at = format!("node {k}");
            let world = mul(&parent, &local_transform(node, &at)?);
            if let Some(m) = index(node, "mesh", &at)? {
                add_mesh(
                    &doc,
                    &buffers,
                    m,
                    &world,
                    &mut mesh,
                    &mut colour,
                    &mut vertex_colours,
                )?;
            }
            for c in node.get("children").map(Json::arr).unwrap_or(&[]) {
                stack.push((node_index(c, nodes.len())?, world, depth + 1));
            }
        }
    }
    if mesh.triangles.is_empty() {
        return Err(err(
            "meshes",
            "no triangle primitive in the default scene (points and lines are not surfaces)",
        ));
    }
    let colour = match colour {
        Some(ColourScan {
            uvs,
            image: Some(i),
        }) if uvs.len() == mesh.positions.len() => image_bytes(&doc, &buffers, i, resolve)
            .ok()
            .flatten()
            .map(|(image, mime_type)| GltfColour {
                uvs,
                image,
                mime_type,
            }),
        _ => None,
    };
    let vertex_colours = vertex_colours.filter(|c| c.len() == mesh.positions.len());
    Ok((mesh, colour, vertex_colours))
}

/// A linear colour component (0–1) in sRGB's 8 bits.
fn srgb8(linear: f64) -> u8 {
    let l = linear.clamp(0.0, 1.0);
    let s = if l <= 0.003_130_8 {
        12.92 * l
    } else {
        1.055 * l.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0).round().clamp(0.0, 255.0) as u8
}

/// What the scene walk has found of the base colour so far.
#[derive(Default)]
struct ColourScan {
    uvs: Vec<[f64; 2]>,
    /// The image every primitive so far uses.
    image: Option<usize>,
}

/// A primitive's `COLOR_0` (VEC3 or VEC4; float, or normalized unsigned byte or short) in sRGB 8-bit, `None` when it
/// has none or it is malformed.
fn primitive_colours(
    doc: &Json,
    buffers: &[Vec<u8>],
    attrs: &Json,
    at: &str,
    nverts: usize,
) -> Option<Vec<[u8; 3]>> {
    let k = index(attrs, "COLOR_0", at).ok().flatten()?;
    let acc = doc.get("accessors").map(Json::arr).and_then(|a| a.get(k))?;
    let comps = match acc.get("type").and_then(Json::str)? {
        "VEC3" => 3,
        "VEC4" => 4,
        _ => return None,
    };
    let scale = match required(acc, "componentType", at).ok()? {
        5126 => 1.0,
        5121 => 255.0,
        5123 => 65535.0,
        _ => return None,
    };
    let v = read_accessor(doc, buffers, k, comps, &[5126, 5121, 5123]).ok()?;
    (v.len() == comps * nverts).then(|| {
        v.chunks_exact(comps)
            .map(|c| [c[0], c[1], c[2]].map(|x| srgb8(x / scale)))
            .collect()
    })
}

/// The base colour image of a primitive's material, by image index.
fn base_colour_image(doc: &Json, prim: &Json, at: &str) -> Result<Option<usize>, MeshError> {
    let Some(m) = index(prim, "material", at)? else {
        return Ok(None);
    };
    let Some(t) = doc
        .get("materials")
        .map(Json::arr)
        .and_then(|a| a.get(m))
        .and_then(|m| m.get("pbrMetallicRoughness"))
        .and_then(|p| p.get("baseColorTexture"))
    else {
        return Ok(None);
    };
    if index(t, "texCoord", at)?.unwrap_or(0) != 0 {
        return Ok(None);
    }
    let tex = required(t, "index", at)?;
    let Some(texture) = doc.get("textures").map(Json::arr).and_then(|a| a.get(tex)) else {
        return Err(err(at, format!("texture {tex} does not exist")));
    };
    index(texture, "source", at)
}

/// Buffer view `k`'s bytes, checked against its buffer, and the view itself (for its stride).
fn view_bytes<'d, 'b>(
    doc: &'d Json,
    buffers: &'b [Vec<u8>],
    k: usize,
) -> Result<(&'b [u8], &'d Json), MeshError> {
    let at = format!("bufferView {k}");
    let view = doc
        .get("bufferViews")
        .map(Json::arr)
        .and_then(|a| a.get(k))
        .ok_or_else(|| err(&at, "does not exist"))?;
    let buffer = buffers
        .get(required(view, "buffer", &at)?)
        .ok_or_else(|| err(&at, "names a buffer that does not exist"))?;
    let start = index(view, "byteOffset", &at)?.unwrap_or(0);
    let len = required(view, "byteLength", &at)?;
    let end = start
        .checked_add(len)
        .filter(|&e| e <= buffer.len())
        .ok_or_else(|| err(&at, "runs past its buffer"))?;
    Ok((&buffer[start..end], view))
}

/// The bytes of a base64 `data:` URI.
fn data_uri(uri: &str, at: &str) -> Result<Vec<u8>, MeshError> {
    let comma = uri
        .find(',')
        .ok_or_else(|| err(at, "a data URI without ','"))?;
    if !uri[..comma].ends_with(";base64") {
        return Err(err(at, "a data URI that is not base64"));
    }
    base64(&uri[comma + 1..]).ok_or_else(|| err(at, "bad base64 in the data URI"))
}

/// An image file's bytes and its MIME type, if the glTF gives one.
type EncodedImage = (Vec<u8>, Option<String>);

/// An image's encoded bytes (from a buffer view, a data URI or a neighbouring file) and its MIME type.
fn image_bytes(
    doc: &Json,
    buffers: &[Vec<u8>],
    k: usize,
    resolve: &mut Resolver<'_>,
) -> Result<Option<EncodedImage>, MeshError> {
    let at = format!("image {k}");
    let Some(img) = doc.get("images").map(Json::arr).and_then(|a| a.get(k)) else {
        return Err(err(&at, "does not exist"));
    };
    let mime = img.get("mimeType").and_then(Json::str).map(str::to_string);
    if let Some(v) = index(img, "bufferView", &at)? {
        return Ok(Some((view_bytes(doc, buffers, v)?.0.to_vec(), mime)));
    }
    match img.get("uri").and_then(Json::str) {
        Some(uri) if uri.starts_with("data:") => Ok(Some((data_uri(uri, &at)?, mime))),
        Some(uri) => Ok(Some((resolve(uri)?, mime))),
        None => Ok(None),
    }
}

fn node_index(v: &Json, count: usize) -> Result<usize, MeshError> {
    match v.num() {
        Some(x) if x >= 0.0 && x.fract() == 0.0 && (x as usize) < count => Ok(x as usize),
        _ => Err(err(
            "nodes",
            format!("node reference {v:?} is not one of the {count} nodes"),
        )),
    }
}

fn split_glb(bytes: &[u8]) -> Result<(&[u8], Option<&[u8]>), MeshError> {
    let u32_at = |i: usize| -> Option<u32> {
        bytes
            .get(i..i + 4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    };
    let version = u32_at(4).ok_or_else(|| err("GLB header", "shorter than its 12-byte header"))?;
    if version != 2 {
        return Err(err(
            "GLB header",
            format!("container version {version}, not 2"),
        ));
    }
    let total = u32_at(8).unwrap_or(0) as usize;
    if total > bytes.len() || total < 12 {
        return Err(err(
            "GLB header",
            format!("claims {total} bytes but the file has {}", bytes.len()),
        ));
    }
    let (mut pos, mut json, mut bin) = (12usize, None, None);
    while pos + 8 <= total {
        let len = u32_at(pos).unwrap_or(0) as usize;
        let ty = u32_at(pos + 4).unwrap_or(0);
        let data = bytes
            .get(pos + 8..(pos + 8).saturating_add(len))
            .filter(|_| pos + 8 + len <= total)
            .ok_or_else(|| err(format!("GLB byte {pos}"), "a chunk runs past the end"))?;
        match ty {
            0x4E4F_534A if json.is_none() => json = Some(data),
            0x004E_4942 if bin.is_none() => bin = Some(data),
            _ => {}
        }
        pos += 8 + len;
    }
    let json = json.ok_or_else(|| err("GLB", "no JSON chunk"))?;
    Ok((json, bin))
}

fn load_buffers(
    doc: &Json,
    bin: Option<&[u8]>,
    resolve: &mut Resolver<'_>,
) -> Result<Vec<Vec<u8>>, MeshError> {
    let mut out = Vec::new();
    for (k, b) in doc
        .get("buffers")
        .map(Json::arr)
        .unwrap_or(&[])
        .iter()
        .enumerate()
    {
        let at = format!("buffer {k}");
        let len = required(b, "byteLength", &at)?;
        let data = match b.get("uri").and_then(Json::str) {
            None if k == 0 && bin.is_some() => bin.unwrap_or_default().to_vec(),
            None => return Err(err(&at, "no uri and no GLB binary chunk")),
            Some(uri) if uri.starts_with("data:") => data_uri(uri, &at)?,
            Some(uri) => resolve(uri)?,
        };
        if data.len() < len {
            return Err(err(
                &at,
                format!("holds {} bytes, byteLength says {len}", data.len()),
            ));
        }
        out.push(data);
    }
    Ok(out)
}

const IDENTITY: [f64; 16] = [
    1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
];

/// Column-major 4×4 product a·b.
fn mul(a: &[f64; 16], b: &[f64; 16]) -> [f64; 16] {
    let mut m = [0.0; 16];
    for c in 0..4 {
        for r in 0..4 {
            m[c * 4 + r] = (0..4).map(|k| a[k * 4 + r] * b[c * 4 + k]).sum();
        }
    }
    m
}

fn numbers<const N: usize>(
    node: &Json,
    key: &str,
    at: &str,
) -> Result<Option<[f64; N]>, MeshError> {
    let Some(v) = node.get(key) else {
        return Ok(None);
    };
    let a = v.arr();
    if a.len() != N || a.iter().any(|x| x.num().is_none()) {
        return Err(err(at, format!("\"{key}\" is not {N} numbers")));
    }
    Ok(Some(std::array::from_fn(|i| a[i].num().unwrap_or(0.0))))
}

/// A node's matrix, or T·R·S from its translation, rotation (unit quaternion x, y, z, w) and scale.
fn local_transform(node: &Json, at: &str) -> Result<[f64; 16], MeshError> {
    if let Some(m) = numbers::<16>(node, "matrix", at)? {
        return Ok(m);
    }
    let t = numbers::<3>(node, "translation", at)?.unwrap_or([0.0; 3]);
    let [x, y, z, w] = numbers::<4>(node, "rotation", at)?.unwrap_or([0.0, 0.0, 0.0, 1.0]);
    let s = numbers::<3>(node, "scale", at)?.unwrap_or([1.0; 3]);
    let r = [
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y + z * w),
        2.0 * (x * z - y * w),
        2.0 * (x * y - z * w),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z + x * w),
        2.0 * (x * z + y * w),
        2.0 * (y * z - x * w),
        1.0 - 2.0 * (x * x + y * y),
    ];
    let mut m = IDENTITY;
    for c in 0..3 {
        for row in 0..3 {
            m[c * 4 + row] = r[c * 3 + row] * s[c];
        }
    }
    m[12..15].copy_from_slice(&t);
    Ok(m)
}

/// The elements of accessor `k`: `comps` components each, as f64.
fn read_accessor(
    doc: &Json,
    buffers: &[Vec<u8>],
    k: usize,
    comps: usize,
    allowed: &[u32],
) -> Result<Vec<f64>, MeshError> {
    let at = format!("accessor {k}");
    let acc = doc
        .get("accessors")
        .map(Json::arr)
        .and_then(|a| a.get(k))
        .ok_or_else(|| err(&at, "does not exist"))?;
    if acc.get("sparse").is_some() {
        return Err(err(&at, "sparse accessors are not read"));
    }
    let ty = required(acc, "componentType", &at)? as u32;
    if !allowed.contains(&ty) {
        return Err(err(
            &at,
            format!("component type {ty} is not one of {allowed:?}"),
        ));
    }
    let want = match comps {
        1 => "SCALAR",
        2 => "VEC2",
        4 => "VEC4",
        _ => "VEC3",
    };
    if acc.get("type").and_then(Json::str) != Some(want) {
        return Err(err(&at, format!("type is not {want}")));
    }
    let count = required(acc, "count", &at)?;
    let size = match ty {
        5121 => 1,
        5123 => 2,
        _ => 4,
    };
    let view_k = required(acc, "bufferView", &at)?;
    let vat = format!("bufferView {view_k}");
    let (data, view) = view_bytes(doc, buffers, view_k)?;
    let view_len = data.len();
    let elem = size * comps;
    let stride = index(view, "byteStride", &vat)?.unwrap_or(elem);
    if stride < elem {
        return Err(err(
            &vat,
            format!("byteStride {stride} is below the element size {elem}"),
        ));
    }
    let start = index(acc, "byteOffset", &at)?.unwrap_or(0);
    let end = count.checked_sub(1).map_or(Some(start), |c| {
        c.checked_mul(stride)
            .and_then(|v| v.checked_add(start + elem))
    });
    if end.is_none_or(|e| e > view_len) || count > MAX_OUTPUT {
        return Err(err(
            &at,
            format!("{count} elements do not fit in its buffer view"),
        ));
    }
    let mut out = Vec::with_capacity(count * comps);
    for e in 0..count {
        for c in 0..comps {
            let o = start + e * stride + c * size;
            let b = &data[o..o + size];
            out.push(match ty {
                5121 => f64::from(b[0]),
                5123 => f64::from(u16::from_le_bytes([b[0], b[1]])),
                5125 => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
                _ => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            });
        }
    }
    Ok(out)
}

fn add_mesh(
    doc: &Json,
    buffers: &[Vec<u8>],
    m: usize,
    world: &[f64; 16],
    out: &mut Mesh,
    colour: &mut Option<ColourScan>,
    vertex_colours: &mut Option<Vec<[u8; 3]>>,
) -> Result<(), MeshError> {
    let mat = doc
        .get("meshes")
        .map(Json::arr)
        .and_then(|a| a.get(m))
        .ok_or_else(|| err(format!("mesh {m}"), "does not exist"))?;
    // A mirroring transform turns counter-clockwise triangles clockwise: swap two corners back.
    let det = world[0] * (world[5] * world[10] - world[9] * world[6])
        - world[4] * (world[1] * world[10] - world[9] * world[2])
        + world[8] * (world[1] * world[6] - world[5] * world[2]);
    for (p, prim) in mat
        .get("primitives")
        .map(Json::arr)
        .unwrap_or(&[])
        .iter()
        .enumerate()
    {
        let at = format!("mesh {m} primitive {p}");
        let mode = index(prim, "mode", &at)?.unwrap_or(4);
        if !(4..=6).contains(&mode) {
            continue;
        }
        let attrs = prim
            .get("attributes")
            .ok_or_else(|| err(&at, "no attributes"))?;
        let pos_k = required(attrs, "POSITION", &at)?;
        let pos = read_accessor(doc, buffers, pos_k, 3, &[5126])?;
        let nverts = pos.len() / 3;
        let idx: Vec<u32> = match index(prim, "indices", &at)? {
            Some(k) => read_accessor(doc, buffers, k, 1, &[5121, 5123, 5125])?
                .into_iter()
                .map(|v| v as u32)
                .collect(),
            None => (0..nverts as u32).collect(),
        };
        if let Some(&bad) = idx.iter().find(|&&v| v as usize >= nverts) {
            return Err(err(
                &at,
                format!("vertex index {bad} but the primitive has {nverts} vertices"),
            ));
        }
        let base = out.positions.len();
        if base + nverts > MAX_OUTPUT || out.triangles.len() + idx.len() > MAX_OUTPUT {
            return Err(MeshError::TooLarge(format!(
                "the scene instantiates more than {MAX_OUTPUT} vertices or triangles"
            )));
        }
        // The base colour goes on while every primitive has texture coordinates into the same image.
        if let Some(scan) = colour.as_mut() {
            // A malformed colour part only loses the colour: the geometry is read as without it.
            let image = base_colour_image(doc, prim, &at).ok().flatten();
            let uv = match (image, index(attrs, "TEXCOORD_0", &at).ok().flatten()) {
                (Some(i), Some(k)) if scan.image.is_none_or(|j| j == i) => {
                    scan.image = Some(i);
                    read_accessor(doc, buffers, k, 2, &[5126]).ok()
                }
                _ => None,
            };
            match uv.filter(|uv| uv.len() == 2 * nverts) {
                Some(uv) => scan
                    .uvs
                    .extend(uv.chunks_exact(2).map(|t| [t[0], 1.0 - t[1]])),
                None => *colour = None,
            }
        }
        if let Some(vc) = vertex_colours.as_mut() {
            match primitive_colours(doc, buffers, attrs, &at, nverts) {
                Some(c) => vc.extend(c),
                None => *vertex_colours = None,
            }
        }
        out.positions.extend(pos.chunks_exact(3).map(|p| {
            std::array::from_fn(|r| {
                world[r] * p[0] + world[4 + r] * p[1] + world[8 + r] * p[2] + world[12 + r]
            })
        }));
        let mut push = |a: u32, b: u32, c: u32| {
            let (a, b, c) = (a + base as u32, b + base as u32, c + base as u32);
            out.triangles
                .push(if det < 0.0 { [a, c, b] } else { [a, b, c] });
        };
        match mode {
            4 => idx.chunks_exact(3).for_each(|t| push(t[0], t[1], t[2])),
            5 => {
                for i in 2..idx.len() {
                    if i % 2 == 0 {
                        push(idx[i - 2], idx[i - 1], idx[i]);
                    } else {
                        push(idx[i - 1], idx[i - 2], idx[i]);
                    }
                }
            }
            _ => {
                for i in 2..idx.len() {
                    push(idx[0], idx[i - 1], idx[i]);
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn no_files(uri: &str) -> Result<Vec<u8>, MeshError> {
        Err(err("uri", format!("no file {uri}")))
    }

    fn b64(data: &[u8]) -> String {
        const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        let mut s = String::new();
        for ch in data.chunks(3) {
            let v = (u32::from(ch[0]) << 16)
                | (u32::from(*ch.get(1).unwrap_or(&0)) << 8)
                | u32::from(*ch.get(2).unwrap_or(&0));
            for k in 0..4 {
                s.push(if k <= ch.len() {
                    A[(v >> (18 - 6 * k) & 63) as usize] as char
                } else {
                    '='
                });
            }
        }
        s
    }

    /// A tetrahedron as glTF JSON with an embedded buffer, instanced by `nodes`.
    fn tetra(nodes: &str, scene_nodes: &str) -> String {
        let mut bin = Vec::new();
        for p in [[0f32, 0., 0.], [1., 0., 0.], [0., 1., 0.], [0., 0., 1.]] {
            for c in p {
                bin.extend_from_slice(&c.to_le_bytes());
            }
        }
        for i in [0u16, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3] {
            bin.extend_from_slice(&i.to_le_bytes());
        }
        format!(
            r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":{scene_nodes}}}],"nodes":{nodes},
            "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1}}]}}],
            "accessors":[{{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3"}},
                         {{"bufferView":1,"componentType":5123,"count":12,"type":"SCALAR"}}],
            "bufferViews":[{{"buffer":0,"byteLength":48}},{{"buffer":0,"byteOffset":48,"byteLength":24}}],
            "buffers":[{{"byteLength":72,"uri":"data:application/octet-stream;base64,{}"}}]}}"#,
            b64(&bin)
        )
    }

    /// The tetrahedron with texture coordinates and a material whose base colour texture is an embedded image.
    fn textured_tetra(material: &str) -> String {
        let mut bin = Vec::new();
        for p in [[0f32, 0., 0.], [1., 0., 0.], [0., 1., 0.], [0., 0., 1.]] {
            for c in p {
                bin.extend_from_slice(&c.to_le_bytes());
            }
        }
        for i in [0u16, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3] {
            bin.extend_from_slice(&i.to_le_bytes());
        }
        for t in [[0f32, 0.], [1., 0.], [0., 1.], [0.5, 0.25]] {
            for c in t {
                bin.extend_from_slice(&c.to_le_bytes());
            }
        }
        bin.extend_from_slice(b"IMAGEBYTES");
        format!(
            r#"{{"asset":{{"version":"2.0"}},
            "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"TEXCOORD_0":2}},"indices":1{material}}}]}}],
            "materials":[{{"pbrMetallicRoughness":{{"baseColorTexture":{{"index":0}}}}}}],
            "textures":[{{"source":0}}],"images":[{{"bufferView":3,"mimeType":"image/png"}}],
            "accessors":[{{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3"}},
                         {{"bufferView":1,"componentType":5123,"count":12,"type":"SCALAR"}},
                         {{"bufferView":2,"componentType":5126,"count":4,"type":"VEC2"}}],
            "bufferViews":[{{"buffer":0,"byteLength":48}},{{"buffer":0,"byteOffset":48,"byteLength":24}},
                           {{"buffer":0,"byteOffset":72,"byteLength":32}},{{"buffer":0,"byteOffset":104,"byteLength":10}}],
            "buffers":[{{"byteLength":114,"uri":"data:application/octet-stream;base64,{}"}}]}}"#,
            b64(&bin)
        )
    }

    #[test]
    fn the_base_colour_texture_comes_with_its_coordinates() {
        let (mesh, colour) =
            read_gltf_coloured(textured_tetra(r#","material":0"#).as_bytes(), &mut no_files)
                .unwrap();
        let c = colour.expect("a base colour");
        assert_eq!(c.image, b"IMAGEBYTES");
        assert_eq!(c.mime_type.as_deref(), Some("image/png"));
        // One per vertex, v turned to OBJ's convention (0 at the image's bottom).
        assert_eq!(c.uvs, vec![[0.0, 1.0], [1.0, 1.0], [0.0, 0.0], [0.5, 0.75]]);
        assert_eq!(mesh.positions.len(), c.uvs.len());
        // No material: the mesh alone. A broken texture reference: the mesh still reads, without colour.
        let (plain, none) =
            read_gltf_coloured(textured_tetra("").as_bytes(), &mut no_files).unwrap();
        assert!(none.is_none());
        assert_eq!(plain, mesh);
        let broken = textured_tetra(r#","material":0"#)
            .replace(r#""textures":[{"source":0}]"#, r#""textures":[]"#);
        let (m, none) = read_gltf_coloured(broken.as_bytes(), &mut no_files).unwrap();
        assert!(none.is_none());
        assert_eq!(m, mesh);
    }

    #[test]
    fn vertex_colours_come_as_srgb_bytes() {
        // The tetrahedron with COLOR_0 as normalized RGBA bytes after its positions and indices.
        let base = tetra("[{\"mesh\":0}]", "[0]");
        let mut bin = Vec::new();
        for p in [[0f32, 0., 0.], [1., 0., 0.], [0., 1., 0.], [0., 0., 1.]] {
            for c in p {
                bin.extend_from_slice(&c.to_le_bytes());
            }
        }
        for i in [0u16, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3] {
            bin.extend_from_slice(&i.to_le_bytes());
        }
        bin.extend_from_slice(&[
            255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 55, 55, 55, 255,
        ]);
        let doc = base
            .replace(r#""attributes":{"POSITION":0}"#, r#""attributes":{"POSITION":0,"COLOR_0":2}"#)
            .replace(
                r#"{"bufferView":1,"componentType":5123,"count":12,"type":"SCALAR"}]"#,
                r#"{"bufferView":1,"componentType":5123,"count":12,"type":"SCALAR"},{"bufferView":2,"componentType":5121,"normalized":true,"count":4,"type":"VEC4"}]"#,
            )
            .replace(
                r#"{"buffer":0,"byteOffset":48,"byteLength":24}]"#,
                r#"{"buffer":0,"byteOffset":48,"byteLength":24},{"buffer":0,"byteOffset":72,"byteLength":16}]"#,
            );
        let doc = doc
            .split("data:application/octet-stream;base64,")
            .next()
            .unwrap()
            .to_string()
            + "data:application/octet-stream;base64,"
            + &b64(&bin)
            + "\"}]}";
        let doc = doc.replace(r#""byteLength":72,"#, r#""byteLength":88,"#);
        let c = vertex_colours(doc.as_bytes(), &mut no_files)
            .unwrap()
            .expect("colours");
        // Linear 55/255 is sRGB 0.501: 128.
        assert_eq!(
            c,
            vec![[255, 0, 0], [0, 255, 0], [0, 0, 255], [128, 128, 128]]
        );
        assert_eq!(
            vertex_colours(base.as_bytes(), &mut no_files).unwrap(),
            None
        );
    }

    #[test]
    fn node_transforms_apply_and_every_instance_is_read() {
        let json = tetra(
            r#"[{"children":[1,2]},{"mesh":0,"translation":[10,0,0]},{"mesh":0,"scale":[2,2,2],"rotation":[0,0,0.7071067811865476,0.7071067811865476]}]"#,
            "[0]",
        );
        let m = read_gltf(json.as_bytes(), &mut no_files).unwrap();
        assert_eq!(m.positions.len(), 8);
        assert_eq!(m.triangles.len(), 8);
        // The second instance is pushed last onto the stack and read first; find each by its translation.
        assert!(m.positions.contains(&[11.0, 0.0, 0.0]));
        let rotated = m
            .positions
            .iter()
            .find(|p| (p[1] - 2.0).abs() < 1e-9)
            .unwrap();
        assert!(
            rotated[0].abs() < 1e-9 && rotated[2].abs() < 1e-9,
            "{rotated:?}"
        );
        // Two closed tetrahedra: watertight, Euler characteristic 2 + 2.
        let t = crate::mesh::clean(&m).0.topology();
        assert!(t.is_watertight());
        assert_eq!(t.euler, 4);
    }

    #[test]
    fn a_mirroring_node_keeps_the_triangles_outward() {
        let plain = read_gltf(tetra(r#"[{"mesh":0}]"#, "[0]").as_bytes(), &mut no_files).unwrap();
        let mirrored = read_gltf(
            tetra(r#"[{"mesh":0,"scale":[-1,1,1]}]"#, "[0]").as_bytes(),
            &mut no_files,
        )
        .unwrap();
        let volume = |m: &Mesh| -> f64 {
            m.triangles
                .iter()
                .map(|t| {
                    let [a, b, c] = t.map(|v| m.positions[v as usize]);
                    a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                        + a[2] * (b[0] * c[1] - b[1] * c[0])
                })
                .sum()
        };
        assert!(volume(&plain) * volume(&mirrored) > 0.0);
    }

    #[test]
    fn malformed_files_get_an_error_naming_what_is_wrong() {
        let good = tetra(r#"[{"mesh":0}]"#, "[0]");
        for (bad, want) in [
            (good.replace("\"indices\":1", "\"indices\":7"), "accessor 7"),
            (good.replace("\"count\":12", "\"count\":13"), "do not fit"),
            (
                good.replace("\"nodes\":[0]", "\"nodes\":[5]"),
                "not one of the 1 nodes",
            ),
            (good.replace("\"POSITION\":0", "\"NORMAL\":0"), "POSITION"),
            (
                good.replace(
                    r#""asset""#,
                    r#""extensionsRequired":["KHR_draco_mesh_compression"],"asset""#,
                ),
                "KHR_draco_mesh_compression",
            ),
            (
                good.replace("\"byteLength\":72", "\"byteLength\":7200"),
                "holds 72 bytes",
            ),
            (good[..good.len() - 3].to_string(), "JSON"),
            ("[".repeat(100), "nested too deeply"),
            (
                good.replace(r#"{"mesh":0}"#, r#"{"mesh":0,"children":[0]}"#),
                "cycle",
            ),
        ] {
            let e = read_gltf(bad.as_bytes(), &mut no_files)
                .unwrap_err()
                .to_string();
            assert!(e.contains(want), "{want}: {e}");
        }
        let lines = good.replace("\"POSITION\":0}", "\"POSITION\":0},\"mode\":1");
        assert!(read_gltf(lines.as_bytes(), &mut no_files)
            .unwrap_err()
            .to_string()
            .contains("no triangle"));
    }

    #[test]
    fn json_strings_and_numbers_decode_as_the_standard_says() {
        let v = parse_json(br#" {"a":"\u00e9\ud83d\ude00\n","b":[-1.5e2,0,true,null]} "#).unwrap();
        assert_eq!(v.get("a").and_then(Json::str), Some("é😀\n"));
        assert_eq!(v.get("b").map(Json::arr).unwrap()[0], Json::Num(-150.0));
        for bad in [
            &b"{\"a\":1,}"[..],
            b"\"\\ud800\"",
            b"01x",
            b"{\"a\" 1}",
            b"1e999",
        ] {
            assert!(
                parse_json(bad).is_err(),
                "{:?}",
                String::from_utf8_lossy(bad)
            );
        }
    }

    /// gimcodec's own .glb output reads back as the surface it holds (a torus: genus 1, watertight once welded).
    #[cfg(feature = "gltf")]
    #[test]
    fn a_glb_written_by_the_exporter_reads_back() {
        let (image, sideband) = crate::analytic::Shape::Torus.geometry_image(33).unwrap();
        let level = crate::reconstruct::Surface::new(image, Some(sideband), None)
            .into_level(0)
            .unwrap();
        let glb = crate::export::Gltf::new(&level, None).unwrap().to_glb();
        let m = read_gltf(&glb, &mut no_files).unwrap();
        assert_eq!(m.triangles.len(), level.index_count() / 3);
        let (fixed, _) = crate::mesh::repair(&crate::mesh::clean(&m).0);
        let t = fixed.topology();
        assert!(t.is_watertight());
        assert_eq!(t.genus(), Some(1));
    }
}
