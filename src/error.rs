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
    /// A `.gim` file of another format version (version 1 was written by gimcodec 0.1).
    Version(u8),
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
            FormatError::Version(1) => write!(
                f,
                "a .gim file of format version 1 (gimcodec 0.1); this decoder reads version {}: decode it with \
                 gimcodec 0.1 (to .exr, which keeps the sideband) and encode that again",
                crate::container::header::FORMAT_VERSION
            ),
            FormatError::Version(v) => write!(
                f,
                "a .gim file of format version {v}; this decoder reads version {}",
                crate::container::header::FORMAT_VERSION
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
    /// The caller asked for something impossible (bad option, image of the wrong shape, budget too small).
    Parameter(String),
    /// The input is valid but larger than the configured limits allow.
    LimitsExceeded(String),
    /// An input mesh is malformed or not a connected orientable 2-manifold.
    #[cfg(feature = "convert")]
    Mesh(crate::mesh::MeshError),
}

/// A copy, for callers that keep an error (a sticky decoder): an I/O error is copied as its kind and message.
impl Clone for Error {
    fn clone(&self) -> Self {
        match self {
            Error::Io(e) => Error::Io(std::io::Error::new(e.kind(), e.to_string())),
            Error::Format(e) => Error::Format(e.clone()),
            Error::Parameter(s) => Error::Parameter(s.clone()),
            Error::LimitsExceeded(s) => Error::LimitsExceeded(s.clone()),
            #[cfg(feature = "convert")]
            Error::Mesh(e) => Error::Mesh(e.clone()),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Io(e) => write!(f, "I/O error: {e}"),
            Error::Format(e) => e.fmt(f),
            Error::Parameter(s) => write!(f, "invalid parameter: {s}"),
            Error::LimitsExceeded(s) => write!(f, "limit exceeded: {s}"),
            #[cfg(feature = "convert")]
            Error::Mesh(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Io(e) => Some(e),
            _ => None,
        }
    }
}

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
