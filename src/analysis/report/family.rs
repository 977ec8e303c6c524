//! One family of the paper's tests (SPEC 9): a one-way ANOVA over some groups and the pairwise
//! Student t-tests among them, Holm-Bonferroni adjusted within the family. The pairs are always
//! computed and kept in `stats.json`; a finding reads them only where the ANOVA is significant,
//! as the paper's design does.

use crate::analysis::stats::{self, TestKind, TestResult};
use crate::config::{Condition, Named};

/// The paper's alpha (SPEC 9).
pub(crate) const ALPHA: f64 = 0.05;

/// Mean of `x` ([`stats::mean`]); `None` when empty.
pub(crate) fn group_mean(x: &[f64]) -> Option<f64> {
    (!x.is_empty()).then(|| stats::mean(x))
}

/// A group mean for a table: two decimals, or three significant digits when that would show
/// 0.00 (the ergodic metric is of order 1e-3); "no data" for an empty group.
pub(crate) fn fmt_mean(m: Option<f64>) -> String {
    match m {
        None => "no data".into(),
        Some(m) if !m.is_finite() => "no data".into(),
        Some(m) if m != 0.0 && m.abs() < 0.05 => format!("{m:.2e}"),
        Some(m) => format!("{m:.2}"),
    }
}

pub(crate) fn fmt_p(p: f64) -> String {
    if p < 1e-4 {
        format!("{p:.1e}")
    } else {
        format!("{p:.4}")
    }
}

/// `F(3, 60) = 4.40` or `t(30) = -2.10`; a statistic that is not a number says why.
pub(crate) fn fmt_stat(r: &TestResult) -> String {
    let value = if r.statistic.is_nan() {
        "undefined (every value equal)".to_string()
    } else if r.statistic.is_infinite() {
        "infinite (no spread within groups)".to_string()
    } else {
        format!("{:.2}", r.statistic)
    };
    if r.kind == TestKind::Anova {
        format!("F({:.0}, {:.0}) = {value}", r.df[0], r.df[1])
    } else {
        format!("t({:.0}) = {value}", r.df[0])
    }
}

/// The statistic and p of a test, with the Holm p where it has one.
pub(crate) fn fmt_result(r: &TestResult) -> String {
    let holm = r
        .p_holm
        .map(|p| {
            format!(", Holm p = {} {}", fmt_p(p), stats::stars(p))
                .trim_end()
                .to_string()
        })
        .unwrap_or_default();
    format!("{}, p = {}{holm}", fmt_stat(r), fmt_p(r.p))
}

/// A table row: name, result, group means.
pub(crate) fn test_line(r: &TestResult) -> String {
    let means = r
        .groups
        .iter()
        .zip(&r.means)
        .map(|(g, m)| format!("{g} {}", fmt_mean(Some(*m))))
        .collect::<Vec<_>>()
        .join(", ");
    format!("| {} | {} | {means} |", r.name, fmt_result(r))
}

/// Whether pair test `r` is of `a` and `b`, in either order.
pub(crate) fn is_pair(r: &TestResult, a: Condition, b: Condition) -> bool {
    let (a, b) = (a.as_str(), b.as_str());
    (r.groups[0] == a && r.groups[1] == b) || (r.groups[0] == b && r.groups[1] == a)
}

/// An ANOVA over conditions and its pairs.
#[derive(Debug, Clone, Default)]
pub(crate) struct Family {
    pub(crate) groups: Vec<(Condition, Vec<f64>)>,
    pub(crate) anova: Option<TestResult>,
    pub(crate) pairs: Vec<TestResult>,
    /// Why the ANOVA could not be computed, when it could not.
    pub(crate) why_not: Option<String>,
}

impl Family {
    /// The ANOVA named `name` over `groups` and all pairs among them (named `pairs_name: a vs b`).
    pub(crate) fn compute(
        name: &str,
        pairs_name: &str,
        groups: Vec<(Condition, Vec<f64>)>,
    ) -> Self {
        let why_not = if groups.len() < 2 {
            Some("fewer than two groups".to_string())
        } else if let Some((g, _)) = groups.iter().find(|g| g.1.is_empty()) {
            Some(format!("no data for {g}"))
        } else if groups.iter().map(|g| g.1.len()).sum::<usize>() <= groups.len() {
            Some("one value per group: no spread within groups".to_string())
        } else {
            None
        };
        let anova = stats::anova(&groups.iter().map(|g| g.1.clone()).collect::<Vec<_>>()).map(
            |(f, d1, d2, p)| TestResult {
                name: name.into(),
                kind: TestKind::Anova,
                groups: groups.iter().map(|g| g.0.to_string()).collect(),
                means: groups
                    .iter()
                    .map(|g| group_mean(&g.1).unwrap_or(f64::NAN))
                    .collect(),
                statistic: f,
                df: vec![d1, d2],
                p,
                p_holm: None,
            },
        );
        let mut pairs = Vec::new();
        for i in 0..groups.len() {
            for j in i + 1..groups.len() {
                let (a, b) = (&groups[i], &groups[j]);
                if let Some((t, df, p)) = stats::t_test(&a.1, &b.1) {
                    pairs.push(TestResult {
                        name: format!("{pairs_name}: {} vs {}", a.0, b.0),
                        kind: TestKind::T,
                        groups: vec![a.0.to_string(), b.0.to_string()],
                        means: vec![
                            group_mean(&a.1).unwrap_or(f64::NAN),
                            group_mean(&b.1).unwrap_or(f64::NAN),
                        ],
                        statistic: t,
                        df: vec![df],
                        p,
                        p_holm: None,
                    });
                }
            }
        }
        let adj = stats::holm(&pairs.iter().map(|r| r.p).collect::<Vec<_>>());
        for (r, a) in pairs.iter_mut().zip(adj) {
            r.p_holm = Some(a);
        }
        Self {
            why_not: why_not.or_else(|| {
                anova
                    .is_none()
                    .then(|| "the F distribution is undefined".into())
            }),
            groups,
            anova,
            pairs,
        }
    }

    /// "cannot be computed: " and why, for a table cell.
    pub(crate) fn cannot(&self) -> String {
        format!(
            "cannot be computed: {}",
            self.why_not.as_deref().unwrap_or("no data")
        )
    }

    /// Whether the ANOVA is significant at the paper's alpha.
    pub(crate) fn significant(&self) -> bool {
        self.anova.as_ref().is_some_and(|a| a.p < ALPHA)
    }

    pub(crate) fn mean_of(&self, group: Condition) -> Option<f64> {
        self.groups
            .iter()
            .find(|g| g.0 == group)
            .and_then(|g| group_mean(&g.1))
    }

    /// The pair test of `a` and `b`, in either order.
    pub(crate) fn pair(&self, a: Condition, b: Condition) -> Option<&TestResult> {
        self.pairs.iter().find(|r| is_pair(r, a, b))
    }

    /// The tests in `stats.json` order: the ANOVA, then its pairs.
    pub(crate) fn tests(&self) -> impl Iterator<Item = &TestResult> {
        self.anova.iter().chain(&self.pairs)
    }

    /// The family as markdown table rows (pairs marked as post-hoc when the ANOVA is not
    /// significant, so they are read as the paper would not have run them).
    pub(crate) fn table(&self) -> String {
        let mut s = String::from("| test | result | means |\n| --- | --- | --- |\n");
        match &self.anova {
            Some(a) => s += &format!("{}\n", test_line(a)),
            None => {
                s += &format!(
                    "| {} | {} | |\n",
                    self.groups.first().map_or("", |g| g.0.as_str()),
                    self.cannot()
                )
            }
        }
        let note = if self.significant() {
            ""
        } else {
            " (ANOVA not significant: not read)"
        };
        for r in &self.pairs {
            let line = test_line(r);
            s += &format!("{}{note} |\n", line.trim_end_matches(" |"));
        }
        s
    }
}
