#![no_main]
//! Any bytes as a sideband for a small grid: unpack validates or errors; a valid one packs back to the same bytes.

use gimcodec::Sideband;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if data.is_empty() {
        return;
    }
    let n = 2 + usize::from(data[0]) * 4;
    if let Ok(s) = Sideband::unpack(&data[1..], n) {
        assert_eq!(s.pack(), &data[1..]);
        let _ = s.classes();
    }
});
