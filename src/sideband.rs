//! The topological sideband (`spec/gim.md` §5): the cyclic string of cut-path labels along the square's border,
//! each path's length in grid steps and the start of the first path. From it a decoder recovers which border
//! samples are one surface point, so it can fuse the cut after lossy coding.

use crate::error::{FormatError, Result};
use bitstream_io::{BigEndian, BitRead, BitReader, BitWrite, BitWriter};

/// What a path on the border of the square is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PathKind {
    /// First appearance of a cut-path (label `a`).
    Open { label: u32 },
    /// The mate of an earlier path, traversed in the opposite direction (label `ā`).
    Close { label: u32 },
    /// A piece of an original mesh boundary: it has no mate.
    Boundary,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct CutPath {
    pub kind: PathKind,
    /// Length in grid steps along the border.
    pub len: u32,
}

/// A validated sideband for an n×n geometry image.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Sideband {
    n: usize,
    start: u32,
    paths: Vec<CutPath>,
}

fn perimeter(n: usize) -> u64 {
    4 * (n as u64 - 1)
}

/// ⌈log2 x⌉: bits needed to write 0…x−1.
fn bits_for(x: u64) -> u32 {
    if x <= 1 {
        0
    } else {
        64 - (x - 1).leading_zeros()
    }
}

fn bad(msg: impl Into<String>) -> FormatError {
    FormatError::Sideband(msg.into())
}

impl Sideband {
    /// Checks the rules of §5: labels opened before they close and each closed once, every path at least one step,
    /// mates of equal length, lengths summing to the perimeter 4(n−1).
    pub fn new(
        n: usize,
        start: u32,
        paths: Vec<CutPath>,
    ) -> std::result::Result<Self, FormatError> {
        if n < 2 {
            return Err(bad(format!("grid size {n} is below 2")));
        }
        let per = perimeter(n);
        if u64::from(start) >= per {
            return Err(bad(format!(
                "start position {start} is outside the border of {per} positions"
            )));
        }
        if paths.is_empty() || paths.len() as u64 > per {
            return Err(bad(format!("{} paths: must be 1 to {per}", paths.len())));
        }
        let mut open: Vec<(u32, u32)> = Vec::new();
        let mut next_label = 0u32;
        let mut total = 0u64;
        for (k, p) in paths.iter().enumerate() {
            if p.len == 0 {
                return Err(bad(format!("path {k} has zero length")));
            }
            match p.kind {
                PathKind::Open { label } => {
                    if label != next_label {
                        return Err(bad(format!("path {k} opens label {label}; labels must be numbered in order of first appearance (expected {next_label})")));
                    }
                    next_label += 1;
                    open.push((label, p.len));
                }
                PathKind::Close { label } => {
                    let Some(at) = open.iter().position(|&(l, _)| l == label) else {
                        return Err(bad(format!(
                            "path {k} closes label {label}, which is not open"
                        )));
                    };
                    let (_, len) = open.remove(at);
                    if len != p.len {
                        return Err(bad(format!(
                            "path {k} has length {} but its mate has {len}",
                            p.len
                        )));
                    }
                }
                PathKind::Boundary => {}
            }
            total += u64::from(p.len);
        }
        if let Some(&(label, _)) = open.first() {
            return Err(bad(format!("label {label} has no mate")));
        }
        if total != per {
            return Err(bad(format!(
                "path lengths sum to {total}, not the border's {per}"
            )));
        }
        Ok(Sideband { n, start, paths })
    }

    pub fn n(&self) -> usize {
        self.n
    }

    pub fn start(&self) -> u32 {
        self.start
    }

    pub fn paths(&self) -> &[CutPath] {
        &self.paths
    }

    /// The granularity exponent g of §5: the largest g ≤ 15 such that 2^g divides the start, every length and the
    /// perimeter, so those are written in units of 2^g (the converter puts cut-nodes on a coarse grid).
    fn granularity(&self) -> u32 {
        let mut all = perimeter(self.n) | u64::from(self.start);
        for p in &self.paths {
            all |= u64::from(p.len);
        }
        all.trailing_zeros().min(MAX_GRANULARITY)
    }

    /// Writes the sideband's bit string (§5), without padding: the `HEAD` chunk carries it among other fields.
    pub fn write_bits<W: BitWrite>(&self, w: &mut W) -> std::io::Result<()> {
        let g = self.granularity();
        let units = perimeter(self.n) >> g;
        let b = bits_for(units);
        let b1 = bits_for(units + 1);
        write_gamma(w, self.paths.len() as u64)?;
        w.write_var::<u32>(4, g)?;
        w.write_var::<u64>(b, u64::from(self.start) >> g)?;
        // Lengths in B₁ bits each, or as Exp-Golomb codes of order k after the escape `10` + k where that is
        // shorter (many short paths: fertility's 21 lengths take 110 bits instead of 189).
        let lengths: Vec<u64> = self
            .paths
            .iter()
            .filter(|p| !matches!(p.kind, PathKind::Close { .. }))
            .map(|p| u64::from(p.len) >> g)
            .collect();
        let fixed = lengths.len() as u64 * u64::from(b1);
        let (k, golomb) = (0..=MAX_LENGTH_ORDER)
            .map(|k| {
                (
                    k,
                    6 + lengths
                        .iter()
                        .map(|&l| exp_golomb_len(l - 1, k))
                        .sum::<u64>(),
                )
            })
            .min_by_key(|&(_, bits)| bits)
            .expect("orders 0 to 15");
        let order = (golomb < fixed).then_some(k);
        if let Some(k) = order {
            w.write_var::<u8>(2, 0b10)?;
            w.write_var::<u32>(4, k)?;
        }
        let write_len = |w: &mut W, units: u64| match order {
            Some(k) => write_exp_golomb(w, units - 1, k),
            None => w.write_var::<u64>(b1, units),
        };
        let mut open: Vec<u32> = Vec::new();
        for p in &self.paths {
            match p.kind {
                PathKind::Open { label } => {
                    w.write_bit(false)?;
                    write_len(w, u64::from(p.len) >> g)?;
                    open.push(label);
                }
                PathKind::Close { label } => {
                    w.write_var::<u8>(2, 0b10)?;
                    let at = open
                        .iter()
                        .position(|&l| l == label)
                        .expect("validated sideband");
                    w.write_var::<u64>(bits_for(open.len() as u64), at as u64)?;
                    open.remove(at);
                }
                PathKind::Boundary => {
                    w.write_var::<u8>(2, 0b11)?;
                    write_len(w, u64::from(p.len) >> g)?;
                }
            }
        }
        Ok(())
    }

    /// The sideband on its own, padded with zero bits to a byte boundary (as an EXR attribute carries it).
    pub fn pack(&self) -> Vec<u8> {
        let mut w = BitWriter::endian(Vec::new(), BigEndian);
        // Writes to a Vec cannot fail.
        let _ = self.write_bits(&mut w).and_then(|()| w.byte_align());
        w.into_writer()
    }

    /// Bits `write_bits` writes.
    pub fn bit_len(&self) -> u64 {
        let mut w = bitstream_io::BitRecorder::<u64, BigEndian>::new();
        let _ = self.write_bits(&mut w);
        w.written()
    }

    /// Reads and validates a sideband bit string for an n×n image from `r`, leaving `r` just after it.
    pub fn read_bits<R: BitRead>(r: &mut R, n: usize) -> std::result::Result<Self, FormatError> {
        if n < 2 {
            return Err(bad(format!("grid size {n} is below 2")));
        }
        let per = perimeter(n);
        let eof = |_| bad("it ends in the middle of a field");
        let q = read_gamma(r).map_err(eof)?;
        if q == 0 || q > per {
            return Err(bad(format!("{q} paths: must be 1 to {per}")));
        }
        let g = r.read_var::<u32>(4).map_err(eof)?;
        if g > MAX_GRANULARITY || !per.is_multiple_of(1 << g) {
            return Err(bad(format!(
                "granularity 2^{g} does not divide the border's {per} positions"
            )));
        }
        let units = per >> g;
        let b = bits_for(units);
        let b1 = bits_for(units + 1);
        let start = r.read_var::<u64>(b).map_err(eof)? << g;
        // A first record can never close a label, so `10` here is the escape to Exp-Golomb lengths (§5).
        let mut first = Some(r.read_bit().map_err(eof)?);
        let mut order = None;
        if first == Some(true) {
            if r.read_bit().map_err(eof)? {
                first = None; // `11`: the first record is a boundary path, its code read
            } else {
                order = Some(r.read_var::<u32>(4).map_err(eof)?);
                first = Some(r.read_bit().map_err(eof)?);
            }
        } else {
            first = Some(false);
        }
        // The code bits of the first record already read: `0` (Some(false)), `1` to be followed by one more bit
        // (Some(true)), or `11` whole (None).
        let mut pending = Some(first);
        let read_len = |r: &mut R| -> std::result::Result<u64, FormatError> {
            let units = match order {
                Some(k) => read_exp_golomb(r, k).map_err(eof)?.saturating_add(1),
                None => r.read_var::<u64>(b1).map_err(eof)?,
            };
            units
                .checked_shl(g)
                .filter(|&len| len <= per)
                .ok_or_else(|| {
                    bad(format!(
                        "a path length exceeds the border's {per} positions"
                    ))
                })
        };
        let mut paths = Vec::with_capacity(q.min(4096) as usize);
        let mut open: Vec<(u32, u32)> = Vec::new();
        let mut next_label = 0u32;
        for _ in 0..q {
            // Some(bit): the record's first code bit; None: the code was `11`.
            let lead = match pending.take() {
                Some(Some(bit)) => Some(bit),
                Some(None) => None,
                None => Some(r.read_bit().map_err(eof)?),
            };
            let path = if lead == Some(false) {
                let len = read_len(r)?;
                if len > per {
                    return Err(bad(format!("path length {len} exceeds the border's {per}")));
                }
                let label = next_label;
                next_label += 1;
                open.push((label, len as u32));
                CutPath {
                    kind: PathKind::Open { label },
                    len: len as u32,
                }
            } else if lead.is_some() && !r.read_bit().map_err(eof)? {
                if open.is_empty() {
                    return Err(bad("a path closes a label while none is open"));
                }
                let at = r
                    .read_var::<u64>(bits_for(open.len() as u64))
                    .map_err(eof)? as usize;
                if at >= open.len() {
                    return Err(bad(format!(
                        "mate index {at} but only {} labels are open",
                        open.len()
                    )));
                }
                let (label, len) = open.remove(at);
                CutPath {
                    kind: PathKind::Close { label },
                    len,
                }
            } else {
                let len = read_len(r)?;
                CutPath {
                    kind: PathKind::Boundary,
                    len: len as u32,
                }
            };
            paths.push(path);
        }
        let s = Sideband::new(n, start as u32, paths)?;
        if s.granularity() != g {
            return Err(bad(format!(
                "granularity 2^{g} is not the largest that divides the start and lengths (2^{})",
                s.granularity()
            )));
        }
        Ok(s)
    }

    /// Unpacks and validates a sideband written by `pack`: its padding must be zero and nothing may follow.
    pub fn unpack(bytes: &[u8], n: usize) -> std::result::Result<Self, FormatError> {
        let mut r = BitReader::endian(bytes, BigEndian);
        let s = Sideband::read_bits(&mut r, n)?;
        check_padding(&mut r).map_err(bad)?;
        Ok(s)
    }

    /// The label string, e.g. `a b ā b̄` for the torus; `∂` marks boundary paths.
    pub fn label_string(&self) -> String {
        let name = |l: u32| {
            if l < 26 {
                char::from(b'a' + l as u8).to_string()
            } else {
                format!("a{l}")
            }
        };
        let parts: Vec<String> = self
            .paths
            .iter()
            .map(|p| match p.kind {
                PathKind::Open { label } => name(label),
                PathKind::Close { label } => format!("{}\u{0304}", name(label)),
                PathKind::Boundary => "∂".to_string(),
            })
            .collect();
        parts.join(" ")
    }

    /// Boundary position where each path starts.
    pub fn path_starts(&self) -> Vec<u64> {
        let per = perimeter(self.n);
        let mut s = u64::from(self.start);
        self.paths
            .iter()
            .map(|p| {
                let here = s;
                s = (s + u64::from(p.len)) % per;
                here
            })
            .collect()
    }

    /// Grid point (i, j) of border position t (§1).
    pub fn border_point(&self, t: u64) -> (usize, usize) {
        border_point(self.n, t)
    }

    /// Equivalence classes of border positions with two or more members, each sorted, in order of their lowest
    /// position. Singletons (points inside boundary paths) are left out.
    pub fn classes(&self) -> Vec<Vec<u64>> {
        let per = perimeter(self.n) as usize;
        let mut parent: Vec<usize> = (0..per).collect();
        fn find(p: &mut [usize], mut x: usize) -> usize {
            while p[x] != x {
                p[x] = p[p[x]];
                x = p[x];
            }
            x
        }
        let starts = self.path_starts();
        let mut label_start: Vec<Option<u64>> = Vec::new();
        for (k, p) in self.paths.iter().enumerate() {
            match p.kind {
                PathKind::Open { label } => {
                    if label_start.len() <= label as usize {
                        label_start.resize(label as usize + 1, None);
                    }
                    label_start[label as usize] = Some(starts[k]);
                }
                PathKind::Close { label } => {
                    let a = label_start[label as usize].expect("validated sideband");
                    let b = starts[k];
                    let len = u64::from(p.len);
                    for o in 0..=len {
                        let x = ((a + o) % per as u64) as usize;
                        let y = ((b + len - o) % per as u64) as usize;
                        let (rx, ry) = (find(&mut parent, x), find(&mut parent, y));
                        if rx != ry {
                            parent[rx.max(ry)] = rx.min(ry);
                        }
                    }
                }
                PathKind::Boundary => {}
            }
        }
        let mut members: Vec<Vec<u64>> = vec![Vec::new(); per];
        for t in 0..per {
            let r = find(&mut parent, t);
            members[r].push(t as u64);
        }
        members.into_iter().filter(|m| m.len() >= 2).collect()
    }

    /// For every grid index, the grid index of the vertex it fuses into (itself when it is not fused).
    pub fn fuse_map(&self) -> Vec<usize> {
        let n = self.n;
        let mut map: Vec<usize> = (0..n * n).collect();
        for class in self.classes() {
            let (i0, j0) = self.border_point(class[0]);
            for &t in &class[1..] {
                let (i, j) = self.border_point(t);
                map[j * n + i] = j0 * n + i0;
            }
        }
        map
    }
}

/// Grid point (i, j) of border position t of an n×n grid (`spec/gim.md` §1).
pub(crate) fn border_point(n: usize, t: u64) -> (usize, usize) {
    let m = (n - 1) as u64;
    let t = t % (4 * m);
    let (i, j) = match t / m {
        0 => (t, 0),
        1 => (m, t - m),
        2 => (3 * m - t, m),
        _ => (0, 4 * m - t),
    };
    (i as usize, j as usize)
}

/// The largest granularity exponent the 4-bit field can hold.
const MAX_GRANULARITY: u32 = 15;

/// Zero padding up to a byte boundary, then the end of the data.
pub(crate) fn check_padding<R: BitRead>(r: &mut R) -> std::result::Result<(), String> {
    while !r.byte_aligned() {
        if r.read_bit()
            .map_err(|_| "it ends in the middle of a field".to_string())?
        {
            return Err("non-zero padding bits".into());
        }
    }
    if r.read_var::<u8>(8).is_ok() {
        return Err("bytes follow the end of the data".into());
    }
    Ok(())
}

/// Largest Exp-Golomb order of the path lengths (§5).
const MAX_LENGTH_ORDER: u32 = 15;

/// Bits of the order-k Exp-Golomb code of v.
fn exp_golomb_len(v: u64, k: u32) -> u64 {
    let q = (v >> k) + 1;
    u64::from(2 * (63 - q.leading_zeros()) + 1 + k)
}

fn write_exp_golomb<W: BitWrite>(w: &mut W, v: u64, k: u32) -> std::io::Result<()> {
    write_gamma(w, (v >> k) + 1)?;
    if k > 0 {
        w.write_var::<u64>(k, v & ((1 << k) - 1))?;
    }
    Ok(())
}

fn read_exp_golomb<R: BitRead>(r: &mut R, k: u32) -> std::io::Result<u64> {
    let q = read_gamma(r)? - 1;
    let low = if k > 0 { r.read_var::<u64>(k)? } else { 0 };
    Ok(q.checked_shl(k).map_or(u64::MAX, |h| h | low))
}

pub(crate) fn write_gamma<W: BitWrite>(w: &mut W, v: u64) -> std::io::Result<()> {
    debug_assert!(v >= 1);
    let bits = 64 - v.leading_zeros();
    for _ in 1..bits {
        w.write_bit(false)?;
    }
    w.write_var::<u64>(bits, v)
}

pub(crate) fn read_gamma<R: BitRead>(r: &mut R) -> std::io::Result<u64> {
    let mut zeros = 0;
    while !r.read_bit()? {
        zeros += 1;
        if zeros > 40 {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                "gamma code too long",
            ));
        }
    }
    let rest = if zeros > 0 {
        r.read_var::<u64>(zeros)?
    } else {
        0
    };
    Ok((1 << zeros) | rest)
}

/// Sidebands of the three analytic layouts used by the demo and the tests.
impl Sideband {
    /// Torus: opposite sides identified, `a b ā b̄`.
    pub fn torus(n: usize) -> Result<Sideband> {
        let m = (n - 1) as u32;
        Ok(Sideband::new(
            n,
            0,
            vec![
                CutPath {
                    kind: PathKind::Open { label: 0 },
                    len: m,
                },
                CutPath {
                    kind: PathKind::Open { label: 1 },
                    len: m,
                },
                CutPath {
                    kind: PathKind::Close { label: 0 },
                    len: m,
                },
                CutPath {
                    kind: PathKind::Close { label: 1 },
                    len: m,
                },
            ],
        )?)
    }

    /// Octahedral sphere: each side folds at its midpoint, `a ā b b̄ c c̄ d d̄`; the four corners are one point.
    pub fn octahedral(n: usize) -> Result<Sideband> {
        if !(n - 1).is_multiple_of(2) {
            return Err(crate::error::Error::Parameter(format!(
                "octahedral layout needs odd n, not {n}"
            )));
        }
        let h = ((n - 1) / 2) as u32;
        let mut paths = Vec::new();
        for label in 0..4 {
            paths.push(CutPath {
                kind: PathKind::Open { label },
                len: h,
            });
            paths.push(CutPath {
                kind: PathKind::Close { label },
                len: h,
            });
        }
        Ok(Sideband::new(n, 0, paths)?)
    }

    /// Open tube: top and bottom rows are mesh boundaries, left and right columns are mates, `∂ a ∂ ā`.
    pub fn tube(n: usize) -> Result<Sideband> {
        let m = (n - 1) as u32;
        Ok(Sideband::new(
            n,
            0,
            vec![
                CutPath {
                    kind: PathKind::Boundary,
                    len: m,
                },
                CutPath {
                    kind: PathKind::Open { label: 0 },
                    len: m,
                },
                CutPath {
                    kind: PathKind::Boundary,
                    len: m,
                },
                CutPath {
                    kind: PathKind::Close { label: 0 },
                    len: m,
                },
            ],
        )?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn torus_classes() {
        let n = 9;
        let s = Sideband::torus(n).unwrap();
        assert_eq!(
            s.label_string(),
            "a b ā\u{0304} b\u{0304}".replace("ā\u{0304}", "a\u{0304}")
        );
        let classes = s.classes();
        // 4 corners in one class, every other border point paired with the opposite side.
        let corners = classes.iter().find(|c| c.len() == 4).unwrap();
        assert_eq!(corners, &vec![0, 8, 16, 24]);
        assert_eq!(classes.len(), 1 + 2 * 7);
        let map = s.fuse_map();
        assert_eq!(map[3 * n], 3 * n + 8); // (0,3) fuses into (8,3), the lower border position
        assert_eq!(map[8 * n + 5], 5); // (5,8) fuses into (5,0)
        assert!(s.pack().len() <= 12, "{} bytes", s.pack().len());
    }

    #[test]
    fn octahedral_classes() {
        let s = Sideband::octahedral(9).unwrap();
        let classes = s.classes();
        assert!(classes.iter().any(|c| c == &vec![0, 8, 16, 24]));
        // Midpoints are valence-1 cut-nodes: alone, so not listed.
        assert!(!classes.iter().flatten().any(|&t| t == 4));
        assert!(classes.iter().any(|c| c == &vec![3, 5]));
    }

    #[test]
    fn rejects_inconsistent_sidebands() {
        let n = 9;
        let p = |kind, len| CutPath { kind, len };
        assert!(Sideband::new(n, 0, vec![p(PathKind::Boundary, 31)]).is_err());
        assert!(Sideband::new(n, 0, vec![p(PathKind::Open { label: 0 }, 32)]).is_err());
        assert!(Sideband::new(n, 0, vec![p(PathKind::Close { label: 0 }, 32)]).is_err());
        assert!(Sideband::new(n, 32, vec![p(PathKind::Boundary, 32)]).is_err());
        assert!(Sideband::new(
            n,
            0,
            vec![
                p(PathKind::Open { label: 0 }, 10),
                p(PathKind::Close { label: 0 }, 22)
            ]
        )
        .is_err());
        assert!(Sideband::unpack(&[], n).is_err());
        assert!(Sideband::unpack(&[0xFF; 40], n).is_err());
        let good = Sideband::torus(n).unwrap().pack();
        let mut extra = good.clone();
        extra.push(0);
        assert!(Sideband::unpack(&extra, n).is_err());
        assert!(Sideband::unpack(&good[..good.len() - 1], n).is_err());
    }

    /// Many short paths of different lengths (as on a genus-4 mesh) are written with Exp-Golomb lengths after the
    /// `10` escape and read back; a few long ones keep B₁-bit lengths.
    #[test]
    fn exp_golomb_lengths_where_shorter() {
        let n = 65;
        let p = |kind, len| CutPath { kind, len };
        let lens = [4, 8, 4, 12, 4, 20, 4, 8, 64, 4, 4, 8, 4, 12, 4, 92];
        let paths: Vec<CutPath> = lens.iter().map(|&l| p(PathKind::Boundary, l)).collect();
        let s = Sideband::new(n, 0, paths).unwrap();
        let packed = s.pack();
        assert_eq!(Sideband::unpack(&packed, n).unwrap(), s);
        // q = 16 (γ: 9 bits), g = 2, start (6 bits), then the escape 10.
        let mut r = BitReader::endian(&packed[..], BigEndian);
        assert_eq!(read_gamma(&mut r).unwrap(), 16);
        assert_eq!(r.read_var::<u32>(4).unwrap(), 2);
        assert_eq!(r.read_var::<u32>(6).unwrap(), 0);
        assert_eq!(
            r.read_var::<u8>(2).unwrap(),
            0b10,
            "escape to Exp-Golomb lengths"
        );
        let fixed_bits = 9 + 4 + 6 + lens.len() as u64 * (2 + 7);
        assert!(s.bit_len() < fixed_bits, "{} bits", s.bit_len());
        // Mates and a label open across others, with Exp-Golomb lengths.
        let mixed = Sideband::new(
            n,
            8,
            vec![
                p(PathKind::Open { label: 0 }, 4),
                p(PathKind::Open { label: 1 }, 8),
                p(PathKind::Open { label: 2 }, 12),
                p(PathKind::Close { label: 1 }, 8),
                p(PathKind::Open { label: 3 }, 4),
                p(PathKind::Close { label: 3 }, 4),
                p(PathKind::Close { label: 2 }, 12),
                p(PathKind::Close { label: 0 }, 4),
                p(PathKind::Boundary, 200),
            ],
        )
        .unwrap();
        assert_eq!(Sideband::unpack(&mixed.pack(), n).unwrap(), mixed);
        // The torus: two long mate pairs, no escape; its first record is a new label (bit 0).
        let torus = Sideband::torus(n).unwrap();
        let packed = torus.pack();
        assert_eq!(Sideband::unpack(&packed, n).unwrap(), torus);
        let mut r = BitReader::endian(&packed[..], BigEndian);
        read_gamma(&mut r).unwrap();
        let g = r.read_var::<u32>(4).unwrap();
        r.read_var::<u64>(bits_for(perimeter(n) >> g)).unwrap();
        assert!(!r.read_bit().unwrap());
    }

    /// Exp-Golomb lengths from a stranger: too long a code, a length past the border or a first record closing a
    /// label after the escape are errors, never a panic.
    #[test]
    fn rejects_hostile_exp_golomb_lengths() {
        let n = 65;
        type Bits = BitWriter<Vec<u8>, BigEndian>;
        let write = |f: &dyn Fn(&mut Bits) -> std::io::Result<()>| {
            let mut w = BitWriter::endian(Vec::new(), BigEndian);
            write_gamma(&mut w, 1).unwrap();
            w.write_var::<u32>(4, 8).unwrap(); // g = 8: one unit is the whole border
            f(&mut w).unwrap();
            w.byte_align().unwrap();
            w.into_writer()
        };
        // Escape, k = 0, then 60 zeros: a gamma code too long.
        let long = write(&|w| {
            w.write_var::<u8>(2, 0b10)?;
            w.write_var::<u32>(4, 0)?;
            w.write_bit(false)?;
            for _ in 0..60 {
                w.write_bit(false)?;
            }
            w.write_bit(true)
        });
        assert!(Sideband::unpack(&long, n).is_err());
        // Escape, k = 15, a boundary path of 2^15 units: past the border.
        let past = write(&|w| {
            w.write_var::<u8>(2, 0b10)?;
            w.write_var::<u32>(4, 15)?;
            w.write_var::<u8>(2, 0b11)?;
            write_exp_golomb(w, 1 << 15, 15)
        });
        assert!(Sideband::unpack(&past, n).is_err());
        // Escape, then a first record that closes a label.
        let close = write(&|w| {
            w.write_var::<u8>(2, 0b10)?;
            w.write_var::<u32>(4, 0)?;
            w.write_var::<u8>(2, 0b10)
        });
        assert!(Sideband::unpack(&close, n).is_err());
    }
}
