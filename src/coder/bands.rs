//! The subbands of an L-level Mallat decomposition, in coding order (`spec/gim.md` §6.1).

use crate::wavelet::low_size;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Orientation {
    LL,
    HL,
    LH,
    HH,
}

#[derive(Debug, Clone, Copy)]
pub struct Band {
    pub x0: usize,
    pub y0: usize,
    pub w: usize,
    pub h: usize,
    /// 0 for LL, else the decomposition level (1 = finest).
    pub level: usize,
    pub orient: Orientation,
    /// The band of the same orientation one level coarser (LL for the coarsest detail bands).
    pub coarser: Option<usize>,
    /// Whether coefficients here have parents (a coarser band of the same orientation).
    pub has_parent: bool,
}

impl Band {
    pub fn len(&self) -> usize {
        self.w * self.h
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// All 3L+1 bands of an n×n image, LL first, then HL, LH, HH from the coarsest level to the finest.
pub fn band_layout(n: usize, levels: usize) -> Vec<Band> {
    let ll = low_size(n, levels);
    let mut bands = vec![Band {
        x0: 0,
        y0: 0,
        w: ll,
        h: ll,
        level: 0,
        orient: Orientation::LL,
        coarser: None,
        has_parent: false,
    }];
    for l in (1..=levels).rev() {
        let lo = low_size(n, l);
        let hi = low_size(n, l - 1) - lo;
        for (k, orient) in [Orientation::HL, Orientation::LH, Orientation::HH]
            .into_iter()
            .enumerate()
        {
            let (x0, y0, w, h) = match orient {
                Orientation::HL => (lo, 0, hi, lo),
                Orientation::LH => (0, lo, lo, hi),
                _ => (lo, lo, hi, hi),
            };
            let index = bands.len();
            let coarser = if l == levels {
                Some(0)
            } else {
                Some(index - 3)
            };
            bands.push(Band {
                x0,
                y0,
                w,
                h,
                level: l,
                orient,
                coarser,
                has_parent: l < levels,
            });
            debug_assert_eq!(index, 1 + 3 * (levels - l) + k);
        }
    }
    bands
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bands_tile_the_image() {
        for (n, levels) in [(257, 5), (2, 1), (17, 4), (100, 3), (9, 0)] {
            let bands = band_layout(n, levels);
            assert_eq!(bands.len(), 3 * levels + 1);
            let mut covered = vec![0u8; n * n];
            for b in &bands {
                for y in b.y0..b.y0 + b.h {
                    for x in b.x0..b.x0 + b.w {
                        covered[y * n + x] += 1;
                    }
                }
            }
            assert!(
                covered.iter().all(|&c| c == 1),
                "n = {n}, levels = {levels}"
            );
        }
    }
}
