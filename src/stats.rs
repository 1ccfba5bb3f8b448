//! The paired tests of the study report and the cueing comparison: the exact sign test of wins
//! against losses, the exact McNemar test of trips, the median and the seeded bootstrap
//! interval of a median.

/// Two-sided exact binomial test of `k` successes in `n` trials at p = 1/2: the probability,
/// under a fair coin, of an outcome at least as far from n/2 as `k` (the sum of the point
/// probabilities no larger than that of `k`, which for p = 1/2 is the doubled smaller tail),
/// capped at 1. `n = 0` gives 1.
pub fn binomial_two_sided_p(k: u64, n: u64) -> f64 {
    if n == 0 {
        return 1.0;
    }
    let tail = k.min(n - k);
    // Point probabilities in logs: C(n, i) / 2^n overflows nothing this way for any n.
    let ln_half_n = n as f64 * std::f64::consts::LN_2;
    let mut ln_c = 0.0; // ln C(n, 0)
    let mut sum = 0.0;
    for i in 0..=tail {
        if i > 0 {
            ln_c += ((n - i + 1) as f64).ln() - (i as f64).ln();
        }
        sum += (ln_c - ln_half_n).exp();
    }
    // Both tails; when k is exactly n/2 the two tails share the middle term.
    let p = if 2 * tail == n {
        2.0 * sum - (ln_c - ln_half_n).exp()
    } else {
        2.0 * sum
    };
    p.min(1.0)
}

/// The sign test of paired comparisons: `wins` against `losses`, ties left out.
pub fn sign_test_p(wins: usize, losses: usize) -> f64 {
    binomial_two_sided_p(wins as u64, (wins + losses) as u64)
}

/// McNemar's exact test of paired binary outcomes: `only_a` pairs where only A tripped and
/// `only_b` where only B did (the pairs where both or neither did carry no information).
pub fn mcnemar_exact_p(only_a: usize, only_b: usize) -> f64 {
    binomial_two_sided_p(only_a as u64, (only_a + only_b) as u64)
}

/// Bootstrap resamples per interval.
pub const RESAMPLES: usize = 2000;

/// The median, with infinities kept (a run that only one side completed): of an even count
/// with an infinite middle value, the upper one.
pub fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        let (a, b) = (v[n / 2 - 1], v[n / 2]);
        if a.is_infinite() || b.is_infinite() {
            b
        } else {
            0.5 * (a + b)
        }
    }
}

/// The 2.5 % and 97.5 % quantiles of the median of `values` over [`RESAMPLES`] resamples
/// drawn with replacement by a splitmix64 generator from `seed` (NaN for fewer than two).
pub fn bootstrap_median_interval(values: &[f64], seed: u64) -> [f64; 2] {
    let mut state = seed ^ 0x9E37_79B9_7F4A_7C15;
    let mut next = || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    };
    let n = values.len();
    if n < 2 {
        return [f64::NAN; 2];
    }
    let mut medians: Vec<f64> = (0..RESAMPLES)
        .map(|_| {
            let mut s: Vec<f64> = (0..n)
                .map(|_| values[(next() % n as u64) as usize])
                .collect();
            median(&mut s)
        })
        .collect();
    medians.sort_by(f64::total_cmp);
    let q = |p: f64| medians[((medians.len() - 1) as f64 * p).round() as usize];
    [q(0.025), q(0.975)]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// C(n, k) / 2^n summed by hand, in exact integers.
    fn exact_two_sided(k: u64, n: u64) -> f64 {
        let c = |n: u64, k: u64| -> f64 {
            (0..k).fold(1u128, |acc, i| acc * u128::from(n - i) / u128::from(i + 1)) as f64
        };
        let pk = c(n, k);
        let total: f64 = (0..=n)
            .map(|i| c(n, i))
            .filter(|p| *p <= pk * (1.0 + 1e-12))
            .sum();
        (total / 2f64.powi(n as i32)).min(1.0)
    }

    #[test]
    fn the_binomial_test_matches_the_textbook_values() {
        // 9 of 10: 2 (1 + 10) / 1024 = 0.021484375; 0 of 5: 2 / 32.
        assert!((binomial_two_sided_p(9, 10) - 22.0 / 1024.0).abs() < 1e-15);
        assert!((binomial_two_sided_p(0, 5) - 2.0 / 32.0).abs() < 1e-15);
        // A balanced outcome is no evidence at all.
        assert_eq!(binomial_two_sided_p(5, 10), 1.0);
        assert_eq!(binomial_two_sided_p(0, 0), 1.0);
        for n in [1, 2, 7, 20, 41, 60] {
            for k in 0..=n {
                let (a, b) = (binomial_two_sided_p(k, n), exact_two_sided(k, n));
                assert!((a - b).abs() < 1e-12 * b.max(1e-300), "{k}/{n}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn sign_and_mcnemar_are_the_binomial_of_their_discordant_counts() {
        assert_eq!(sign_test_p(9, 1), binomial_two_sided_p(9, 10));
        assert_eq!(mcnemar_exact_p(1, 9), binomial_two_sided_p(1, 10));
        // A thousand pairs leave no overflow behind: 600 of 1000 is p ~ 2.7e-10.
        let p = sign_test_p(600, 400);
        assert!(p > 1e-10 && p < 1e-9, "{p}");
    }

    #[test]
    fn the_bootstrap_interval_holds_the_median_and_is_seeded() {
        let v = [0.5, 0.7, 0.9, 1.1, 0.6, 0.8, 1.3];
        let [lo, hi] = bootstrap_median_interval(&v, 7);
        assert_eq!(median(&mut v.to_vec()), 0.8);
        assert!(lo <= 0.8 && 0.8 <= hi && lo >= 0.5 && hi <= 1.3);
        assert_eq!(bootstrap_median_interval(&v, 7), [lo, hi]);
        assert!(bootstrap_median_interval(&[1.0], 7)[0].is_nan());
        let mut inf = [1.0, f64::INFINITY, f64::INFINITY];
        assert_eq!(median(&mut inf), f64::INFINITY);
    }
}
