/// An adaptive probability that the next bit is 1, with a rate that starts fast (a count-based estimate) and
/// settles at 1/128. The 31-bit state lets long runs of zeros in sparse bit planes reach probabilities near the
/// coder's 1/65536 floor instead of stalling at 2^r/2^16 as a 16-bit state would.
#[derive(Debug, Clone, Copy)]
pub struct BitModel {
    p: u32,
    count: u8,
}

impl Default for BitModel {
    fn default() -> Self {
        BitModel {
            p: 1 << 30,
            count: 0,
        }
    }
}

const ONE: u32 = 1 << 31;

impl BitModel {
    /// The probability of a 1 in units of 1/65536, in [1, 65535].
    #[inline]
    pub fn p1(&self) -> u32 {
        (self.p >> 15).clamp(1, 65535)
    }

    #[inline]
    pub fn update(&mut self, bit: bool) {
        let k = u32::from(self.count);
        let rate = (1 + (k + 1).ilog2()).min(7);
        if bit {
            self.p += (ONE - self.p) >> rate;
        } else {
            self.p -= self.p >> rate;
        }
        self.count = self.count.saturating_add(1);
    }

    /// Cost of coding `bit` in 1/256 bit units (for estimates; not used by the format).
    pub fn cost(&self, bit: bool) -> f64 {
        let p1 = f64::from(self.p1()) / 65536.0;
        -(if bit { p1 } else { 1.0 - p1 }).log2()
    }
}
