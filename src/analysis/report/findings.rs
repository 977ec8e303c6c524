//! The paper's Results section, test by test: each row holds the paper's claim, the statistic
//! the paper reports, ours from the same test on this data, and whether the claim holds here.
//!
//! A claim holds at the paper's alpha of 0.05 (SPEC 9) in the paper's direction: an ANOVA
//! claim when its p < 0.05; a pairwise claim when the family's ANOVA is significant and the
//! pair's Holm-adjusted p < 0.05 with the means the paper's way round (post-hoc tests are read
//! only after a significant ANOVA, as in the paper); a "no other pair differs" claim when no
//! such pair has Holm p < 0.05; a "no effect" claim when the ANOVA's p >= 0.05.

use super::family::fmt_result;
use super::finding_id::{Claim, FindingId, Thruster, Trajectories};
use super::read::SOURCES;
use super::sections::VariantResults;
use super::verdicts::{
    Better, Finding, anova_row, beats, do_not_differ, each_beats, no_other_pair,
};
use crate::config::{Basis, Condition};
use std::collections::BTreeMap;

/// The pairs of User Only with each of `others`.
fn with_user_only(others: &[Condition]) -> Vec<(Condition, Condition)> {
    others.iter().map(|&o| (Condition::UserOnly, o)).collect()
}

/// Efficacy: success and ergodicity (the paper's nonlinear study).
fn efficacy(r: &VariantResults, out: &mut Vec<Finding>) {
    let id = |c: Claim| FindingId::of(c, r.variant);
    out.push(anova_row(
        id(Claim::SuccessEffect),
        "F(3, 59) = 4.58, p < 0.01",
        &r.success,
        true,
    ));
    for c in SOURCES {
        out.push(each_beats(
            id(Claim::SuccessBeatsUserOnly(c)),
            "p < 0.01",
            &r.success,
            &[c],
            Condition::UserOnly,
            Better::Higher,
        ));
    }
    out.push(no_other_pair(
        id(Claim::SuccessNoOtherPair),
        "no other pairing significant",
        &r.success,
        &with_user_only(&SOURCES),
    ));
    let papers = [
        (
            Trajectories::All,
            "F(3, 640) = 12.97, p < 0.00001",
            ["p < 0.0005", "p < 0.001", "p < 0.0005"],
        ),
        (
            Trajectories::Unsuccessful,
            "F(3, 310) = 6.60, p < 0.0005",
            ["p < 0.005"; 3],
        ),
        (
            Trajectories::Successful,
            "F(3, 325) = 7.20, p < 0.0005",
            ["p < 0.05"; 3],
        ),
    ];
    for (f, (set, anova, each)) in r.ergodic.iter().zip(papers) {
        out.push(anova_row(id(Claim::ErgodicEffect(set)), anova, f, true));
        for (&c, p) in SOURCES.iter().zip(each) {
            out.push(each_beats(
                id(Claim::ErgodicBeatsUserOnly(set, c)),
                p,
                f,
                &[c],
                Condition::UserOnly,
                Better::Lower,
            ));
        }
        out.push(no_other_pair(
            id(Claim::ErgodicNoOtherPair(set)),
            "no other pairing significant",
            f,
            &with_user_only(&SOURCES),
        ));
    }
}

/// Generalizability: agreement by model source, and Online against the offline conditions.
fn generalizability_and_online(r: &VariantResults, out: &mut Vec<Finding>) {
    let id = |c: Claim| FindingId::of(c, r.variant);
    for (f, (thruster, paper)) in r.agreement.iter().zip([
        (Thruster::Main, "F(2, 44) = 0.87, p = 0.43"),
        (Thruster::Side, "F(2, 44) = 0.38, p = 0.69"),
    ]) {
        out.push(anova_row(
            id(Claim::AgreementNoEffect(thruster)),
            paper,
            f,
            false,
        ));
    }
    let f = &r.online_first;
    out.push(anova_row(
        id(Claim::FirstTenEffect),
        "F(4, 74) = 5.35, p < 0.001",
        f,
        true,
    ));
    out.push(each_beats(
        id(Claim::FirstTenOfflineBeatOnline),
        "p < 0.05 for all",
        f,
        &SOURCES,
        Condition::Online,
        Better::Higher,
    ));
    out.push(each_beats(
        id(Claim::FirstTenOfflineBeatUserOnly),
        "p < 0.05 for all",
        f,
        &SOURCES,
        Condition::UserOnly,
        Better::Higher,
    ));
    out.push(do_not_differ(
        id(Claim::FirstTenUserOnlyAndOnlineSame),
        "not significant",
        f,
        Condition::UserOnly,
        Condition::Online,
    ));
    let f = &r.online_last;
    out.push(anova_row(
        id(Claim::LastTenEffect),
        "F(4, 74) = 3.55, p < 0.05",
        f,
        true,
    ));
    let shared = [
        Condition::Individual,
        Condition::General,
        Condition::Expert,
        Condition::Online,
    ];
    out.push(each_beats(
        id(Claim::LastTenSharedBeatUserOnly),
        "p < 0.01 for all",
        f,
        &shared,
        Condition::UserOnly,
        Better::Higher,
    ));
    out.push(no_other_pair(
        id(Claim::LastTenNoOtherPair),
        "no other pairing significant",
        f,
        &with_user_only(&shared),
    ));
    out.push(learning_curve(r));
}

/// Online's success by trial beside the offline level: the numbers of the seventh-trial
/// finding (and of power's Online curve).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct OnlineCurve {
    /// The share of participants succeeding in each trial within Online.
    pub(crate) success_by_trial: Vec<f64>,
    /// The offline Koopman conditions' mean success (of 1).
    pub(crate) offline_level: f64,
    /// The trial (from 1) at which the 3-trial mean first reaches the offline level.
    pub(crate) reaches_at: Option<usize>,
}

impl OnlineCurve {
    /// `None` when there are no Online trials (3 at least) or no offline ones.
    pub(crate) fn of(r: &VariantResults) -> Option<Self> {
        let c = &r.online_curve;
        let level: Vec<f64> = SOURCES
            .iter()
            .filter_map(|&s| r.success.mean_of(s))
            .map(|m| m / 10.0)
            .collect();
        if level.len() < SOURCES.len() || c.len() < 3 {
            return None;
        }
        let target = crate::analysis::stats::mean(&level);
        // The first trial at which a 3-trial window reaches the offline level.
        let reach = (0..c.len() - 2)
            .find(|&k| c[k..k + 3].iter().sum::<f64>() / 3.0 >= target)
            .map(|k| k + 3);
        Some(Self {
            success_by_trial: c.clone(),
            offline_level: target,
            reaches_at: reach,
        })
    }
}

/// Online's learning curve reaches the offline level by about trial 7 (the paper's figure).
fn learning_curve(r: &VariantResults) -> Finding {
    let id = FindingId::of(Claim::OnlineReachesOffline, r.variant);
    let paper = "by around trial 7 (success by trial number, figure)".to_string();
    let Some(curve) = OnlineCurve::of(r) else {
        return Finding {
            id,
            paper,
            ours: "cannot be computed: no Online or offline trials".into(),
            holds: None,
        };
    };
    let target = curve.offline_level;
    let reach = curve.reaches_at;
    let ours = match reach {
        Some(t) => {
            format!("offline level {target:.2}; the 3-trial mean first reaches it at trial {t}")
        }
        None => format!(
            "offline level {target:.2}; the 3-trial mean never reaches it in {} trials",
            curve.success_by_trial.len()
        ),
    };
    Finding {
        id,
        paper,
        ours,
        holds: Some(reach.is_some_and(|t| (5..=9).contains(&t))),
    }
}

/// Linear against nonlinear MbSC: the linear study shows only a trend, the nonlinear one a
/// significant improvement.
fn linear_and_nonlinear(
    nl: Option<&VariantResults>,
    li: Option<&VariantResults>,
    out: &mut Vec<Finding>,
) {
    for (r, linear) in [(li, true), (nl, false)] {
        let (claim, paper) = if linear {
            (Claim::LinearNoSignificantGain, "a trend, not significant")
        } else {
            (
                Claim::NonlinearSignificantGain,
                "significant (F(3, 59) = 4.58, p < 0.01)",
            )
        };
        let id = FindingId::across(claim);
        let Some(r) = r else {
            out.push(Finding {
                id,
                paper: paper.into(),
                ours: "cannot be computed: the study has no such session".into(),
                holds: None,
            });
            continue;
        };
        let mut row = each_beats(
            id,
            paper,
            &r.success,
            &SOURCES,
            Condition::UserOnly,
            Better::Higher,
        );
        let any_beats = SOURCES
            .iter()
            .any(|&c| beats(&r.success, c, Condition::UserOnly, Better::Higher).0 == Some(true));
        if let Some(a) = &r.success.anova {
            row.ours = format!("ANOVA {}; {}", fmt_result(a), row.ours);
        }
        if linear {
            row.holds = row.holds.map(|_| !any_beats);
        }
        out.push(row);
    }
}

/// The H-step error: both bases near 1e-3 m at one step; nonlinear slightly better as H grows.
fn hstep_findings(hs: &BTreeMap<Basis, Vec<f64>>, out: &mut Vec<Finding>) {
    let at = |b: Basis, h: usize| {
        hs.get(&b)
            .and_then(|v| v.get(h - 1))
            .copied()
            .filter(|e| e.is_finite())
    };
    let (n1, l1) = (at(Basis::Nonlinear, 1), at(Basis::Linear, 1));
    let order = |e: f64| e.log10().round() as i32;
    out.push(Finding {
        id: FindingId::across(Claim::OneStepError),
        paper: "on the scale of 1e-3 m".into(),
        ours: match (n1, l1) {
            (Some(n), Some(l)) => format!("nonlinear {n:.2e} m, linear {l:.2e} m"),
            _ => "cannot be computed: no data-collection or User Only trials".into(),
        },
        holds: n1.zip(l1).map(|(n, l)| order(n) == -3 && order(l) == -3),
    });
    let long: Vec<(usize, Option<f64>, Option<f64>)> = [10, 20, 30]
        .iter()
        .map(|&h| (h, at(Basis::Nonlinear, h), at(Basis::Linear, h)))
        .collect();
    let all = long.iter().all(|(_, n, l)| n.is_some() && l.is_some());
    out.push(Finding {
        id: FindingId::across(Claim::NonlinearBetterLonger),
        paper: "nonlinear slightly below linear at long horizons (figure)".into(),
        ours: if all {
            long.iter()
                .map(|(h, n, l)| {
                    format!(
                        "h = {h}: {:.2e} vs {:.2e} m",
                        n.unwrap_or(0.0),
                        l.unwrap_or(0.0)
                    )
                })
                .collect::<Vec<_>>()
                .join("; ")
        } else {
            "cannot be computed: no trial reaches h = 30".into()
        },
        holds: all.then(|| long.iter().all(|(_, n, l)| n < l)),
    });
}

/// Every row, in the order of the paper's Results section.
pub(crate) fn findings(
    main: Option<&VariantResults>,
    nl: Option<&VariantResults>,
    li: Option<&VariantResults>,
    hs: &BTreeMap<Basis, Vec<f64>>,
) -> Vec<Finding> {
    let mut out = Vec::new();
    if let Some(r) = main {
        efficacy(r, &mut out);
        generalizability_and_online(r, &mut out);
    }
    linear_and_nonlinear(nl, li, &mut out);
    hstep_findings(hs, &mut out);
    out
}
