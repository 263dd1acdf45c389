//! # gimcodec
//!
//! Geometry images (Gu, Gortler, Hoppe, SIGGRAPH 2002): a surface remeshed onto a completely regular n×n grid of
//! [x, y, z] samples, coded with an embedded CDF 9/7 wavelet coder into a `.gim` file, with the *topological
//! sideband* that lets a decoder fuse the cut so the mesh comes back crack-free.
//!
//! The pipeline, as the modules are laid out:
//!
//! - `convert` (feature `convert`): a triangle mesh of any genus → cut → square parametrization → geometry image;
//! - [`image`]: 12-bit sample grids and the world frame;
//! - [`wavelet`] → [`coder`] (bit-plane quantization and context modelling) → [`entropy`] (range coder);
//! - [`sideband`]: cut-path labels and lengths; [`container`]: chunks, headers and CRCs;
//! - [`codec`]: whole files, [`encode`], [`Encoder`] and [`decode()`];
//! - [`decode`](mod@decode): the incremental [`Decoder`], [`Surface`] with mip levels and engine buffers, glTF;
//! - [`fuse`] and [`remesh`]: crack-free reconstruction; [`mesh_io`]: OBJ and PLY output;
//! - [`metric`]: the paper's PSNR; [`analytic`]: built-in test surfaces with exact sidebands.
//!
//! A streaming client: the file arrives in packets, each complete segment gives a better surface, and the engine
//! buffers are refilled without allocating.
//!
//! ```
//! use gimcodec::analytic::Surface as Analytic;
//! use gimcodec::{Decoder, EncodeInput, EncodeOptions, Encoder, MeshBuffers, Rate, Status};
//!
//! let (image, sideband) = Analytic::Sphere.geometry_image(129)?;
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
//! use gimcodec::analytic::Surface as Analytic;
//! use gimcodec::{decode, encode, DecodeOptions, EncodeInput, EncodeOptions, Rate};
//!
//! let (image, sideband) = Analytic::Torus.geometry_image(65)?;
//! let input = EncodeInput { sideband: Some(&sideband), ..EncodeInput::new(&image) };
//! let bytes = encode(&input, &EncodeOptions::at(Rate::Bytes(2000)))?;
//! assert!(bytes.len() <= 2000 && bytes.len() >= 1980);
//!
//! let decoded = decode(&bytes[..1500], &DecodeOptions::default())?;
//! assert!(decoded.truncated);
//! let mesh = gimcodec::Surface::new(&decoded).level(0)?.mesh();
//! let topo = mesh.topology();
//! assert!(topo.is_watertight());
//! assert_eq!(topo.genus(), Some(1));
//! # Ok::<(), gimcodec::Error>(())
//! ```
#![forbid(unsafe_code)]

pub mod analytic;
pub mod codec;
pub mod coder;
pub mod container;
#[cfg(feature = "convert")]
pub mod convert;
pub mod decode;
pub mod entropy;
pub mod error;
pub mod fuse;
pub mod image;
#[cfg(feature = "convert")]
pub mod mesh;
pub mod mesh_io;
pub mod metric;
pub mod remesh;
pub mod render;
pub mod sideband;
pub mod wavelet;

pub use codec::{
    decode, encode, DecodeOptions, Decoded, EncodeInput, EncodeOptions, Encoder, Rate,
};
pub use decode::{Decoder, Level, MeshBuffers, Status, Surface};
pub use error::{Error, FormatError, Result};
pub use image::{Frame, GeometryImage, SampleGrid};
pub use sideband::Sideband;
