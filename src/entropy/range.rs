//! The LZMA-style binary range coder of `spec/gim.md` §7.1, without LZMA's always-zero first byte.

const TOP: u32 = 1 << 24;

#[derive(Debug, Clone, Copy)]
pub struct Checkpoint {
    low: u64,
    range: u32,
    cache: u8,
    pending: u64,
    first: bool,
    len: usize,
}

#[derive(Debug)]
pub struct RangeEncoder {
    low: u64,
    range: u32,
    cache: u8,
    pending: u64,
    first: bool,
    out: Vec<u8>,
}

impl Default for RangeEncoder {
    fn default() -> Self {
        Self::new()
    }
}

impl RangeEncoder {
    pub fn new() -> Self {
        RangeEncoder {
            low: 0,
            range: u32::MAX,
            cache: 0,
            pending: 1,
            first: true,
            out: Vec::new(),
        }
    }

    /// Codes `bit` with probability `p1`/65536 of a 1.
    #[inline]
    pub fn encode(&mut self, bit: bool, p1: u32) {
        debug_assert!((1..=65535).contains(&p1));
        let bound = (self.range >> 16) * p1;
        if bit {
            self.range = bound;
        } else {
            self.low += u64::from(bound);
            self.range -= bound;
        }
        while self.range < TOP {
            self.range <<= 8;
            self.shift_low();
        }
    }

    fn shift_low(&mut self) {
        if self.low < 0xFF00_0000 || self.low >= 1 << 32 {
            let carry = (self.low >> 32) as u8;
            if !self.first {
                self.out.push(self.cache.wrapping_add(carry));
            }
            self.first = false;
            for _ in 1..self.pending {
                self.out.push(0xFFu8.wrapping_add(carry));
            }
            self.pending = 0;
            self.cache = ((self.low >> 24) & 0xFF) as u8;
        }
        self.pending += 1;
        self.low = (self.low & 0x00FF_FFFF) << 8;
    }

    /// State to return to with `rollback`: the bytes already written are final, so their count is enough.
    #[inline]
    pub fn checkpoint(&self) -> Checkpoint {
        Checkpoint {
            low: self.low,
            range: self.range,
            cache: self.cache,
            pending: self.pending,
            first: self.first,
            len: self.out.len(),
        }
    }

    #[inline]
    pub fn rollback(&mut self, c: Checkpoint) {
        self.low = c.low;
        self.range = c.range;
        self.cache = c.cache;
        self.pending = c.pending;
        self.first = c.first;
        self.out.truncate(c.len);
    }

    /// Bytes the segment would hold if it were flushed now.
    #[inline]
    pub fn flushed_len(&self) -> usize {
        // Flushing emits the cache (unless it is the dropped first byte), the pending 0xFF run and four bytes of low.
        self.out.len() + self.pending as usize + 4 - usize::from(self.first)
    }

    pub fn finish(mut self) -> Vec<u8> {
        for _ in 0..5 {
            self.shift_low();
        }
        self.out
    }
}

/// Decoder over one segment's payload. In prefix mode it reports exhaustion instead of inventing bytes.
#[derive(Debug)]
pub struct RangeDecoder<'a> {
    data: &'a [u8],
    pos: usize,
    range: u32,
    code: u32,
}

impl<'a> RangeDecoder<'a> {
    pub fn new(data: &'a [u8]) -> Self {
        let mut d = RangeDecoder {
            data,
            pos: 0,
            range: u32::MAX,
            code: 0,
        };
        for _ in 0..4 {
            d.code = (d.code << 8) | u32::from(d.next_byte());
        }
        d
    }

    #[inline]
    fn next_byte(&mut self) -> u8 {
        let b = self.data.get(self.pos).copied().unwrap_or(0);
        self.pos += 1;
        b
    }

    /// True while every byte taken into the code register was really present: only then is the next decision
    /// exactly the one the encoder wrote (the register is a prefix of the true code value).
    #[inline]
    pub fn all_bytes_real(&self) -> bool {
        self.pos <= self.data.len()
    }

    #[inline]
    pub fn decode(&mut self, p1: u32) -> bool {
        let bound = (self.range >> 16) * p1;
        let bit = if self.code < bound {
            self.range = bound;
            true
        } else {
            self.code -= bound;
            self.range -= bound;
            false
        };
        while self.range < TOP {
            self.range <<= 8;
            self.code = (self.code << 8) | u32::from(self.next_byte());
        }
        bit
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::entropy::BitModel;

    fn lcg(seed: &mut u64) -> u32 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*seed >> 33) as u32
    }

    #[test]
    fn round_trip_with_extreme_and_adaptive_probabilities() {
        let mut seed = 7;
        let mut bits = Vec::new();
        for i in 0..200_000 {
            let skew = [1u32, 2, 10, 100, 32768, 65500, 65535][i % 7];
            let p1 = skew;
            let bit = (lcg(&mut seed) % 65536) < p1;
            bits.push((bit, p1));
        }
        let mut enc = RangeEncoder::new();
        for &(b, p) in &bits {
            enc.encode(b, p);
        }
        let predicted = enc.flushed_len();
        let out = enc.finish();
        assert_eq!(predicted, out.len());
        let mut dec = RangeDecoder::new(&out);
        for &(b, p) in &bits {
            assert_eq!(dec.decode(p), b);
        }
        // Adaptive models on a stationary skewed source compress close to its entropy (the fast half of the model
        // costs a few percent here and wins on real, non-stationary coefficient data).
        let mut m = BitModel::default();
        let mut enc = RangeEncoder::new();
        let n = 100_000;
        for _ in 0..n {
            let b = lcg(&mut seed) % 100 < 5;
            enc.encode(b, m.p1());
            m.update(b);
        }
        let bytes = enc.finish().len() as f64;
        let entropy = -(0.05f64 * 0.05f64.log2() + 0.95 * 0.95f64.log2()) * n as f64 / 8.0;
        assert!(bytes < entropy * 1.08, "{bytes} bytes vs entropy {entropy}");
    }

    #[test]
    fn every_prefix_decodes_exact_decisions_while_bytes_are_real() {
        let mut seed = 99;
        let mut models = [BitModel::default(); 4];
        let bits: Vec<(usize, bool)> = (0..5000)
            .map(|i| (i % 4, lcg(&mut seed) % 7 < (i % 4) as u32 + 1))
            .collect();
        let mut enc = RangeEncoder::new();
        for &(c, b) in &bits {
            enc.encode(b, models[c].p1());
            models[c].update(b);
        }
        let out = enc.finish();
        let mut last = 0;
        for cut in 0..=out.len() {
            let mut models = [BitModel::default(); 4];
            let mut dec = RangeDecoder::new(&out[..cut]);
            let mut k = 0;
            while k < bits.len() && dec.all_bytes_real() {
                let (c, b) = bits[k];
                assert_eq!(dec.decode(models[c].p1()), b, "cut {cut} decision {k}");
                models[c].update(b);
                k += 1;
            }
            assert!(k >= last, "longer prefixes decode at least as much");
            last = k;
        }
        assert_eq!(last, bits.len());
    }
}
