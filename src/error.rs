//! Typed errors of the library, sorted by who is to blame (as image-png does): the file, the caller, or a limit.

use std::fmt;

/// What is wrong with a `.gim` file. Each variant names the part of the format that broke, so a user can tell a
/// damaged download (`Crc`, `Truncated`) from a file written by a newer or broken encoder (`UnknownCritical`,
/// `Header`, `Sideband`, `Stream`).
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum FormatError {
    /// The first bytes are not the `.gim` signature.
    Signature,
    /// A `.gim` file of another format version (version 1 was written by gimcodec 0.1) than the one this decoder
    /// reads.
    Version { found: u8, supported: u8 },
    /// The file ends before something that must be complete.
    Truncated { what: &'static str },
    /// A chunk's stored CRC-32 does not match its contents.
    Crc { chunk: String },
    /// A critical chunk type this decoder does not know.
    UnknownCritical { chunk: String },
    /// Chunks are missing, repeated or out of order.
    ChunkOrder(String),
    /// A chunk length is over the format's limit or runs past the end of the file.
    ChunkLength { chunk: String, length: u64 },
    /// A header field is out of its valid range.
    Header(String),
    /// The topological sideband is malformed or inconsistent.
    Sideband(String),
    /// The coded stream is inconsistent (too many decisions, empty segment, ...).
    Stream(String),
    /// Bytes after the `END` chunk.
    TrailingData,
}

impl fmt::Display for FormatError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FormatError::Signature => write!(f, "not a .gim file (bad signature)"),
            FormatError::Version {
                found: 1,
                supported,
            } => write!(
                f,
                "a .gim file of format version 1 (gimcodec 0.1); this decoder reads versions 3 to {supported}: \
                 decode it with gimcodec 0.1 (to .exr, which keeps the sideband) and encode that again",
            ),
            FormatError::Version {
                found: 2,
                supported,
            } => write!(
                f,
                "a .gim file of format version 2 (gimcodec 0.2, one pass per bit plane); this decoder reads \
                 versions 3 to {supported}: decode it with gimcodec 0.2 (to .exr, which keeps the sideband) and encode that again",
            ),
            FormatError::Version { found, supported } => write!(
                f,
                "a .gim file of format version {found}; this decoder reads versions 3 to {supported}",
            ),
            FormatError::Truncated { what } => {
                write!(f, "file is truncated: it ends inside {what}")
            }
            FormatError::Crc { chunk } => {
                write!(f, "CRC mismatch in chunk {chunk}: the file is corrupt")
            }
            FormatError::UnknownCritical { chunk } => {
                write!(
                    f,
                    "unknown critical chunk {chunk} (written by a newer encoder?)"
                )
            }
            FormatError::ChunkOrder(s) => write!(f, "bad chunk order: {s}"),
            FormatError::ChunkLength { chunk, length } => {
                write!(
                    f,
                    "chunk {chunk} claims {length} bytes, more than the file or the format allows"
                )
            }
            FormatError::Header(s) => write!(f, "bad header: {s}"),
            FormatError::Sideband(s) => write!(f, "bad topological sideband: {s}"),
            FormatError::Stream(s) => write!(f, "bad coded stream: {s}"),
            FormatError::TrailingData => write!(f, "data after the END chunk"),
        }
    }
}

impl std::error::Error for FormatError {}

/// Every error the library returns.
#[derive(Debug)]
#[non_exhaustive]
pub enum Error {
    /// Reading or writing failed; may succeed if retried.
    Io(std::io::Error),
    /// The input file is malformed.
    Format(FormatError),
    /// The caller asked for something impossible: a bad option, an image of the wrong shape.
    Parameter(String),
    /// A byte budget below the smallest file these options can make (its fixed part and one coded decision).
    BudgetTooSmall { budget: usize, min: usize },
    /// The input is valid but larger than the configured limits allow.
    LimitsExceeded(String),
    /// An input mesh is malformed or not a connected orientable 2-manifold.
    Mesh(MeshError),
    /// A valid mesh the converter could not turn into a geometry image.
    Convert(ConvertError),
    /// A picture file (PNG, OpenEXR) cannot be written, or read as a geometry image.
    Picture(String),
}

/// Why the converter failed on a mesh it accepted: not the caller's fault and not the disk's, but a limit of the
/// algorithms (worth reporting with the mesh).
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum ConvertError {
    /// The cut does not open the surface into a disk.
    Cut(String),
    /// The cut's boundary cannot be laid onto the square's border.
    Boundary(String),
    /// A parametrization solve failed (a singular or indefinite system).
    Solver(String),
    /// The parametrization folds over itself: triangles flipped in the square.
    Flipped { triangles: usize },
}

impl fmt::Display for ConvertError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ConvertError::Cut(s) => write!(f, "cannot cut the surface open into a disk: {s}"),
            ConvertError::Boundary(s) => write!(f, "cannot map the cut onto the square: {s}"),
            ConvertError::Solver(s) => write!(f, "the parametrization solve failed: {s}"),
            ConvertError::Flipped { triangles } => {
                write!(f, "the parametrization has {triangles} flipped triangles")
            }
        }
    }
}

impl std::error::Error for ConvertError {}

impl From<ConvertError> for Error {
    fn from(e: ConvertError) -> Self {
        Error::Convert(e)
    }
}

/// A copy, for callers that keep an error: an I/O error is copied as its kind and message.
impl Clone for Error {
    fn clone(&self) -> Self {
        match self {
            Error::Io(e) => Error::Io(std::io::Error::new(e.kind(), e.to_string())),
            _ => self.copy_without_io_message(),
        }
    }
}

impl Error {
    /// A copy for the sticky decoder, which reads no I/O: an I/O error keeps only its kind. Unlike `clone`, it does
    /// not link io::Error's message boxing, whose string formatting (with its Unicode tables) was 2 KB of the
    /// WebAssembly decoder.
    pub(crate) fn copy_without_io_message(&self) -> Self {
        match self {
            Error::Io(e) => Error::Io(e.kind().into()),
            Error::Format(e) => Error::Format(e.clone()),
            Error::Parameter(s) => Error::Parameter(s.clone()),
            Error::BudgetTooSmall { budget, min } => Error::BudgetTooSmall {
                budget: *budget,
                min: *min,
            },
            Error::LimitsExceeded(s) => Error::LimitsExceeded(s.clone()),
            Error::Mesh(e) => Error::Mesh(e.clone()),
            Error::Convert(e) => Error::Convert(e.clone()),
            Error::Picture(s) => Error::Picture(s.clone()),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Io(e) => write!(f, "I/O error: {e}"),
            Error::Format(e) => e.fmt(f),
            Error::Parameter(s) => write!(f, "invalid parameter: {s}"),
            Error::BudgetTooSmall { budget, min } => write!(
                f,
                "a budget of {budget} bytes is below the {min} bytes that headers, sideband and one segment need"
            ),
            Error::LimitsExceeded(s) => write!(f, "limit exceeded: {s}"),
            Error::Mesh(e) => e.fmt(f),
            Error::Convert(e) => e.fmt(f),
            Error::Picture(s) => s.fmt(f),
        }
    }
}

/// No source: each variant's message already says everything (an I/O error's cause printed again by a chain of
/// sources would read "No such file or directory: No such file or directory").
impl std::error::Error for Error {}

impl From<std::io::Error> for Error {
    fn from(e: std::io::Error) -> Self {
        Error::Io(e)
    }
}

impl From<FormatError> for Error {
    fn from(e: FormatError) -> Self {
        Error::Format(e)
    }
}

pub type Result<T> = std::result::Result<T, Error>;

pub(crate) fn param<T>(msg: impl Into<String>) -> Result<T> {
    Err(Error::Parameter(msg.into()))
}

/// What is wrong with an input mesh. Each variant names the problem, how many elements have it and the first one,
/// so the user can find it in a mesh editor.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum MeshError {
    /// The file cannot be parsed; `at` says where (line or byte offset) when the parser knows.
    Parse {
        format: &'static str,
        at: Option<String>,
        msg: String,
    },
    /// The file is larger than the limits allow (counts in a header, or the data itself).
    TooLarge(String),
    /// No triangles are left after cleaning.
    Empty,
    /// A vertex has a NaN or infinite coordinate.
    NonFinite { count: usize, first_vertex: usize },
    /// Edges shared by more than two triangles.
    NonManifoldEdge {
        count: usize,
        first_edge: (u32, u32),
    },
    /// Vertices whose triangles form more than one fan (a pinch, like two cones touching at their tips).
    NonManifoldVertex { count: usize, first_vertex: u32 },
    /// No consistent orientation exists (a Möbius strip or Klein bottle).
    NonOrientable { first_face: usize },
    /// More than one connected component (use `largest_component` to keep the largest).
    Components { count: usize, sizes: Vec<usize> },
}

impl fmt::Display for MeshError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MeshError::Parse { format, at: Some(at), msg } => write!(f, "cannot parse {format} at {at}: {msg}"),
            MeshError::Parse { format, at: None, msg } => write!(f, "cannot parse {format}: {msg}"),
            MeshError::TooLarge(s) => write!(f, "mesh too large: {s}"),
            MeshError::Empty => write!(f, "the mesh has no triangles left after dropping degenerate faces"),
            MeshError::NonFinite { count, first_vertex } => {
                write!(f, "{count} vertices have NaN or infinite coordinates (first: vertex {first_vertex})")
            }
            MeshError::NonManifoldEdge { count, first_edge } => write!(
                f,
                "not edge-manifold: {count} edges are shared by more than two triangles (first: edge {}–{})",
                first_edge.0, first_edge.1
            ),
            MeshError::NonManifoldVertex { count, first_vertex } => write!(
                f,
                "not vertex-manifold: {count} {} where separate fans of triangles meet (first: vertex {first_vertex})",
                if *count == 1 { "vertex is a pinch point" } else { "vertices are pinch points" }
            ),
            MeshError::NonOrientable { first_face } => {
                write!(f, "not orientable: no consistent winding exists (the conflict shows at triangle {first_face})")
            }
            MeshError::Components { count, sizes } => write!(
                f,
                "{count} connected components (triangles: {}); a geometry image holds one: pass --largest-component to keep the largest",
                sizes.iter().take(8).map(|s| s.to_string()).collect::<Vec<_>>().join(", ")
            ),
        }
    }
}

impl std::error::Error for MeshError {}

impl From<MeshError> for Error {
    fn from(e: MeshError) -> Self {
        Error::Mesh(e)
    }
}

/// A float in a message, written to six significant digits without core's float formatting: its shortest-round-trip
/// algorithms and tables would be a tenth of the WebAssembly decoder, for values that only ever appear in the error
/// message of a malformed file.
#[derive(Debug, Clone, Copy)]
pub struct Num(pub f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        if v.is_nan() {
            return f.write_str("NaN");
        }
        if v.is_infinite() {
            return f.write_str(if v > 0.0 { "inf" } else { "-inf" });
        }
        if v == 0.0 {
            return f.write_str("0");
        }
        if v < 0.0 {
            f.write_str("-")?;
        }
        // |v| = a · 10^e10 with a in [10^5, 10^6): six digits. Each loop runs at most ~330 times.
        let (mut a, mut e10) = (v.abs(), 0i32);
        while a >= 1e6 {
            a /= 10.0;
            e10 += 1;
        }
        while a < 1e5 {
            a *= 10.0;
            e10 -= 1;
        }
        let mut digits = (a + 0.5) as u64;
        if digits >= 1_000_000 {
            digits /= 10;
            e10 += 1;
        }
        let s = digits.to_string();
        // Digits before the decimal point.
        let k = 6 + e10;
        let trim = |t: &str| t.trim_end_matches('0').to_string();
        if (-5..=0).contains(&k) {
            write!(f, "0.{}{}", "0".repeat((-k) as usize), trim(&s))
        } else if (1..6).contains(&k) {
            let frac = trim(&s[k as usize..]);
            let dot = if frac.is_empty() { "" } else { "." };
            write!(f, "{}{dot}{frac}", &s[..k as usize])
        } else if (6..=9).contains(&k) {
            write!(f, "{s}{}", "0".repeat(k as usize - 6))
        } else {
            let frac = trim(&s[1..]);
            let dot = if frac.is_empty() { "" } else { "." };
            write!(f, "{}{dot}{frac}e{}", &s[..1], k - 1)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Num;

    #[test]
    fn num_writes_six_significant_digits_like_display_for_short_values() {
        for (v, s) in [
            (0.0625, "0.0625"),
            (1.0, "1"),
            (-2.5, "-2.5"),
            (123456.0, "123456"),
            (1234567.0, "1234570"),
            (0.048621177673339844, "0.0486212"),
            (1e-20, "1e-20"),
            (6.02e23, "6.02e23"),
            (0.0, "0"),
            (f64::NAN, "NaN"),
            (f64::NEG_INFINITY, "-inf"),
            (f64::MAX, "1.79769e308"),
            (f64::MIN_POSITIVE, "2.22507e-308"),
        ] {
            assert_eq!(Num(v).to_string(), s, "{v:e}");
        }
    }
}
