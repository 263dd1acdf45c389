//! Entropy coding: a binary range coder (`spec/gim.md` §7.1) and adaptive binary models (§7.2).

mod model;
mod range;

pub use model::BitModel;
pub use range::{RangeDecoder, RangeEncoder};
