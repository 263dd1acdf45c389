/// An adaptive probability that the next bit is 1: the mean of a fast estimate (rate 1/8, for local statistics)
/// and a slow one (rate 1/128, for precision), both starting with count-based rates so that the first decisions of
/// a context learn quickly. The 31-bit states let long runs of zeros in sparse bit planes reach probabilities near
/// the coder's 1/65536 floor instead of stalling at 2^r/2^16 as a 16-bit state would.
#[derive(Debug, Clone, Copy)]
pub struct BitModel {
    fast: u32,
    slow: u32,
    /// `p1()`, kept up to date by `update` so that a decision waits on one load rather than on the sum of two
    /// states.
    p1: u16,
    count: u8,
}

impl Default for BitModel {
    fn default() -> Self {
        BitModel {
            fast: 1 << 30,
            slow: 1 << 30,
            p1: 1 << 15,
            count: 0,
        }
    }
}

const ONE: u32 = 1 << 31;
const FAST_RATE: u32 = 3;
const SLOW_RATE: u32 = 7;
/// Updates after which both rates are constant: 1 + ⌊log2(63 + 1)⌋ = 7 = `SLOW_RATE`.
const WARM: u8 = (1 << (SLOW_RATE - 1)) - 1;

#[inline]
fn adapt(p: &mut u32, bit: bool, rate: u32) {
    if bit {
        *p += (ONE - *p) >> rate;
    } else {
        *p -= *p >> rate;
    }
}

impl BitModel {
    /// The probability of a 1 in units of 1/65536, in [1, 65535].
    #[inline]
    pub fn p1(&self) -> u32 {
        u32::from(self.p1)
    }

    #[inline]
    pub fn update(&mut self, bit: bool) {
        // From the 63rd update on, 1 + ⌊log2(count + 1)⌋ ≥ 7 and both rates are the constant ones: the common case
        // takes no logarithm, and the count stops there.
        if self.count >= WARM {
            adapt(&mut self.fast, bit, FAST_RATE);
            adapt(&mut self.slow, bit, SLOW_RATE);
        } else {
            let warm = 1 + (u32::from(self.count) + 1).ilog2();
            adapt(&mut self.fast, bit, warm.min(FAST_RATE));
            adapt(&mut self.slow, bit, warm.min(SLOW_RATE));
            self.count += 1;
        }
        self.p1 = ((self.fast >> 16) + (self.slow >> 16)).clamp(1, 65535) as u16;
    }
}
