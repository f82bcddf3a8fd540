//! The run's rules that every front end shares: when a section has converged, and the
//! median of a set of figures.

/// The convergence rule: more than `m` section points, and each of the last `m` (one
/// per target of the sequence) has `||eta - eta_f||_Q` below `tolerance`.
pub fn settled(errors: &[f64], m: usize, tolerance: f64) -> bool {
    let m = m.max(1);
    errors.len() > m && errors[errors.len() - m..].iter().all(|e| *e < tolerance)
}

/// The index of the first section point from which every error stays below
/// `tolerance` (the settling point), if the run [`settled`].
pub fn settling_index(errors: &[f64], m: usize, tolerance: f64) -> Option<usize> {
    settled(errors, m, tolerance).then(|| {
        errors
            .iter()
            .rposition(|e| *e >= tolerance)
            .map_or(0, |k| k + 1)
    })
}

/// The median of `values` (sorted in place); 0 when empty.
pub fn median(values: &mut [f64]) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

/// The median and maximum of a stream of positive figures (decision times) in bounded
/// memory: exact for the first [`Self::EXACT`] values, then from a histogram with bins
/// 0.5 % wide (so the median is within 0.5 %), whatever the run's length.
#[derive(Clone, Debug, Default)]
pub struct StreamingMedian {
    exact: Vec<f64>,
    bins: Vec<u32>,
    count: u64,
    max: f64,
}

impl StreamingMedian {
    /// Values kept exactly before the histogram takes over.
    pub const EXACT: usize = 1 << 16;
    const LO: f64 = 1e-3;
    const RATIO: f64 = 1.005;
    const BINS: usize = 6000;

    /// An empty accumulator with room for `n` exact values.
    pub fn with_capacity(n: usize) -> Self {
        Self {
            exact: Vec::with_capacity(n.min(Self::EXACT)),
            ..Self::default()
        }
    }

    fn bin(v: f64) -> usize {
        if v <= Self::LO {
            0
        } else {
            ((v / Self::LO).ln() / Self::RATIO.ln())
                .floor()
                .min(Self::BINS as f64 - 1.0) as usize
        }
    }

    /// Add a value.
    pub fn push(&mut self, v: f64) {
        self.count += 1;
        self.max = self.max.max(v);
        if self.bins.is_empty() && self.exact.len() < Self::EXACT {
            self.exact.push(v);
            return;
        }
        if self.bins.is_empty() {
            self.bins = vec![0; Self::BINS];
            for x in std::mem::take(&mut self.exact) {
                self.bins[Self::bin(x)] += 1;
            }
        }
        self.bins[Self::bin(v)] += 1;
    }

    /// Values seen.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// The largest value (0 when empty).
    pub fn max(&self) -> f64 {
        self.max
    }

    /// The median (0 when empty).
    pub fn median(&self) -> f64 {
        if self.bins.is_empty() {
            return median(&mut self.exact.clone());
        }
        let half = self.count.div_ceil(2);
        let mut seen = 0u64;
        for (i, n) in self.bins.iter().enumerate() {
            seen += *n as u64;
            if seen >= half {
                return Self::LO * Self::RATIO.powf(i as f64 + 0.5);
            }
        }
        self.max
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streaming_median_is_exact_then_within_half_a_percent_in_bounded_memory() {
        let mut s = StreamingMedian::default();
        for v in [3.0, 1.0, 2.0] {
            s.push(v);
        }
        assert_eq!(s.median(), 2.0);
        assert_eq!(s.max(), 3.0);
        let mut big = StreamingMedian::default();
        let n = 3 * StreamingMedian::EXACT as u64;
        for i in 0..n {
            big.push(10.0 + (i % 1000) as f64 / 100.0);
        }
        assert_eq!(big.count(), n);
        assert!(big.exact.is_empty() && big.bins.len() == StreamingMedian::BINS);
        assert!(
            (big.median() - 15.0).abs() < 0.005 * 15.0,
            "{}",
            big.median()
        );
        assert_eq!(big.max(), 10.0 + 999.0 / 100.0);
    }

    #[test]
    fn the_rule_needs_more_points_than_targets_and_each_last_one_small() {
        assert!(!settled(&[1e-5], 1, 1e-3), "one point is not a trend");
        assert!(settled(&[0.1, 1e-5], 1, 1e-3));
        assert!(!settled(&[0.1, 1e-5, 2e-3], 1, 1e-3));
        assert!(
            !settled(&[0.1, 2e-3, 1e-5], 2, 1e-3),
            "both targets must be reached"
        );
        assert_eq!(settling_index(&[0.1, 2e-3, 1e-4, 1e-5], 1, 1e-3), Some(2));
        assert_eq!(settling_index(&[0.1, 2e-3], 1, 1e-3), None);
    }

    #[test]
    fn median_of_odd_and_even_sets() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
        assert_eq!(median(&mut []), 0.0);
    }
}
