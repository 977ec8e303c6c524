//! What a pilot's recorded sticks show without a model of their decisions: the lapses (both
//! sticks released), their length, the ticks the operator decides on, and the refractory
//! period between decisions ([`super::traits`] fits the rest).

/// One User Only trial: the trials flown before it (practice), its states and the sticks.
#[derive(Debug, Clone)]
pub(crate) struct Flight {
    pub(crate) practice: u32,
    pub(crate) x: Vec<[f64; 6]>,
    pub(crate) u: Vec<[f64; 2]>,
}

/// A stick at most this far from 0 is released (a lapse, when both are).
const RELEASED: f64 = 1e-3;
/// The longest refractory period tried, ticks.
const MAX_REFRACTORY: usize = 20;
/// The share of recorded stick changes a refractory period may leave unexplained.
const UNEXPLAINED: f64 = 0.01;

/// Which ticks of a flight are lapses (both sticks released).
pub(super) fn lapse_ticks(f: &Flight) -> Vec<bool> {
    f.u.iter()
        .map(|u| u[0].abs() < RELEASED && u[1].abs() < RELEASED)
        .collect()
}

/// A run of lapse ticks: its length, and whether the trial ended in it (cutting it short).
pub(super) struct LapseRun {
    pub(super) ticks: usize,
    cut: bool,
}

pub(super) fn lapse_runs(lapse: &[Vec<bool>]) -> Vec<LapseRun> {
    let mut out = Vec::new();
    for l in lapse {
        let mut t = 0;
        while t < l.len() {
            if !l[t] {
                t += 1;
                continue;
            }
            let start = t;
            while t < l.len() && l[t] {
                t += 1;
            }
            out.push(LapseRun {
                ticks: t - start,
                cut: t == l.len(),
            });
        }
    }
    out
}

/// A lapse's length: the most common length of the whole runs (a run of two lapses begun back
/// to back is twice as long; the shortest length among the most common breaks a tie).
pub(super) fn lapse_length(runs: &[LapseRun]) -> Option<usize> {
    let mut counts = std::collections::BTreeMap::new();
    for r in runs.iter().filter(|r| !r.cut) {
        *counts.entry(r.ticks).or_insert(0usize) += 1;
    }
    let most = *counts.values().max()?;
    counts
        .into_iter()
        .find(|(_, c)| *c == most)
        .map(|(l, _)| l.max(1))
}

pub(super) fn awake_sticks<'a>(
    flights: &'a [Flight],
    lapse: &'a [Vec<bool>],
) -> impl Iterator<Item = [f64; 2]> + 'a {
    flights
        .iter()
        .zip(lapse)
        .flat_map(|(f, l)| f.u.iter().zip(l).filter(|(_, on)| !**on).map(|(u, _)| *u))
}

/// The ticks an operator of refractory period `r` decides on: every `r` ticks, and the first
/// after each lapse (as [`Operator`]'s `command`). The first decision is made on the tick the
/// trial starts, which has no row of its own (`steps.csv` begins with the tick after it), so
/// the first recorded one comes `r - 1` rows in.
pub(super) fn decision_ticks(len: usize, lapse: &[bool], r: usize) -> Vec<usize> {
    let mut out = Vec::new();
    let mut since = 1;
    for (t, &on) in lapse.iter().enumerate().take(len) {
        if on {
            since = usize::MAX;
            continue;
        }
        if since >= r {
            out.push(t);
            since = 0;
        }
        since = since.saturating_add(1);
    }
    out
}

/// The longest refractory period whose decision ticks hold all but [`UNEXPLAINED`] of the
/// recorded changes of the sticks outside lapses (1 when the sticks change at will).
pub(super) fn refractory(flights: &[Flight], lapse: &[Vec<bool>]) -> usize {
    let changes: Vec<Vec<usize>> = flights
        .iter()
        .zip(lapse)
        .map(|(f, l)| {
            (1..f.u.len())
                .filter(|&t| !l[t] && !l[t - 1] && f.u[t] != f.u[t - 1])
                .collect()
        })
        .collect();
    let total: usize = changes.iter().map(Vec::len).sum();
    if total == 0 {
        return 1;
    }
    (1..=MAX_REFRACTORY)
        .rev()
        .find(|&r| {
            let missed: usize = flights
                .iter()
                .zip(lapse)
                .zip(&changes)
                .map(|((f, l), c)| {
                    let d = decision_ticks(f.x.len(), l, r);
                    c.iter().filter(|t| d.binary_search(t).is_err()).count()
                })
                .sum();
            missed as f64 <= UNEXPLAINED * total as f64
        })
        .unwrap_or(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decisions_fall_on_the_refractory_grid_and_after_lapses() {
        let lapse = [false, false, false, true, true, false, false, false, false];
        assert_eq!(decision_ticks(9, &lapse, 2), vec![1, 5, 7]);
        assert_eq!(decision_ticks(4, &[false; 4], 1), vec![0, 1, 2, 3]);
    }

    #[test]
    fn back_to_back_lapses_are_whole_lengths_and_a_cut_run_is_left_out() {
        let l = |v: &[u8]| v.iter().map(|&b| b == 1).collect::<Vec<bool>>();
        // Runs of 3, 6 (two lapses), 3, and 2 cut by the trial's end.
        let lapse = vec![
            l(&[0, 1, 1, 1, 0, 1, 1, 1, 1, 1, 1, 0]),
            l(&[1, 1, 1, 0, 0, 1, 1]),
        ];
        let runs = lapse_runs(&lapse);
        assert_eq!(
            runs.iter().map(|r| r.ticks).collect::<Vec<_>>(),
            [3, 6, 3, 2]
        );
        assert_eq!(lapse_length(&runs), Some(3));
    }
}
