//! The verdicts of the findings table: one row per claim, and the rules by which a claim holds
//! (see [`super::findings`]).

use super::family::{ALPHA, Family, fmt_mean, fmt_p, fmt_result, is_pair};
use super::finding_id::FindingId;
use crate::config::Condition;
use serde::ser::SerializeStruct;

/// One row of the findings table.
#[derive(Debug, Clone)]
pub(crate) struct Finding {
    /// Which finding: its section and its claim's words come from it.
    pub(crate) id: FindingId,
    /// The paper's statistic, as reported.
    pub(crate) paper: String,
    /// Ours, from the same test on this data.
    pub(crate) ours: String,
    /// `None` when the test cannot be computed on this data (`ours` says why).
    pub(crate) holds: Option<bool>,
}

impl Finding {
    pub(crate) fn new(id: FindingId, paper: &str, ours: String, holds: Option<bool>) -> Self {
        Self {
            id,
            paper: paper.into(),
            ours,
            holds,
        }
    }
}

/// `stats.json`'s row: the section and the claim's words (the id's display), then the numbers.
impl serde::Serialize for Finding {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut row = s.serialize_struct("Finding", 5)?;
        row.serialize_field("section", self.id.section())?;
        row.serialize_field("claim", &self.id)?;
        row.serialize_field("paper", &self.paper)?;
        row.serialize_field("ours", &self.ours)?;
        row.serialize_field("holds", &self.holds)?;
        row.end()
    }
}

/// Which way a condition is better: more successes, or a lower ergodic metric.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum Better {
    Higher,
    Lower,
}

/// The ANOVA of a family, as a claim of an effect (`effect`) or of none.
pub(super) fn anova_row(id: FindingId, paper: &str, f: &Family, effect: bool) -> Finding {
    let (ours, holds) = match &f.anova {
        Some(a) => (fmt_result(a), Some((a.p < ALPHA) == effect)),
        None => (f.cannot(), None),
    };
    Finding::new(id, paper, ours, holds)
}

/// Whether `a` beats `b` in family `f`: its verdict and our numbers.
pub(super) fn beats(
    f: &Family,
    a: Condition,
    b: Condition,
    better: Better,
) -> (Option<bool>, String) {
    let (Some(ma), Some(mb)) = (f.mean_of(a), f.mean_of(b)) else {
        return (None, format!("cannot be computed: no data for {a} or {b}"));
    };
    let means = format!("{a} {} vs {b} {}", fmt_mean(Some(ma)), fmt_mean(Some(mb)));
    let Some(r) = f.pair(a, b) else {
        return (
            None,
            format!("{means}; the t-test cannot be computed (fewer than two values)"),
        );
    };
    let right_way = match better {
        Better::Higher => ma > mb,
        Better::Lower => ma < mb,
    };
    let holm = r.p_holm.unwrap_or(1.0);
    let gate = if f.significant() {
        ""
    } else {
        " (ANOVA not significant)"
    };
    (
        Some(f.significant() && right_way && holm < ALPHA),
        format!("{means}; {}{gate}", fmt_result(r)),
    )
}

/// A row claiming that each of `winners` beats `loser`.
pub(super) fn each_beats(
    id: FindingId,
    paper: &str,
    f: &Family,
    winners: &[Condition],
    loser: Condition,
    better: Better,
) -> Finding {
    let parts: Vec<(Option<bool>, String)> = winners
        .iter()
        .map(|&w| beats(f, w, loser, better))
        .collect();
    let holds = parts
        .iter()
        .try_fold(true, |acc, (h, _)| h.map(|h| acc && h));
    Finding {
        id,
        paper: paper.into(),
        ours: parts
            .into_iter()
            .map(|p| p.1)
            .collect::<Vec<_>>()
            .join("; "),
        holds,
    }
}

/// A row claiming that `a` and `b` do not differ.
pub(super) fn do_not_differ(
    id: FindingId,
    paper: &str,
    f: &Family,
    a: Condition,
    b: Condition,
) -> Finding {
    let (holds, ours) = match f.pair(a, b) {
        Some(r) => {
            let gate = if f.significant() {
                ""
            } else {
                " (ANOVA not significant)"
            };
            let means = format!(
                "{a} {} vs {b} {}",
                fmt_mean(f.mean_of(a)),
                fmt_mean(f.mean_of(b))
            );
            (
                Some(!(f.significant() && r.p_holm.unwrap_or(1.0) < ALPHA)),
                format!("{means}; {}{gate}", fmt_result(r)),
            )
        }
        None => (
            None,
            format!("cannot be computed: no t-test of {a} and {b}"),
        ),
    };
    Finding::new(id, paper, ours, holds)
}

/// A row claiming that no pair other than those touching `except` differs.
pub(super) fn no_other_pair(
    id: FindingId,
    paper: &str,
    f: &Family,
    except: &[(Condition, Condition)],
) -> Finding {
    let others: Vec<_> = f
        .pairs
        .iter()
        .filter(|r| !except.iter().any(|&(a, b)| is_pair(r, a, b)))
        .collect();
    let differing: Vec<String> = others
        .iter()
        .filter(|r| f.significant() && r.p_holm.unwrap_or(1.0) < ALPHA)
        .map(|r| {
            format!(
                "{} vs {} Holm p = {}",
                r.groups[0],
                r.groups[1],
                fmt_p(r.p_holm.unwrap_or(1.0))
            )
        })
        .collect();
    let ours = if f.anova.is_none() {
        f.cannot()
    } else if !f.significant() {
        "ANOVA not significant: no pair differs".into()
    } else if differing.is_empty() {
        let least = others
            .iter()
            .filter_map(|r| r.p_holm)
            .fold(1.0f64, f64::min);
        format!(
            "none of the {} other pairs differs (smallest Holm p = {})",
            others.len(),
            fmt_p(least)
        )
    } else {
        format!("differing: {}", differing.join("; "))
    };
    Finding {
        id,
        paper: paper.into(),
        ours,
        holds: f.anova.as_ref().map(|_| differing.is_empty()),
    }
}

/// The table as markdown.
///
/// With `fitted`, the rows that the calibrated population was fitted to (those of the success
/// effect, whose size the calibration's eta squared sets: [`FindingId::is_fitted`]) say `fitted (yes)` or
/// `fitted (**no**)`, and a line after the table counts the held-out rows that hold.
pub(crate) fn table(rows: &[Finding], fitted: bool) -> String {
    let mut s = String::from(
        "| section | the paper's claim | paper | ours | holds here |\n| --- | --- | --- | --- | --- |\n",
    );
    for f in rows {
        let verdict = match (f.holds, fitted && f.id.is_fitted()) {
            (Some(true), false) => "yes",
            (Some(false), false) => "**no**",
            (Some(true), true) => "fitted (yes)",
            (Some(false), true) => "fitted (**no**)",
            (None, _) => "cannot be computed",
        };
        s += &format!(
            "| {} | {} | {} | {} | {verdict} |\n",
            f.id.section(),
            f.id,
            f.paper,
            f.ours
        );
    }
    if fitted {
        let held_out: Vec<&Finding> = rows.iter().filter(|f| !f.id.is_fitted()).collect();
        let hold = held_out.iter().filter(|f| f.holds == Some(true)).count();
        s += &format!(
            "\nThe simulated population was fitted (`mbsc calibrate`) to the success over the four blocks, the mean Online trial length and the success effect size; the {} rows of the success effect are marked fitted. Held out: {hold} of the other {} rows hold.\n",
            rows.len() - held_out.len(),
            held_out.len()
        );
    }
    s
}
