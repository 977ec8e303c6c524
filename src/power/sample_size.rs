//! The sizes for 80% power over a fitted population's uncertainty, as `power.json` holds them
//! and `power.md` shows them ([`super::uncertainty`] computes them).

use crate::analysis::report::FindingId;
use serde::Serialize;
use std::fmt::Write;

/// One finding's sample size over the population's uncertainty. A size of `None` is "more
/// than the largest size flown".
#[derive(Debug, Clone, Serialize)]
pub(crate) struct SampleSize {
    pub(crate) section: String,
    #[serde(rename = "claim")]
    pub(crate) id: FindingId,
    pub(crate) answer: Option<usize>,
    pub(crate) ci90: (Option<usize>, Option<usize>),
    pub(crate) conservative: Option<usize>,
}

/// Every finding's size for 80% power, and the draws the replicates cycled through.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct SampleSizes {
    pub(crate) draws: usize,
    /// Resamples of the draws behind the intervals.
    pub(crate) resamples: usize,
    /// The share of draws the conservative answer is the answer of.
    pub(crate) safeguard: f64,
    pub(crate) findings: Vec<SampleSize>,
}

/// The section of `power.md` on the sizes over a population's uncertainty.
pub(crate) fn markdown(s: &SampleSizes, sizes: &[usize]) -> String {
    let (rows, draws) = (&s.findings, s.draws);
    let largest = sizes.last().copied().unwrap_or(0);
    let size = |s: Option<usize>| s.map_or(format!("> {largest}"), |s| s.to_string());
    let mut md = format!(
        "## Participants for 80% power, over the population's uncertainty\n\nThe replicates cycled through the fitted population's {draws} draws (the bootstrap over the pilots), so every power above is averaged over the populations the pilots allow. For each finding: the smallest size flown whose power reaches 80%; its 90% interval, from {} resamples of the draws with their studies (the population's uncertainty and the studies' sampling error); and a conservative answer, the size the {:.0}% of draws under which the finding held least often need (safeguard power: planning on the lower end of the population's interval).\n\n| section | the paper's claim | 80% power at | 90% interval | conservative |\n| --- | --- | --- | --- | --- |\n",
        s.resamples,
        s.safeguard * 100.0
    );
    for r in rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | [{}, {}] | {} |",
            r.section,
            r.id,
            size(r.answer),
            size(r.ci90.0),
            size(r.ci90.1),
            size(r.conservative)
        );
    }
    md + "\n"
}
