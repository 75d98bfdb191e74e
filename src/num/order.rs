//! Ordering ids by a float key: a stable least-significant-digit radix sort on the key's
//! `total_cmp` bits. The order it gives is exactly that of a comparison sort by
//! `(key.total_cmp, id)` of ids given in ascending order, so choosing it never changes a result;
//! it takes linear time, where the height order of a stick of 15,000 particles, rebuilt each time
//! a turning stick has turned a hundredth of a radian, cost 39 % of a writing run.

/// `x`'s bits mapped so that unsigned order is `f64::total_cmp`'s order.
fn ordered_bits(x: f64) -> u64 {
    let b = x.to_bits();
    if b >> 63 == 1 { !b } else { b | (1 << 63) }
}

/// Bits per digit: 2^11 counters fit in the first-level cache.
const DIGIT_BITS: u32 = 11;

/// `ids` (ascending) ordered by `(key(id).total_cmp, id)`: stable radix passes over the keys'
/// ordered bits, a pass left out when every key has the same digit there.
pub fn by_key(ids: Vec<u32>, key: impl Fn(u32) -> f64) -> Vec<u32> {
    debug_assert!(ids.windows(2).all(|w| w[0] < w[1]), "ids ascend");
    let mut cur: Vec<(u64, u32)> = ids.into_iter().map(|i| (ordered_bits(key(i)), i)).collect();
    let mut next = vec![(0u64, 0u32); cur.len()];
    let buckets = 1usize << DIGIT_BITS;
    let mut shift = 0;
    while shift < 64 {
        let digit = |k: u64| ((k >> shift) as usize) & (buckets - 1);
        let mut count = vec![0usize; buckets];
        for &(k, _) in &cur {
            count[digit(k)] += 1;
        }
        if !count.contains(&cur.len()) {
            let mut start = 0;
            for c in count.iter_mut() {
                let n = *c;
                *c = start;
                start += n;
            }
            for &e in &cur {
                let d = digit(e.0);
                next[count[d]] = e;
                count[d] += 1;
            }
            std::mem::swap(&mut cur, &mut next);
        }
        shift += DIGIT_BITS;
    }
    cur.into_iter().map(|e| e.1).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The radix order is the comparison order by `(total_cmp, id)`: on keys with ties, signed
    /// zeros, negatives, infinities and NaN, and on a stick's worth of pseudo-random keys.
    #[test]
    fn the_radix_order_is_the_comparison_order() {
        let special = [0.0, -0.0, 1.0, -1.0, 1.0, f64::INFINITY, f64::NEG_INFINITY, f64::NAN, -f64::NAN, 1e-310, -1e-310, 3.5, 3.5];
        let mut g = crate::num::rng::SplitMix64::new(7);
        let random: Vec<f64> = (0..20_000).map(|_| (g.next_unit() - 0.5) * 0.08).collect();
        let rounded: Vec<f64> = random.iter().map(|x| (x * 1e4).round() / 1e4).collect();
        for keys in [&special[..], &random[..], &rounded[..]] {
            let ids: Vec<u32> = (0..keys.len() as u32).collect();
            let mut want = ids.clone();
            want.sort_by(|&a, &b| keys[a as usize].total_cmp(&keys[b as usize]).then(a.cmp(&b)));
            assert_eq!(by_key(ids, |i| keys[i as usize]), want);
        }
        assert!(by_key(Vec::new(), |_| 0.0).is_empty());
        // a subset of ids keeps its ascending ties
        let keys = [2.0, 1.0, 2.0, 1.0, 0.5];
        assert_eq!(by_key(vec![0, 2, 3, 4], |i| keys[i as usize]), vec![4, 3, 0, 2]);
    }
}
