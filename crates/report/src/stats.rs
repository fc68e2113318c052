//! Statistics over per-seed values: mean, percentile-bootstrap intervals of a mean and of a ratio of
//! means, and the two-sided Mann–Whitney U test (exact by enumeration for small samples).
//!
//! Every function takes plain `&[f64]` and returns `None` where the statistic is undefined (too few
//! values, a zero denominator), so callers print "—" rather than `NaN`.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Resamples for the intervals in the report tables.
pub const BOOTSTRAP_RESAMPLES: usize = 10_000;

/// Seed of every bootstrap in the report, so a report is reproducible to the last digit.
pub const BOOTSTRAP_SEED: u64 = 0x006d_696d_6963; // "mimic" in ASCII

/// Above this many splits of the pooled values, [`mann_whitney_p`] uses the normal approximation.
pub const EXACT_SPLITS_MAX: u64 = 200_000;

/// A confidence interval `[lo, hi]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

impl Interval {
    /// Whether `x` lies in `[lo, hi]`.
    #[must_use]
    pub fn contains(&self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }
}

/// The arithmetic mean, `None` for an empty slice.
#[must_use]
pub fn mean(values: &[f64]) -> Option<f64> {
    if values.is_empty() {
        None
    } else {
        Some(values.iter().sum::<f64>() / values.len() as f64)
    }
}

/// The sample standard deviation (n − 1), `None` with fewer than two values.
#[must_use]
pub fn sample_sd(values: &[f64]) -> Option<f64> {
    if values.len() < 2 {
        return None;
    }
    let m = mean(values)?;
    let ss: f64 = values.iter().map(|v| (v - m) * (v - m)).sum();
    Some((ss / (values.len() - 1) as f64).sqrt())
}

/// The `q` quantile (`0..=1`) of sorted values, interpolating linearly between order statistics
/// (R's type 7).
fn quantile_sorted(sorted: &[f64], q: f64) -> f64 {
    let h = (sorted.len() - 1) as f64 * q;
    let i = h.floor() as usize;
    let j = (i + 1).min(sorted.len() - 1);
    sorted[i] + (h - i as f64) * (sorted[j] - sorted[i])
}

/// The 2.5 % and 97.5 % quantiles of `stats`, dropping non-finite entries; `None` when fewer than
/// half of them are finite.
fn percentile_interval(mut stats: Vec<f64>) -> Option<Interval> {
    let total = stats.len();
    stats.retain(|s| s.is_finite());
    if stats.is_empty() || stats.len() * 2 < total {
        return None;
    }
    stats.sort_by(f64::total_cmp);
    Some(Interval {
        lo: quantile_sorted(&stats, 0.025),
        hi: quantile_sorted(&stats, 0.975),
    })
}

/// The mean of `values` resampled with replacement.
fn resampled_mean(values: &[f64], rng: &mut ChaCha8Rng) -> f64 {
    let n = values.len();
    (0..n).map(|_| values[rng.random_range(0..n)]).sum::<f64>() / n as f64
}

/// 95 % percentile-bootstrap interval of the mean of `values`: `resamples` resamples of size n with
/// replacement, RNG `ChaCha8Rng::seed_from_u64(seed)`. `None` with fewer than two values.
#[must_use]
pub fn bootstrap_mean_ci(values: &[f64], resamples: usize, seed: u64) -> Option<Interval> {
    if values.len() < 2 || resamples == 0 {
        return None;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    percentile_interval((0..resamples).map(|_| resampled_mean(values, &mut rng)).collect())
}

/// `mean(numerator) / mean(denominator)`, `None` when either is empty or the ratio is not finite.
#[must_use]
pub fn ratio_of_means(numerator: &[f64], denominator: &[f64]) -> Option<f64> {
    let r = mean(numerator)? / mean(denominator)?;
    r.is_finite().then_some(r)
}

/// 95 % percentile-bootstrap interval of `mean(numerator) / mean(denominator)`, resampling the two
/// samples independently. `None` when either has fewer than two values, or when more than half of
/// the resampled ratios are not finite (a denominator that is mostly zero).
#[must_use]
pub fn bootstrap_ratio_ci(numerator: &[f64], denominator: &[f64], resamples: usize, seed: u64) -> Option<Interval> {
    if numerator.len() < 2 || denominator.len() < 2 || resamples == 0 {
        return None;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    percentile_interval(
        (0..resamples)
            .map(|_| resampled_mean(numerator, &mut rng) / resampled_mean(denominator, &mut rng))
            .collect(),
    )
}

/// Geometric mean of the per-pair ratios `numerator[i] / denominator[i]` (pairs: the same seed in
/// two arms), `None` when there are none or a ratio is not finite and positive. Pairing removes
/// what a seed shares between arms (its machine when seeds ran on different ones, its luck).
#[must_use]
pub fn paired_ratio(numerator: &[f64], denominator: &[f64]) -> Option<f64> {
    let logs: Vec<f64> = numerator.iter().zip(denominator).map(|(a, b)| (a / b).ln()).collect();
    if logs.is_empty() || logs.iter().any(|l| !l.is_finite()) {
        return None;
    }
    Some((logs.iter().sum::<f64>() / logs.len() as f64).exp())
}

/// 95 % percentile-bootstrap interval of [`paired_ratio`], resampling pairs; `None` with fewer than
/// two pairs.
#[must_use]
pub fn bootstrap_paired_ratio_ci(
    numerator: &[f64],
    denominator: &[f64],
    resamples: usize,
    seed: u64,
) -> Option<Interval> {
    let logs: Vec<f64> = numerator.iter().zip(denominator).map(|(a, b)| (a / b).ln()).collect();
    if logs.len() < 2 || resamples == 0 || logs.iter().any(|l| !l.is_finite()) {
        return None;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    percentile_interval((0..resamples).map(|_| resampled_mean(&logs, &mut rng).exp()).collect())
}

/// Ranks of `values` starting at 1, ties given the mean of the ranks they span (midranks).
#[must_use]
pub fn midranks(values: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let mut ranks = vec![0.0; values.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && values[order[j + 1]] == values[order[i]] {
            j += 1;
        }
        let rank = (i + j) as f64 / 2.0 + 1.0;
        for &k in &order[i..=j] {
            ranks[k] = rank;
        }
        i = j + 1;
    }
    ranks
}

/// The Mann–Whitney statistic of `x` against `y`: pairs with `x > y`, ties counting one half.
#[must_use]
pub fn mann_whitney_u(x: &[f64], y: &[f64]) -> f64 {
    x.iter()
        .flat_map(|a| y.iter().map(move |b| (a, b)))
        .map(|(a, b)| {
            if a > b {
                1.0
            } else if a == b {
                0.5
            } else {
                0.0
            }
        })
        .sum()
}

/// `C(n, k)`, saturating at `u64::MAX`.
#[must_use]
pub fn binomial(n: u64, k: u64) -> u64 {
    if k > n {
        return 0;
    }
    let k = k.min(n - k);
    let mut c: u128 = 1;
    for i in 0..k {
        c = c * u128::from(n - i) / u128::from(i + 1);
        if c > u128::from(u64::MAX) {
            return u64::MAX;
        }
    }
    c as u64
}

/// Two-sided p-value of the Mann–Whitney U test of `x` against `y`; `None` when either has fewer
/// than two values.
///
/// Exact when the pooled values have at most [`EXACT_SPLITS_MAX`] splits into groups of sizes
/// `x.len()` and `y.len()`: every split is enumerated (a permutation test on U over the midranks, so
/// ties are handled exactly), and p is the fraction of splits whose |U − n₁n₂/2| is at least the
/// observed one. Otherwise the normal approximation with tie-corrected variance and a continuity
/// correction of ½.
#[must_use]
pub fn mann_whitney_p(x: &[f64], y: &[f64]) -> Option<f64> {
    let (n1, n2) = (x.len(), y.len());
    if n1 < 2 || n2 < 2 {
        return None;
    }
    let pooled: Vec<f64> = x.iter().chain(y).copied().collect();
    let ranks = midranks(&pooled);
    let centre = (n1 * n2) as f64 / 2.0;
    let offset = (n1 * (n1 + 1)) as f64 / 2.0;
    let observed = (ranks[..n1].iter().sum::<f64>() - offset - centre).abs();
    if binomial((n1 + n2) as u64, n1 as u64) <= EXACT_SPLITS_MAX {
        Some(exact_p(&ranks, n1, offset + centre, observed))
    } else {
        Some(normal_p(&pooled, n1, n2, observed))
    }
}

/// Fraction of the `n1`-subsets of `ranks` whose rank sum is at least `observed` from `centre`.
fn exact_p(ranks: &[f64], n1: usize, centre: f64, observed: f64) -> f64 {
    // Rank sums are multiples of ½; the tolerance only absorbs rounding.
    let threshold = observed - 1e-9;
    let n = ranks.len();
    let mut idx: Vec<usize> = (0..n1).collect();
    let (mut extreme, mut total) = (0_u64, 0_u64);
    loop {
        let sum: f64 = idx.iter().map(|&i| ranks[i]).sum();
        total += 1;
        if (sum - centre).abs() >= threshold {
            extreme += 1;
        }
        // Next combination in lexicographic order.
        let Some(i) = (0..n1).rev().find(|&i| idx[i] < n - n1 + i) else {
            break;
        };
        idx[i] += 1;
        for j in i + 1..n1 {
            idx[j] = idx[j - 1] + 1;
        }
    }
    extreme as f64 / total as f64
}

/// Normal approximation: z = (|U − n₁n₂/2| − ½) / σ with the tie-corrected σ.
fn normal_p(pooled: &[f64], n1: usize, n2: usize, observed: f64) -> f64 {
    let n = (n1 + n2) as f64;
    let mut sorted = pooled.to_vec();
    sorted.sort_by(f64::total_cmp);
    let mut ties = 0.0;
    let mut i = 0;
    while i < sorted.len() {
        let j = sorted[i..].iter().take_while(|&&v| v == sorted[i]).count();
        let t = j as f64;
        ties += t * t * t - t;
        i += j;
    }
    let var = (n1 * n2) as f64 / 12.0 * ((n + 1.0) - ties / (n * (n - 1.0)));
    if var <= 0.0 {
        return 1.0;
    }
    let z = ((observed - 0.5) / var.sqrt()).max(0.0);
    erfc(z / std::f64::consts::SQRT_2).min(1.0)
}

/// The complementary error function (Numerical Recipes' Chebyshev fit, relative error < 1.2e-7).
#[must_use]
pub fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98 + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let r = t * poly.exp();
    if x >= 0.0 { r } else { 2.0 - r }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn mann_whitney_separated_samples_give_two_of_twenty() {
        let p = mann_whitney_p(&[1.0, 2.0, 3.0], &[4.0, 5.0, 6.0]).unwrap();
        assert!(close(p, 0.1, 1e-12), "{p}");
        // Symmetric in the order of the arguments.
        let q = mann_whitney_p(&[4.0, 5.0, 6.0], &[1.0, 2.0, 3.0]).unwrap();
        assert!(close(q, 0.1, 1e-12), "{q}");
    }

    #[test]
    fn mann_whitney_identical_samples_give_one() {
        let p = mann_whitney_p(&[2.0, 2.0, 2.0], &[2.0, 2.0, 2.0, 2.0]).unwrap();
        assert!(close(p, 1.0, 1e-12), "{p}");
    }

    #[test]
    fn mann_whitney_tied_case_matches_hand_enumeration() {
        // Pooled midranks 1, 3, 3, 3, 5, 6; x holds ranks {1, 3, 3}, sum 7, centre 10.5. Of the 20
        // splits, sums ≤ 7 (1 + 3 + 3: three ways) and ≥ 14 (3 + 5 + 6: three ways) are as extreme.
        let (x, y) = ([1.0, 2.0, 2.0], [2.0, 3.0, 4.0]);
        assert_eq!(
            midranks(&[1.0, 2.0, 2.0, 2.0, 3.0, 4.0]),
            vec![1.0, 3.0, 3.0, 3.0, 5.0, 6.0]
        );
        assert!(close(mann_whitney_u(&x, &y), 1.0, 1e-12));
        let p = mann_whitney_p(&x, &y).unwrap();
        assert!(close(p, 0.3, 1e-12), "{p}");
    }

    #[test]
    fn mann_whitney_large_samples_use_the_normal_approximation() {
        // x = 1..=20, y = 11..=30: 45 pairs with x > y and 10 ties, so U = 50, centre 200. Ten tied
        // pairs: Σ(t³ − t) = 60, σ² = 20·20/12 · (41 − 60/(40·39)); z = (150 − 0.5)/σ ≈ 4.0459,
        // p = erfc(z/√2) = 5.21255e-5 (5.25495e-5 without the tie correction).
        let x: Vec<f64> = (1..=20).map(f64::from).collect();
        let y: Vec<f64> = (11..=30).map(f64::from).collect();
        assert!(binomial(40, 20) > EXACT_SPLITS_MAX);
        assert!(close(mann_whitney_u(&x, &y), 50.0, 1e-12));
        let p = mann_whitney_p(&x, &y).unwrap();
        assert!(close(p, 5.212_549_62e-5, 1e-10), "{p}");
    }

    #[test]
    fn exact_and_normal_roughly_agree_at_moderate_sizes() {
        // 8 vs 8 (12,870 splits: exact); the approximation should be within a few hundredths.
        let x = [1.0, 2.0, 4.0, 5.0, 7.0, 9.0, 10.0, 12.0];
        let y = [3.0, 6.0, 8.0, 11.0, 13.0, 14.0, 15.0, 16.0];
        let exact = mann_whitney_p(&x, &y).unwrap();
        let pooled: Vec<f64> = x.iter().chain(&y).copied().collect();
        let observed = (mann_whitney_u(&x, &y) - 32.0).abs();
        let approx = normal_p(&pooled, 8, 8, observed);
        assert!(exact > 0.02 && exact < 0.2, "{exact}");
        assert!(close(exact, approx, 0.02), "{exact} vs {approx}");
    }

    #[test]
    fn mann_whitney_needs_two_per_arm() {
        assert_eq!(mann_whitney_p(&[1.0], &[2.0, 3.0]), None);
    }

    #[test]
    fn erfc_matches_tabulated_values() {
        assert!(close(erfc(0.0), 1.0, 1e-7));
        assert!(close(erfc(1.0), 0.157_299_207, 1e-7));
        assert!(close(erfc(-1.0), 1.842_700_793, 1e-7));
        assert!(close(erfc(1.959_964 / std::f64::consts::SQRT_2), 0.05, 1e-6));
    }

    #[test]
    fn binomial_counts_splits() {
        assert_eq!(binomial(6, 3), 20);
        assert_eq!(binomial(10, 5), 252);
        assert_eq!(binomial(5, 0), 1);
        assert_eq!(binomial(200, 100), u64::MAX);
    }

    #[test]
    fn bootstrap_of_a_constant_is_that_constant() {
        // Equal up to the rounding of summing five 0.42s.
        let ci = bootstrap_mean_ci(&[0.42; 5], BOOTSTRAP_RESAMPLES, 1).unwrap();
        assert!(close(ci.lo, 0.42, 1e-15) && close(ci.hi, 0.42, 1e-15), "{ci:?}");
        assert_eq!(bootstrap_mean_ci(&[0.42], BOOTSTRAP_RESAMPLES, 1), None);
    }

    #[test]
    fn bootstrap_of_a_large_sample_matches_the_normal_interval() {
        // Irwin–Hall: the sum of 12 uniforms minus 6 is close to standard normal.
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let values: Vec<f64> = (0..400)
            .map(|_| 3.0 + (0..12).map(|_| rng.random::<f64>()).sum::<f64>() - 6.0)
            .collect();
        let m = mean(&values).unwrap();
        let half = 1.96 * sample_sd(&values).unwrap() / 20.0;
        let ci = bootstrap_mean_ci(&values, BOOTSTRAP_RESAMPLES, BOOTSTRAP_SEED).unwrap();
        assert!(close(half, 0.098, 0.015), "{half}");
        assert!(close(ci.lo, m - half, 0.015), "{ci:?} vs {m} ± {half}");
        assert!(close(ci.hi, m + half, 0.015), "{ci:?} vs {m} ± {half}");
    }

    #[test]
    fn bootstrap_is_reproducible_for_a_seed() {
        let v = [0.1, 0.5, 0.2, 0.9, 0.4];
        let a = bootstrap_mean_ci(&v, 1000, 3).unwrap();
        assert_eq!(a, bootstrap_mean_ci(&v, 1000, 3).unwrap());
        assert!(a.lo < a.hi && a.lo >= 0.1 && a.hi <= 0.9);
    }

    #[test]
    fn ratio_interval_contains_the_true_ratio() {
        // numerator = 2 × denominator value by value: the true ratio of means is 2.
        let den: Vec<f64> = (0..30).map(|i| 1.0 + 0.02 * f64::from(i % 10) - 0.09).collect();
        let num: Vec<f64> = den.iter().map(|d| 2.0 * d).collect();
        assert!(close(ratio_of_means(&num, &den).unwrap(), 2.0, 1e-12));
        let ci = bootstrap_ratio_ci(&num, &den, BOOTSTRAP_RESAMPLES, BOOTSTRAP_SEED).unwrap();
        assert!(ci.contains(2.0), "{ci:?}");
        assert!(ci.lo > 1.9 && ci.hi < 2.1 && ci.hi - ci.lo > 0.01, "{ci:?}");
        // Constant samples: the ratio is exact.
        let c = bootstrap_ratio_ci(&[3.0, 3.0, 3.0], &[1.5, 1.5], 100, 1).unwrap();
        assert!(close(c.lo, 2.0, 1e-12) && close(c.hi, 2.0, 1e-12), "{c:?}");
    }

    /// Pairs that share a factor (a seed's machine) give that factor's ratio exactly, where the
    /// unpaired ratio of means is pulled around by the spread between pairs.
    #[test]
    fn paired_ratio_removes_what_each_pair_shares() {
        let base = [10.0, 20.0, 40.0];
        let arm: Vec<f64> = base.iter().map(|b| 0.5 * b).collect();
        assert!((paired_ratio(&arm, &base).unwrap() - 0.5).abs() < 1e-12);
        let ci = bootstrap_paired_ratio_ci(&arm, &base, 2000, 1).unwrap();
        assert!((ci.lo - 0.5).abs() < 1e-12 && (ci.hi - 0.5).abs() < 1e-12);
        // Negative control: unpaired, the between-pair spread widens the interval far beyond 0.5.
        let unpaired = bootstrap_ratio_ci(&arm, &base, 2000, 1).unwrap();
        assert!(unpaired.hi - unpaired.lo > 0.3, "{unpaired:?}");
        // By hand: ratios 0.5 and 2 have geometric mean 1.
        assert!((paired_ratio(&[1.0, 4.0], &[2.0, 2.0]).unwrap() - 1.0).abs() < 1e-12);
        assert_eq!(paired_ratio(&[1.0], &[0.0]), None);
        assert_eq!(bootstrap_paired_ratio_ci(&[1.0], &[2.0], 100, 1), None);
    }

    #[test]
    fn ratio_with_a_zero_denominator_is_undefined() {
        assert_eq!(ratio_of_means(&[1.0, 2.0], &[0.0, 0.0]), None);
        assert_eq!(bootstrap_ratio_ci(&[1.0, 2.0], &[0.0, 0.0], 100, 1), None);
    }
}
