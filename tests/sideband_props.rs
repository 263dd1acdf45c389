//! Property tests of the topological sideband: packing is lossless and compact, classes are consistent, and any
//! bytes either unpack to a valid sideband or give an error.

use gimcodec::sideband::{CutPath, PathKind, Sideband};
use proptest::prelude::*;

/// A random valid sideband: a random label string (opens before closes, any interleaving, some boundary paths)
/// with lengths that add up to the border.
fn arb_sideband() -> impl Strategy<Value = Sideband> {
    (2usize..9, 1u32..7, 0u32..4, any::<u64>()).prop_map(|(k, labels, boundaries, seed)| {
        let n = (1usize << k) + 1;
        let per = 4 * (n as u32 - 1);
        let mut s = seed | 1;
        let mut next = move |m: u32| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s % u64::from(m)) as u32
        };
        // Lengths: every label pair and boundary gets 1, the rest goes out in random pieces (a label takes 2 per
        // unit, so a leftover 1 goes to a boundary, or the count of units is kept even).
        let labels = labels.min(per / 2 - 1);
        let mut label_len = vec![1u32; labels as usize];
        let mut bound_len = vec![1u32; boundaries as usize];
        let mut rest = per - 2 * labels - boundaries;
        while rest > 0 {
            if boundaries > 0 && (rest == 1 || next(2) == 0) {
                let take = 1 + next(rest);
                bound_len[next(boundaries) as usize] += take;
                rest -= take;
            } else if rest >= 2 {
                let take = 1 + next(rest / 2);
                label_len[next(labels) as usize] += take;
                rest -= 2 * take;
            } else {
                // rest == 1 with no boundary path: per and 2·labels are even, so this cannot happen.
                unreachable!()
            }
        }
        let mut open: Vec<u32> = Vec::new();
        let mut next_label = 0u32;
        let mut b_left = boundaries;
        let mut paths = Vec::new();
        while next_label < labels || !open.is_empty() || b_left > 0 {
            match next(3) {
                0 if next_label < labels => {
                    open.push(next_label);
                    paths.push(CutPath {
                        kind: PathKind::Open { label: next_label },
                        len: label_len[next_label as usize],
                    });
                    next_label += 1;
                }
                1 if !open.is_empty() => {
                    let l = open.remove(next(open.len() as u32) as usize);
                    paths.push(CutPath {
                        kind: PathKind::Close { label: l },
                        len: label_len[l as usize],
                    });
                }
                2 if b_left > 0 => {
                    b_left -= 1;
                    paths.push(CutPath {
                        kind: PathKind::Boundary,
                        len: bound_len[b_left as usize],
                    });
                }
                _ => {}
            }
        }
        Sideband::new(n, next(per), paths).expect("generator builds valid sidebands")
    })
}

proptest! {
    #[test]
    fn pack_unpack_round_trip(s in arb_sideband()) {
        let bytes = s.pack();
        let back = Sideband::unpack(&bytes, s.n()).unwrap();
        prop_assert_eq!(&back, &s);
        // O(q log n): per path at most 2 + ⌈log2(4(n−1)+1)⌉ bits, plus q and start.
        let b = (64 - (4 * (s.n() as u64 - 1)).leading_zeros()) as usize + 1;
        let q = s.paths().len();
        prop_assert!(bytes.len() * 8 <= 2 * 7 + b + q * (2 + b) + 7, "{} bytes for q = {}", bytes.len(), q);
    }

    #[test]
    fn classes_pair_mates_and_cover_each_position_once(s in arb_sideband()) {
        let classes = s.classes();
        let mut seen = std::collections::HashSet::new();
        for c in &classes {
            prop_assert!(c.len() >= 2);
            for &t in c {
                prop_assert!(seen.insert(t), "position {} in two classes", t);
            }
        }
        let map = s.fuse_map();
        for c in &classes {
            let (i0, j0) = s.border_point(c[0]);
            for &t in c {
                let (i, j) = s.border_point(t);
                prop_assert_eq!(map[j * s.n() + i], j0 * s.n() + i0);
            }
        }
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..40), k in 1usize..10) {
        let n = (1 << k) + 1;
        if let Ok(s) = Sideband::unpack(&bytes, n) {
            prop_assert_eq!(s.pack(), bytes);
        }
    }
}
