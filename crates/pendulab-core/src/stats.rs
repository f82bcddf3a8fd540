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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rule_needs_more_points_than_targets_and_each_last_one_small() {
        assert!(!settled(&[1e-5], 1, 1e-3), "one point is not a trend");
        assert!(settled(&[0.1, 1e-5], 1, 1e-3));
        assert!(!settled(&[0.1, 1e-5, 2e-3], 1, 1e-3));
        assert!(!settled(&[0.1, 2e-3, 1e-5], 2, 1e-3), "both targets must be reached");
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
