//! # gimcodec
//!
//! Geometry images (Gu, Gortler, Hoppe, SIGGRAPH 2002): a surface remeshed onto a completely regular n×n grid of
//! [x, y, z] samples, coded with an embedded CDF 9/7 wavelet coder into a `.gim` file, with the *topological
//! sideband* that lets a decoder fuse the cut so the mesh comes back crack-free.
//!
//! The pipeline, as the modules are laid out:
//!
//! - [`image`]: 12-bit sample grids and the world frame;
//! - [`wavelet`] → [`coder`] (bit-plane quantization and context modelling) → [`entropy`] (range coder);
//! - [`sideband`]: cut-path labels and lengths; [`container`]: chunks, headers and CRCs;
//! - [`codec`]: whole files, [`encode`] and [`decode`];
//! - [`fuse`] and [`remesh`]: crack-free reconstruction; [`mesh_io`]: OBJ and PLY output;
//! - [`analytic`]: built-in test surfaces with exact sidebands.
//!
//! ```
//! use gimcodec::{analytic::Surface, codec::{decode, encode, DecodeOptions, EncodeInput, EncodeOptions, Rate}};
//!
//! let (image, sideband) = Surface::Torus.geometry_image(65)?;
//! let input = EncodeInput { sideband: Some(&sideband), ..EncodeInput::new(&image) };
//! let bytes = encode(&input, &EncodeOptions { rate: Rate::Bytes(2000), ..Default::default() })?;
//! assert!(bytes.len() <= 2000 && bytes.len() >= 1980);
//!
//! let decoded = decode(&bytes, &DecodeOptions::default())?;
//! let sideband = decoded.sideband.as_ref().unwrap();
//! let fused = gimcodec::fuse::fuse(65, &decoded.image.positions(), sideband, true);
//! let mesh = gimcodec::remesh::remesh(65, &fused, Some(&sideband.fuse_map()));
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
pub use decode::{Decoder, Status, Surface};
pub use error::{Error, FormatError, Result};
pub use image::{Frame, GeometryImage, SampleGrid};
pub use sideband::Sideband;
