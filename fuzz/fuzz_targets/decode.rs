#![no_main]
//! Any bytes: decoding returns an image or an error, never a panic, with tight limits against huge allocations.

use gimcodec::codec::{decode, DecodeOptions};
use gimcodec::container::Limits;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let opts = DecodeOptions { limits: Limits { max_n: 1025, max_alloc: 64 << 20 }, ..Default::default() };
    let _ = decode(data, &opts);
});
