//! # gimcodec
//!
//! Geometry images (Gu, Gortler, Hoppe, SIGGRAPH 2002): a surface remeshed onto a completely regular n×n grid of
//! [x, y, z] samples, coded with an embedded CDF 9/7 wavelet coder into a `.gim` file, with the *topological
//! sideband* that lets a decoder fuse the cut so the mesh comes back crack-free.
//!
//! The pipeline, as the modules are laid out (data flows along the arrows; which module may import which is the
//! layer table of the README, which `tests/layers.rs` checks — no circles, nothing imports upward):
//!
//! - on the way in: [`mesh`] (the [`Mesh`] type; reading and checking meshes with feature `convert`) →
//!   `convert` (cut → square parametrization → geometry image) → [`image`] (12-bit sample grids, the world frame)
//!   → `wavelet` → `coder` (bit-plane quantization, context modelling) → `entropy` (range coder) →
//!   [`container`] (chunks, headers, CRCs); [`encode`](mod@encode) drives it: [`Encoder`], [`encode()`];
//! - on the way out: [`container`] → [`decode`](mod@decode) (the incremental [`Decoder`], [`decode()`]) →
//!   [`reconstruct`] (fusing, remeshing, [`Surface`] with mip levels and engine buffers) → [`export`] (OBJ, PLY,
//!   glTF);
//! - foundations both ways use: [`stream`] (what a coded stream is), [`sideband`] (cut-path labels and lengths),
//!   [`limits`], [`error`];
//! - beside the pipeline: [`metric`] (the paper's PSNR), [`render`], [`analytic`] (built-in test surfaces with exact
//!   sidebands).
//!
//! A streaming client: the file arrives in packets, each complete segment gives a better surface, and the engine
//! buffers are refilled without allocating.
//!
//! ```
//! use gimcodec::analytic::Shape;
//! use gimcodec::{Decoder, EncodeInput, EncodeOptions, Encoder, MeshBuffers, Rate, Status};
//!
//! let (image, sideband) = Shape::Sphere.geometry_image(129)?;
//! let mut opts = EncodeOptions::at(Rate::Bytes(6000));
//! opts.coder.segment_bytes = 1024; // a better image every KB
//! let input = EncodeInput { sideband: Some(&sideband), ..EncodeInput::new(&image) };
//! let file = Encoder::new(opts)?.encode(&input)?;
//!
//! let mut decoder = Decoder::new(Default::default());
//! let mut buffers = MeshBuffers::default();
//! let mut stages = 0;
//! for packet in file.chunks(500) {
//!     if decoder.feed(packet)? == Status::BetterImage {
//!         let surface = decoder.current()?.expect("the header came first");
//!         surface.level(0)?.fill(&mut buffers); // upload buffers.positions, .texcoords, .indices
//!         stages += 1;
//!     }
//! }
//! assert!(decoder.is_complete() && stages >= 4);
//! let surface = decoder.current()?.unwrap();
//! for k in 0..surface.level_count() {
//!     let topo = surface.level(k)?.mesh().topology();
//!     assert!(topo.is_watertight() && topo.genus() == Some(0));
//! }
//! # Ok::<(), gimcodec::Error>(())
//! ```
//!
//! All at once, from any prefix of a file:
//!
//! ```
//! use gimcodec::analytic::Shape;
//! use gimcodec::{decode, encode, DecodeOptions, EncodeInput, EncodeOptions, Rate};
//!
//! let (image, sideband) = Shape::Torus.geometry_image(65)?;
//! let input = EncodeInput { sideband: Some(&sideband), ..EncodeInput::new(&image) };
//! let bytes = encode(&input, &EncodeOptions::at(Rate::Bytes(2000)))?;
//! assert!(bytes.len() <= 2000 && bytes.len() >= 1980);
//!
//! let decoded = decode(&bytes[..1500], &DecodeOptions::default())?;
//! assert!(decoded.truncated);
//! let mesh = decoded.surface(true).level(0)?.mesh();
//! let topo = mesh.topology();
//! assert!(topo.is_watertight());
//! assert_eq!(topo.genus(), Some(1));
//! # Ok::<(), gimcodec::Error>(())
//! ```
#![forbid(unsafe_code)]

/// Builder-style setters for the `#[non_exhaustive]` options structs: `with_field(value)` returns the options with
/// that field set, so callers outside the crate write `Options::default().with_x(..)` and new fields can be added
/// without breaking them.
macro_rules! with_setters {
    ($t:ty { $($setter:ident => $field:ident: $ty:ty),* $(,)? }) => {
        impl $t {
            $(
                #[doc = concat!("These options with `", stringify!($field), "` set.")]
                #[must_use]
                pub fn $setter(mut self, value: $ty) -> Self {
                    self.$field = value;
                    self
                }
            )*
        }
    };
}

pub mod analytic;
mod coder;
pub mod container;
#[cfg(feature = "convert")]
pub mod convert;
mod crc;
pub mod decode;
pub mod encode;
// Kernels, public only to the benches (feature `benchmarks`, as image-png does).
#[cfg(feature = "benchmarks")]
pub mod entropy;
#[cfg(not(feature = "benchmarks"))]
mod entropy;
pub mod error;
pub mod evaluate;
pub mod export;
pub mod image;
pub mod limits;
pub mod mesh;
pub mod metric;
pub mod reconstruct;
pub mod render;
pub mod sideband;
pub mod stream;
#[cfg(feature = "benchmarks")]
pub mod wavelet;
#[cfg(not(feature = "benchmarks"))]
mod wavelet;

pub use decode::{decode, DecodeOptions, Decoded, DecodedChart, Decoder, Status};
pub use encode::{
    encode, encode_and_reconstruct, ChartInput, CoderOptions, EncodeInput, EncodeOptions,
    EncodedFile, Encoder, Rate,
};
pub use error::{Error, FormatError, Result};
pub use image::{Frame, GeometryImage, SampleGrid};
pub use limits::Limits;
pub use mesh::Mesh;
pub use reconstruct::{Level, MeshBuffers, RenderBuffers, Surface};
pub use sideband::Sideband;
