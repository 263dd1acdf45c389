//! CRC-32 (ISO-HDLC: reflected, polynomial 0xEDB88320, the one of PNG and zlib) for chunk checksums and conformance
//! hashes. Natively crc32fast (SIMD); on WebAssembly a byte-wise table of 1 KB, because crc32fast's slice-by-16
//! tables are 16 KB of data, a tenth of the decoder module, for files that are a few kilobytes long.

/// The running CRC of data fed in pieces.
#[derive(Clone, Default)]
pub struct Crc32 {
    #[cfg(not(target_family = "wasm"))]
    inner: crc32fast::Hasher,
    #[cfg(target_family = "wasm")]
    inner: compact::Crc,
}

impl Crc32 {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn update(&mut self, data: &[u8]) {
        self.inner.update(data);
    }

    pub fn finalize(self) -> u32 {
        self.inner.finalize()
    }
}

/// The CRC-32 of `data`.
pub fn crc32(data: &[u8]) -> u32 {
    let mut c = Crc32::new();
    c.update(data);
    c.finalize()
}

#[cfg_attr(not(any(test, target_family = "wasm")), allow(dead_code))]
mod compact {
    const TABLE: [u32; 256] = {
        let mut t = [0u32; 256];
        let mut i = 0;
        while i < 256 {
            let mut c = i as u32;
            let mut k = 0;
            while k < 8 {
                c = if c & 1 != 0 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
                k += 1;
            }
            t[i] = c;
            i += 1;
        }
        t
    };

    #[derive(Clone)]
    pub struct Crc(u32);

    impl Default for Crc {
        fn default() -> Self {
            Crc(!0)
        }
    }

    impl Crc {
        pub fn update(&mut self, data: &[u8]) {
            for &b in data {
                self.0 = TABLE[((self.0 ^ u32::from(b)) & 0xFF) as usize] ^ (self.0 >> 8);
            }
        }

        pub fn finalize(self) -> u32 {
            !self.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_compact_table_gives_the_check_value_and_agrees_with_the_native_crc() {
        let mut c = compact::Crc::default();
        c.update(b"123456789");
        assert_eq!(c.finalize(), 0xCBF4_3926);
        let data: Vec<u8> = (0..10_000u32)
            .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8)
            .collect();
        for split in [0, 1, 17, 4096, 9999] {
            let mut a = compact::Crc::default();
            a.update(&data[..split]);
            a.update(&data[split..]);
            assert_eq!(a.finalize(), crc32(&data), "split at {split}");
        }
    }
}
