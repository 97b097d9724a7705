//! Statistics that decide a timing claim: the median of paired ratios over rounds
//! and its 95% confidence interval by the bootstrap (percentile method), with a
//! fixed seed so that the same samples give the same interval.

use crate::rays::Rng;

/// A median with its 95% confidence interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    /// The median.
    pub median: f64,
    /// The 2.5th percentile of the bootstrap medians.
    pub lo: f64,
    /// The 97.5th percentile of the bootstrap medians.
    pub hi: f64,
}

impl Interval {
    /// Does the interval hold `x`?
    pub fn contains(&self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }
}

/// The median of `v` (of the two middle values, their mean); NaN for none.
pub fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    match n {
        0 => f64::NAN,
        _ if n % 2 == 1 => v[n / 2],
        _ => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// Bootstrap resamples.
const RESAMPLES: usize = 4000;

/// The median of the ratios `num[i] / den[i]`, each pair from one round, and its
/// 95% confidence interval: the rounds resampled with replacement.
pub fn paired_ratio(num: &[f64], den: &[f64]) -> Interval {
    let ratios: Vec<f64> = num.iter().zip(den).map(|(n, d)| n / d).collect();
    let median_all = median(&ratios);
    if ratios.len() < 2 {
        return Interval { median: median_all, lo: median_all, hi: median_all };
    }
    let mut rng = Rng::new(0x5eed);
    let mut medians: Vec<f64> = (0..RESAMPLES)
        .map(|_| {
            let sample: Vec<f64> =
                (0..ratios.len()).map(|_| ratios[(rng.next_u64() % ratios.len() as u64) as usize]).collect();
            median(&sample)
        })
        .collect();
    medians.sort_by(f64::total_cmp);
    let at = |q: f64| medians[((q * (RESAMPLES - 1) as f64).round() as usize).min(RESAMPLES - 1)];
    Interval { median: median_all, lo: at(0.025), hi: at(0.975) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn medians_and_intervals() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(median(&[]).is_nan());
        // Equal times: the ratio is 1 with no spread.
        let same = paired_ratio(&[2.0; 5], &[2.0; 5]);
        assert_eq!((same.median, same.lo, same.hi), (1.0, 1.0, 1.0));
        // Ratios spread about 0.8: the interval holds the median, not 1.
        let num = [0.78, 0.80, 0.81, 0.79, 0.82, 0.80, 0.77];
        let i = paired_ratio(&num, &[1.0; 7]);
        assert_eq!(i.median, 0.80);
        assert!(i.contains(0.80) && !i.contains(1.0) && i.lo >= 0.77 && i.hi <= 0.82, "{i:?}");
        // The same samples give the same interval.
        assert_eq!(paired_ratio(&num, &[1.0; 7]), i);
    }
}
