//! The paper's statistics (SPEC 9): one-way ANOVA, Student's t-tests, Holm-Bonferroni.

use serde::Serialize;
use statrs::distribution::{ContinuousCDF, FisherSnedecor, StudentsT};

/// Which test a result is of (`stats.json`'s `kind`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub(crate) enum TestKind {
    /// One-way ANOVA: an F statistic.
    #[serde(rename = "anova")]
    Anova,
    /// Two-sample t-test, pooled variance.
    #[serde(rename = "t")]
    T,
    /// Paired t-test.
    #[serde(rename = "paired-t")]
    PairedT,
}

/// A test's result, as `stats.json` holds it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub(crate) struct TestResult {
    pub(crate) name: String,
    pub(crate) kind: TestKind,
    pub(crate) groups: Vec<String>,
    pub(crate) means: Vec<f64>,
    /// F for ANOVA, t for t-tests.
    pub(crate) statistic: f64,
    pub(crate) df: Vec<f64>,
    pub(crate) p: f64,
    /// Holm-Bonferroni adjusted p within its family, when it belongs to one.
    pub(crate) p_holm: Option<f64>,
}

/// The arithmetic mean (NaN when empty).
pub(crate) fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// The standard error of the mean of `x` (sample standard deviation over the square root of
/// its length); `None` for fewer than two values.
pub(crate) fn standard_error(x: &[f64]) -> Option<f64> {
    (x.len() >= 2).then(|| (var(x) / x.len() as f64).sqrt())
}

/// The sample standard deviation of `x`; `None` for fewer than two values.
pub(crate) fn sample_sd(x: &[f64]) -> Option<f64> {
    (x.len() >= 2).then(|| var(x).sqrt())
}

/// Pearson's correlation of `x` and `y`; `None` when either has no spread (or fewer than two
/// pairs), where it is undefined.
pub(crate) fn pearson(x: &[f64], y: &[f64]) -> Option<f64> {
    let n = x.len().min(y.len());
    if n < 2 {
        return None;
    }
    let (mx, my) = (mean(&x[..n]), mean(&y[..n]));
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx).powi(2);
        syy += (b - my).powi(2);
    }
    (sxx > 0.0 && syy > 0.0).then(|| sxy / (sxx * syy).sqrt())
}

/// The `q`-quantile of `sorted` (ascending), interpolated linearly between the two nearest
/// ranks (R's type 7); `None` when it is empty.
pub(crate) fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let pos = q * (sorted.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    Some(sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64))
}

/// A share as a percentage with `decimals` decimals: `percent(0.514, 1)` is `51.4%`.
pub(crate) fn percent(share: f64, decimals: usize) -> String {
    format!("{:.*}%", decimals, 100.0 * share)
}

fn var(x: &[f64]) -> f64 {
    let m = mean(x);
    x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (x.len() as f64 - 1.0)
}

/// One-way ANOVA: `(F, df_between, df_within, p)`. `None` with fewer than two groups, a group
/// without data, or no degrees of freedom within groups.
pub(crate) fn anova(groups: &[Vec<f64>]) -> Option<(f64, f64, f64, f64)> {
    let k = groups.len();
    let n: usize = groups.iter().map(Vec::len).sum();
    if k < 2 || groups.iter().any(Vec::is_empty) || n <= k {
        return None;
    }
    let grand = groups.iter().flatten().sum::<f64>() / n as f64;
    let ssb: f64 = groups
        .iter()
        .map(|g| g.len() as f64 * (mean(g) - grand).powi(2))
        .sum();
    let ssw: f64 = groups
        .iter()
        .map(|g| {
            let m = mean(g);
            g.iter().map(|v| (v - m).powi(2)).sum::<f64>()
        })
        .sum();
    let (d1, d2) = ((k - 1) as f64, (n - k) as f64);
    if ssw == 0.0 {
        return Some(if ssb == 0.0 {
            (f64::NAN, d1, d2, 1.0)
        } else {
            (f64::INFINITY, d1, d2, 0.0)
        });
    }
    let f = (ssb / d1) / (ssw / d2);
    let p = FisherSnedecor::new(d1, d2).ok()?.sf(f);
    Some((f, d1, d2, p))
}

fn two_sided_t(t: f64, df: f64) -> Option<f64> {
    if t.is_nan() {
        return Some(1.0);
    }
    if t.is_infinite() {
        return Some(0.0);
    }
    Some(2.0 * StudentsT::new(0.0, 1.0, df).ok()?.sf(t.abs()))
}

/// Student's two-sample t-test with pooled variance: `(t, df, two-sided p)`.
pub(crate) fn t_test(a: &[f64], b: &[f64]) -> Option<(f64, f64, f64)> {
    let (n1, n2) = (a.len() as f64, b.len() as f64);
    if a.len() < 2 || b.len() < 2 {
        return None;
    }
    let df = n1 + n2 - 2.0;
    let sp2 = ((n1 - 1.0) * var(a) + (n2 - 1.0) * var(b)) / df;
    let diff = mean(a) - mean(b);
    let t = if sp2 == 0.0 {
        if diff == 0.0 {
            f64::NAN
        } else {
            diff.signum() * f64::INFINITY
        }
    } else {
        diff / (sp2 * (1.0 / n1 + 1.0 / n2)).sqrt()
    };
    Some((t, df, two_sided_t(t, df)?))
}

/// Paired t-test on `a[i] - b[i]`: `(t, df, two-sided p)`.
pub(crate) fn paired_t_test(a: &[f64], b: &[f64]) -> Option<(f64, f64, f64)> {
    if a.len() != b.len() || a.len() < 2 {
        return None;
    }
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    let n = d.len() as f64;
    let (m, v) = (mean(&d), var(&d));
    let t = if v == 0.0 {
        if m == 0.0 {
            f64::NAN
        } else {
            m.signum() * f64::INFINITY
        }
    } else {
        m / (v / n).sqrt()
    };
    Some((t, n - 1.0, two_sided_t(t, n - 1.0)?))
}

/// Holm-Bonferroni adjusted p-values, in the input's order.
pub(crate) fn holm(p: &[f64]) -> Vec<f64> {
    let m = p.len();
    let mut idx: Vec<usize> = (0..m).collect();
    idx.sort_by(|&i, &j| p[i].total_cmp(&p[j]));
    let mut out = vec![0.0; m];
    let mut running = 0.0f64;
    for (rank, &i) in idx.iter().enumerate() {
        let adj = ((m - rank) as f64 * p[i]).min(1.0);
        running = running.max(adj);
        out[i] = running;
    }
    out
}

/// SPEC 9's stars: * p < .05, ** p < .01, *** p < .005.
pub(crate) fn stars(p: f64) -> &'static str {
    if p < 0.005 {
        "***"
    } else if p < 0.01 {
        "**"
    } else if p < 0.05 {
        "*"
    } else {
        ""
    }
}

/// Eta squared of a one-way design: the share of the total sum of squares between groups.
/// `None` with fewer than two groups, an empty group, or no variation at all.
pub(crate) fn eta_squared(groups: &[Vec<f64>]) -> Option<f64> {
    let n: usize = groups.iter().map(Vec::len).sum();
    if groups.len() < 2 || groups.iter().any(Vec::is_empty) {
        return None;
    }
    let grand = groups.iter().flatten().sum::<f64>() / n as f64;
    let sst: f64 = groups.iter().flatten().map(|v| (v - grand).powi(2)).sum();
    let ssb: f64 = groups
        .iter()
        .map(|g| g.len() as f64 * (mean(g) - grand).powi(2))
        .sum();
    (sst > 0.0).then(|| ssb / sst)
}

/// Cohen's d of `a` against `b`: the difference of the means over the pooled standard
/// deviation. `None` with fewer than two values in a group or no variation.
pub(crate) fn cohens_d(a: &[f64], b: &[f64]) -> Option<f64> {
    let (na, nb) = (a.len() as f64, b.len() as f64);
    if a.len() < 2 || b.len() < 2 {
        return None;
    }
    let pooled = (((na - 1.0) * var(a) + (nb - 1.0) * var(b)) / (na + nb - 2.0)).sqrt();
    (pooled > 0.0).then(|| (mean(a) - mean(b)) / pooled)
}

/// The Wilson score interval of `k` successes in `n` trials at 95%: `(low, high)`.
pub(crate) fn wilson_95(k: u32, n: u32) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let z = 1.959_963_984_540_054_f64;
    let (k, n) = (f64::from(k), f64::from(n));
    let p = k / n;
    let denom = 1.0 + z * z / n;
    let centre = (p + z * z / (2.0 * n)) / denom;
    let half = z * ((p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt()) / denom;
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn anova_matches_a_hand_worked_example() {
        // Means 5, 9, 10, grand mean 8: SSB = 6 (9 + 1 + 4) = 84, SSW = 16 + 24 + 28 = 68,
        // F = (84 / 2) / (68 / 15) = 630 / 68; for df1 = 2, P(F > f) = (1 + 2 f / 15)^(-15/2).
        let g = vec![
            vec![6.0, 8.0, 4.0, 5.0, 3.0, 4.0],
            vec![8.0, 12.0, 9.0, 11.0, 6.0, 8.0],
            vec![13.0, 9.0, 11.0, 8.0, 7.0, 12.0],
        ];
        let (f, d1, d2, p) = anova(&g).unwrap();
        let f_hand = 630.0 / 68.0;
        assert!((f - f_hand).abs() < 1e-9, "F {f}");
        assert_eq!((d1, d2), (2.0, 15.0));
        let p_hand = (1.0 + 2.0 * f_hand / 15.0).powf(-7.5);
        assert!((p - p_hand).abs() < 1e-9, "p {p} vs {p_hand}");
    }

    #[test]
    fn t_tests_match_hand_worked_examples() {
        // [1, 2] vs [4, 6]: sp^2 = (0.5 + 2) / 2 = 1.25, t = -3.5 / sqrt(1.25), df 2;
        // for df 2 the two-sided p is 1 - |t| / sqrt(2 + t^2).
        let (t, df, p) = t_test(&[1.0, 2.0], &[4.0, 6.0]).unwrap();
        let t_hand = -3.5 / 1.25f64.sqrt();
        assert!((t - t_hand).abs() < 1e-9);
        assert_eq!(df, 2.0);
        assert!(
            (p - (1.0 - t_hand.abs() / (2.0 + t_hand * t_hand).sqrt())).abs() < 1e-9,
            "p {p}"
        );
        // Paired: differences [1, 2, 6]: mean 3, var 7, t = 3 / sqrt(7 / 3), df 2.
        let (t, df, p) = paired_t_test(&[2.0, 4.0, 9.0], &[1.0, 2.0, 3.0]).unwrap();
        let t_hand = 3.0 / (7.0f64 / 3.0).sqrt();
        assert!((t - t_hand).abs() < 1e-9 && df == 2.0);
        assert!((p - (1.0 - t_hand / (2.0 + t_hand * t_hand).sqrt())).abs() < 1e-9);
    }

    #[test]
    fn holm_bonferroni_on_a_known_list() {
        let adj = holm(&[0.01, 0.04, 0.03, 0.005]);
        let want = [0.03, 0.06, 0.06, 0.02];
        for (a, w) in adj.iter().zip(want) {
            assert!((a - w).abs() < 1e-12, "{adj:?}");
        }
        assert_eq!(holm(&[0.5, 0.9]), vec![1.0, 1.0]);
        assert_eq!(stars(0.004), "***");
        assert_eq!(stars(0.007), "**");
        assert_eq!(stars(0.03), "*");
        assert_eq!(stars(0.2), "");
    }

    #[test]
    fn effect_sizes_and_the_wilson_interval_match_hand_values() {
        // Two groups {1, 2, 3} and {4, 5, 6}: SSB = 13.5, SST = 17.5.
        let g = vec![vec![1.0, 2.0, 3.0], vec![4.0, 5.0, 6.0]];
        assert!((eta_squared(&g).unwrap() - 13.5 / 17.5).abs() < 1e-12);
        // Means 5 and 2, pooled sd 1: d = 3.
        assert!((cohens_d(&[4.0, 5.0, 6.0], &[1.0, 2.0, 3.0]).unwrap() - 3.0).abs() < 1e-12);
        assert_eq!(eta_squared(&[vec![1.0, 1.0], vec![1.0]]), None);
        assert_eq!(cohens_d(&[1.0], &[2.0, 3.0]), None);
        // Wilson (1927): 8 of 10 at 95% is [0.490, 0.943].
        let (lo, hi) = wilson_95(8, 10);
        assert!(
            (lo - 0.4902).abs() < 1e-3 && (hi - 0.9433).abs() < 1e-3,
            "{lo} {hi}"
        );
        assert_eq!(wilson_95(0, 0), (0.0, 1.0));
        let (lo, hi) = wilson_95(0, 20);
        assert!(lo == 0.0 && (hi - 0.1611).abs() < 1e-3, "{hi}");
    }
}
