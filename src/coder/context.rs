//! Context numbering of `spec/gim.md` §7.3 (context modelling) and §7.4 (plain, Davis-style per-layer models).

use super::bands::Orientation;

/// Where each kind of decision's contexts start in the model table.
#[derive(Debug, Clone, Copy)]
pub struct ContextLayout {
    pub contexts: bool,
    pub planes: usize,
    pub a_base: usize,
    pub s_base: usize,
    pub sign_base: usize,
    pub r_base: usize,
    pub b_base: usize,
    pub f_base: usize,
    pub total: usize,
}

impl ContextLayout {
    pub fn new(contexts: bool, levels: usize, planes: usize) -> Self {
        let nbands = 3 * levels + 1;
        let a_base = 0;
        let s_base = a_base + nbands * 3 * 2;
        let (s_len, sign_len, r_len, b_len) = if contexts {
            (
                2 * 3 * 3 * 9,
                3 * 3 * 3 * 3,
                (levels + 1) * 3 * 3,
                (levels + 1) * 3 * 3 * 2 * 3,
            )
        } else {
            let per = nbands * 3 * planes.max(1);
            (per, per, per, per)
        };
        let sign_base = s_base + s_len;
        let r_base = sign_base + sign_len;
        let b_base = r_base + r_len;
        let f_base = b_base + b_len;
        let total = f_base + levels + 1;
        ContextLayout {
            contexts,
            planes,
            a_base,
            s_base,
            sign_base,
            r_base,
            b_base,
            f_base,
            total,
        }
    }

    /// The frame flag of a level (§6.8), in both modes.
    #[inline]
    pub fn frame(&self, level: usize) -> usize {
        self.f_base + level
    }

    /// A block activation flag (§7.3): level, channel, active neighbour blocks (0–2), parent block, earlier
    /// channels with this block active.
    #[inline]
    pub fn block(&self, level: usize, c: usize, nb: usize, parent: usize, cross: usize) -> usize {
        self.b_base + (((level * 3 + c) * 3 + nb) * 2 + parent) * 3 + cross
    }

    /// A block activation flag in plain mode (§7.4).
    #[inline]
    pub fn block_plain(&self, band: usize, c: usize, plane: usize) -> usize {
        self.plain(self.b_base, band, c, plane)
    }

    #[inline]
    pub fn activation(&self, band: usize, c: usize, coarser_active: bool) -> usize {
        self.a_base + (band * 3 + c) * 2 + usize::from(coarser_active)
    }

    #[inline]
    fn plain(&self, base: usize, band: usize, c: usize, plane: usize) -> usize {
        base + (band * 3 + c) * self.planes + plane
    }

    #[inline]
    pub fn significance(
        &self,
        n: &Neighbourhood,
        searching: bool,
        band: usize,
        c: usize,
        plane: usize,
    ) -> usize {
        if !self.contexts {
            return self.plain(self.s_base, band, c, plane);
        }
        // Neither level nor channel: on the corpus the 162 contexts shared by every band and channel beat 3402
        // split by both by 0.18 dB of mesh PSNR (0.05–1 bit per sample), most at low rates, where split contexts are
        // still learning when the budget ends.
        self.s_base + ((usize::from(searching) * 3 + n.parent) * 3 + n.cross) * 9 + n.class()
    }

    #[inline]
    pub fn sign(&self, n: &Neighbourhood, band: usize, c: usize, plane: usize) -> usize {
        if !self.contexts {
            return self.plain(self.sign_base, band, c, plane);
        }
        self.sign_base
            + ((c * 3 + n.cross_sign) * 3 + (n.sign_h + 1) as usize) * 3
            + (n.sign_v + 1) as usize
    }

    #[inline]
    pub fn refinement(
        &self,
        n: &Neighbourhood,
        refined: bool,
        band: usize,
        c: usize,
        plane: usize,
    ) -> usize {
        if !self.contexts {
            return self.plain(self.r_base, band, c, plane);
        }
        let rho = if refined { 2 } else { usize::from(n.any()) };
        self.r_base + (n.level * 3 + c) * 3 + rho
    }
}

/// What the context model looks at around one coefficient.
#[derive(Debug, Clone, Copy, Default)]
pub struct Neighbourhood {
    pub level: usize,
    /// 0: LL and LH bands, 1: HL (horizontal and vertical counts swap), 2: HH.
    orient: usize,
    /// Significant neighbours as `Coefs::nb` keeps them: h bits 0–1, v bits 2–3, d bits 4–6.
    counts: u8,
    /// 0: parent not significant; 1: significant, below 4× the current threshold; 2: above.
    pub parent: usize,
    pub cross: usize,
    pub cross_sign: usize,
    pub sign_h: i8,
    pub sign_v: i8,
}

impl Neighbourhood {
    /// Takes the neighbour counts packed as `Coefs::nb` keeps them (h bits 0–1, v bits 2–3, d bits 4–6).
    #[inline]
    pub fn set_counts(&mut self, packed: u8) {
        self.counts = packed & 0x7f;
    }

    pub fn for_band(level: usize, orient: Orientation) -> Self {
        Neighbourhood {
            level,
            orient: match orient {
                Orientation::HL => 1,
                Orientation::HH => 2,
                _ => 0,
            },
            ..Default::default()
        }
    }

    /// Some neighbour is significant.
    #[inline]
    pub fn any(&self) -> bool {
        self.counts != 0
    }

    /// EBCOT's nine zero-coding classes, from a table of [`zero_coding_class`].
    #[inline]
    pub fn class(&self) -> usize {
        usize::from(CLASSES[self.orient][usize::from(self.counts)])
    }
}

/// [`zero_coding_class`] of every orientation and packed neighbour count.
static CLASSES: [[u8; 128]; 3] = {
    let mut t = [[0u8; 128]; 3];
    let mut o = 0;
    while o < 3 {
        let mut packed = 0;
        while packed < 128 {
            t[o][packed] = zero_coding_class(o, packed as u8);
            packed += 1;
        }
        o += 1;
    }
    t
};

/// EBCOT's nine zero-coding classes for orientation `orient` (as `Neighbourhood::orient`) and the packed counts.
const fn zero_coding_class(orient: usize, packed: u8) -> u8 {
    let (h, v, d) = (packed & 3, packed >> 2 & 3, packed >> 4);
    let (h, v) = if orient == 1 { (v, h) } else { (h, v) };
    if orient == 2 {
        let hv = h + v;
        return match (d, hv) {
            (3.., _) => 8,
            (2, 1..) => 7,
            (2, _) => 6,
            (1, 2..) => 5,
            (1, 1) => 4,
            (1, _) => 3,
            (_, 2..) => 2,
            (_, 1) => 1,
            _ => 0,
        };
    }
    match (h, v, d) {
        (2.., _, _) => 8,
        (1, 1.., _) => 7,
        (1, _, 1..) => 6,
        (1, _, _) => 5,
        (_, 2.., _) => 4,
        (_, 1, _) => 3,
        (_, _, 2..) => 2,
        (_, _, 1) => 1,
        _ => 0,
    }
}
