//! The dot products the fractional operators spend their time in, in [`LANES`] interleaved
//! partial sums: a plain left-to-right sum is one dependent add per term and cannot be
//! vectorised. Each result differs from that plain sum by rounding only.

/// Partial sums kept: four f64 lanes, one AVX register or two SSE2 ones.
const LANES: usize = 4;

/// Σⱼ a[j]·b[j] over the shorter of the two.
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a_chunks, a_rest) = a[..n].as_chunks::<LANES>();
    let (b_chunks, b_rest) = b[..n].as_chunks::<LANES>();
    let mut lanes = [0.0; LANES];
    for (x, y) in a_chunks.iter().zip(b_chunks) {
        for ((lane, xi), yi) in lanes.iter_mut().zip(x).zip(y) {
            *lane += xi * yi;
        }
    }
    let rest: f64 = a_rest.iter().zip(b_rest).map(|(x, y)| x * y).sum();
    (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]) + rest
}

/// Σⱼ a[j]·b[n−1−j] for slices of one length n: a history against weights stored in the
/// opposite order.
pub(crate) fn dot_reversed(a: &[f64], b: &[f64]) -> f64 {
    debug_assert_eq!(a.len(), b.len());
    let n = a.len().min(b.len());
    let (a_chunks, a_rest) = a[..n].as_chunks::<LANES>();
    let (b_rest, b_chunks) = b[b.len() - n..].as_rchunks::<LANES>();
    let mut lanes = [0.0; LANES];
    for (x, y) in a_chunks.iter().zip(b_chunks.iter().rev()) {
        for ((lane, xi), yi) in lanes.iter_mut().zip(x).zip(y.iter().rev()) {
            *lane += xi * yi;
        }
    }
    let rest: f64 = a_rest.iter().zip(b_rest.iter().rev()).map(|(x, y)| x * y).sum();
    (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]) + rest
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The lanes and the remainder pair the right terms for every length around a multiple of
    /// the lane count: against the plain sums, in integers (exact in f64).
    #[test]
    fn each_term_is_paired_with_its_partner() {
        for n in 0..=13 {
            let a: Vec<f64> = (0..n).map(|j| f64::from(j + 1)).collect();
            let b: Vec<f64> = (0..n).map(|j| f64::from(100 * (j + 1) + j * j)).collect();
            let plain: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
            let mirrored: f64 = a.iter().zip(b.iter().rev()).map(|(x, y)| x * y).sum();
            assert_eq!(dot(&a, &b), plain, "n = {n}");
            assert_eq!(dot_reversed(&a, &b), mirrored, "n = {n}");
        }
        let longer: Vec<f64> = (0..20).map(f64::from).collect();
        assert_eq!(dot(&longer[..5], &longer), 0.0 + 1.0 + 4.0 + 9.0 + 16.0);
    }
}
