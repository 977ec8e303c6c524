//! The report's sections across variants: the H-step error of the two bases, and (beyond the
//! paper) nonlinear against linear MbSC paired per participant.
use crate::error::Result;

use super::family::{group_mean, test_line};
use super::read::{Participant, Trial, block_trials};
use crate::analysis::plots;
use crate::analysis::stats::{self, TestResult};
use crate::config::Basis;
use crate::config::{Condition, Variant};
use crate::learning::data::Trajectory;
use crate::learning::hstep::horizon_errors;
use crate::learning::koopman::fit_trajectories;
use crate::state::Phase;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// Horizon of the H-step error figure (SPEC 5).
pub(crate) const HORIZON: usize = 30;

/// Participant `p`'s mean H-step error per horizon for each basis: its models fitted on its
/// data-collection trials and tested on its User Only block trials (`None` without either).
/// Computed once per participant, however many analyses read it (`mbsc power`'s sizes).
fn participant_hstep(p: &Participant) -> &[(Basis, Option<Vec<f64>>)] {
    p.hstep.get_or_init(|| {
        let train: Vec<Trajectory> = p
            .intro
            .iter()
            .filter(|t| t.phase == Some(Phase::DataCollection))
            .map(Trial::trajectory)
            .collect();
        // The User Only block is the same flights in both sessions (the same person, the
        // same trial seeds); the linear session's is read when there is one.
        let test: Vec<Trajectory> = p
            .sessions
            .get(&Variant::Linear)
            .or_else(|| p.sessions.get(&Variant::Nonlinear))
            .map(|s| {
                block_trials(s, Condition::UserOnly)
                    .map(Trial::trajectory)
                    .collect()
            })
            .unwrap_or_default();
        [Basis::Nonlinear, Basis::Linear]
            .into_iter()
            .map(|basis| {
                let errors = (!train.is_empty() && !test.is_empty()).then(|| {
                    let m = fit_trajectories(basis, &train, 0.3);
                    horizon_errors(&m, &test, HORIZON, 0.3)
                        .iter()
                        .map(|e| e.mean)
                        .collect()
                });
                (basis, errors)
            })
            .collect()
    })
}

/// H-step error: each participant's models fitted on its data-collection trials and tested on
/// its User Only block trials; the mean over participants per horizon.
pub(crate) fn hstep(
    people: &[Participant],
    out: Option<&Path>,
) -> Result<(BTreeMap<Basis, Vec<f64>>, String)> {
    let mut hs: BTreeMap<Basis, Vec<f64>> = BTreeMap::new();
    for basis in [Basis::Nonlinear, Basis::Linear] {
        let mut per_h = vec![Vec::new(); HORIZON];
        for p in people {
            let Some(errors) = participant_hstep(p)
                .iter()
                .find(|(b, _)| *b == basis)
                .and_then(|(_, e)| e.as_ref())
            else {
                continue;
            };
            for (k, &e) in errors.iter().enumerate() {
                if e.is_finite() {
                    per_h[k].push(e);
                }
            }
        }
        hs.insert(
            basis,
            per_h
                .iter()
                .map(|v| group_mean(v).unwrap_or(f64::NAN))
                .collect(),
        );
    }
    let mut md = String::from(
        "## H-step prediction error, linear against nonlinear\n\nEach participant's models are fitted on its 10 data-collection trials and tested on its User Only block trials.\n\n| h | nonlinear (m) | linear (m) |\n| --- | --- | --- |\n",
    );
    let cell = |v: f64| {
        if v.is_finite() {
            format!("{v:.2e}")
        } else {
            "no data".into()
        }
    };
    for h in [1, 5, 10, 20, 30] {
        let _ = writeln!(
            md,
            "| {h} | {} | {} |",
            cell(hs[&Basis::Nonlinear][h - 1]),
            cell(hs[&Basis::Linear][h - 1])
        );
    }
    let series: Vec<(String, Vec<(f64, f64)>)> = hs
        .iter()
        .map(|(k, v)| {
            let pts = v
                .iter()
                .enumerate()
                .filter(|(_, e)| e.is_finite())
                .map(|(i, e)| ((i + 1) as f64, *e))
                .collect();
            (k.to_string(), pts)
        })
        .collect();
    if let Some(out) = out {
        plots::line_chart(
            &out.join("hstep.png"),
            "H-step (x, y) prediction error",
            "h (ticks of 1/50 s)",
            "mean error (m)",
            &series,
        )?;
    }
    md += "\n![hstep](hstep.png)\n\n";
    Ok((hs, md))
}

/// Beyond the paper: the improvement over User Only of nonlinear against linear MbSC, paired
/// per participant (the same people flew both variants here; the paper's two studies had
/// different participants).
pub(crate) fn variants(
    nl: &[f64],
    li: &[f64],
    out: Option<&Path>,
) -> Result<(Option<TestResult>, String)> {
    let mut md = String::from(
        "## Nonlinear against linear MbSC (beyond the paper)\n\nImprovement of the mean offline Koopman success over User Only, per participant (successes of 10); paired, since the same simulated participants flew both variants.\n\n| test | result | means |\n| --- | --- | --- |\n",
    );
    let r = stats::paired_t_test(nl, li).map(|(t, df, p)| TestResult {
        name: "nonlinear vs linear: improvement over User Only".into(),
        kind: crate::analysis::stats::TestKind::PairedT,
        groups: vec!["nonlinear".into(), "linear".into()],
        means: vec![
            group_mean(nl).unwrap_or(f64::NAN),
            group_mean(li).unwrap_or(f64::NAN),
        ],
        statistic: t,
        df: vec![df],
        p,
        p_holm: None,
    });
    match &r {
        Some(t) => {
            let _ = writeln!(md, "{}\n", test_line(t));
        }
        None => {
            md += "| paired t | cannot be computed: fewer than two participants flew both variants | |\n\n"
        }
    }
    let groups = vec![
        (Variant::Nonlinear, nl.to_vec()),
        (Variant::Linear, li.to_vec()),
    ];
    if let Some(out) = out {
        plots::box_plot(
            &out.join("variants.png"),
            "Improvement over User Only",
            "successes of 10",
            &groups,
            &[],
        )?;
    }
    md += "![variants](variants.png)\n\n";
    Ok((r, md))
}
