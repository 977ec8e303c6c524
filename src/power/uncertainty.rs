//! The sample size over a fitted population's uncertainty (`mbsc power --population` with
//! draws): replicate r flew the population's draw r mod D, so the power table is the power
//! averaged over the populations the pilots allow (the assurance of O'Hagan, Stevens and
//! Campbell 2005), and for each finding:
//!
//! - **the answer**: the smallest size flown whose averaged power reaches 80%;
//! - **its 90% interval**: the bootstrap's over the draws (Efron and Tibshirani 1993):
//!   [`RESAMPLES`] resamples of the D draws with replacement, each with its replicates, the
//!   answer of each resample; the population's uncertainty and the studies' sampling error
//!   together;
//! - **a conservative answer**, in the spirit of safeguard power (Perugini, Gallucci and
//!   Costantini 2014, who plan on the lower end of a 60% interval of the effect): the answer
//!   of the draws at the lower end of the fitted population's interval, the [`SAFEGUARD`]
//!   share of draws under which the finding held least often.

use super::Replicate;
use super::sample_size::{SampleSize, SampleSizes};
use super::summary::{FindingPower, tabulate};
use crate::analysis::stats::quantile;
use crate::seed;
use rand::RngExt;

/// Resamples of the draws for the interval.
pub(crate) const RESAMPLES: usize = 500;
/// The share of draws, by how often the finding held under them, that the conservative
/// answer is the answer of (the lower end of a 60% interval).
pub(crate) const SAFEGUARD: f64 = 0.2;

/// The sizes for 80% power of every finding, from replicates that cycled through `draws`
/// population draws.
pub(crate) fn sample_sizes(reps: &[Replicate], sizes: &[usize], draws: usize) -> SampleSizes {
    SampleSizes {
        draws,
        resamples: RESAMPLES,
        safeguard: SAFEGUARD,
        findings: per_finding(reps, sizes, draws),
    }
}

fn per_finding(reps: &[Replicate], sizes: &[usize], draws: usize) -> Vec<SampleSize> {
    let by_draw: Vec<Vec<Replicate>> = (0..draws)
        .map(|k| {
            reps.iter()
                .filter(|r| r.replicate as usize % draws == k)
                .cloned()
                .collect()
        })
        .filter(|v: &Vec<Replicate>| !v.is_empty())
        .collect();
    let pooled = tabulate(reps, sizes).findings;
    let mut rng = seed::stream(0, seed::POWER_DRAW_STREAM);
    let resampled: Vec<Vec<FindingPower>> = (0..RESAMPLES)
        .map(|_| {
            let pick: Vec<Replicate> = (0..by_draw.len())
                .flat_map(|_| by_draw[rng.random_range(0..by_draw.len())].clone())
                .collect();
            tabulate(&pick, sizes).findings
        })
        .collect();
    let per_draw: Vec<Vec<FindingPower>> = by_draw
        .iter()
        .map(|d| tabulate(d, sizes).findings)
        .collect();
    pooled
        .iter()
        .enumerate()
        .map(|(i, f)| {
            // "More than the largest" ranks above every size flown.
            let rank = |s: Option<usize>| s.map_or(f64::INFINITY, |s| s as f64);
            let mut answers: Vec<f64> = resampled
                .iter()
                .map(|r| rank(r.get(i).and_then(|f| f.sufficient_size)))
                .collect();
            answers.sort_by(f64::total_cmp);
            let size_at = |q: f64| {
                quantile(&answers, q)
                    .filter(|v| v.is_finite())
                    .map(|v| nearest_size(v, sizes))
            };
            // The draws under which the finding held least often, on average over the sizes.
            let mut order: Vec<(f64, usize)> = per_draw
                .iter()
                .enumerate()
                .map(|(k, d)| {
                    let cells = d.get(i).map_or(&[][..], |f| &f.cells[..]);
                    let mean =
                        cells.iter().map(|c| c.power).sum::<f64>() / cells.len().max(1) as f64;
                    (mean, k)
                })
                .collect();
            order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            let low = ((SAFEGUARD * by_draw.len() as f64).ceil() as usize).max(1);
            let worst: Vec<Replicate> = order
                .iter()
                .take(low)
                .flat_map(|&(_, k)| by_draw[k].clone())
                .collect();
            SampleSize {
                section: f.section.clone(),
                id: f.id,
                answer: f.sufficient_size,
                ci90: (size_at(0.05), size_at(0.95)),
                conservative: tabulate(&worst, sizes)
                    .findings
                    .get(i)
                    .and_then(|f| f.sufficient_size),
            }
        })
        .collect()
}

/// The size flown nearest `v` (a quantile between two sizes is one of them).
fn nearest_size(v: f64, sizes: &[usize]) -> usize {
    sizes
        .iter()
        .copied()
        .min_by(|a, b| (*a as f64 - v).abs().total_cmp(&(*b as f64 - v).abs()))
        .unwrap_or(0)
}
