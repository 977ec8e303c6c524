//! `mbsc compare`'s analysis: one row per rule and pilot group (success, the human's share of the
//! applied control, agreement, ergodicity, outcomes), paired tests between the rules on the
//! participants' success (Holm-adjusted), and the figure of success against the human's share.
use crate::error::{Error, Result};

use crate::allocation::mda::agree;
use crate::allocation::rules::human_share;
use crate::analysis::ergodic::{Ergodic, ErgodicMetric};
use crate::analysis::plots;
use crate::analysis::stats::{holm, mean, paired_t_test, percent};
use crate::bookkeeping::log::{StepRow, TrialRow, read_rows};
use crate::compare::{CompareSpec, Unit, rule_dir, units};
use crate::config::AllocationRule;
use crate::config::Named;
use crate::state::Outcome;
use plotters::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;
use strum::VariantArray;

/// One rule's numbers for one pilot group.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct Row {
    pub(crate) group: String,
    pub(crate) rule: &'static str,
    pub(crate) pilots: usize,
    pub(crate) trials: usize,
    pub(crate) successes: usize,
    /// The mean over the group's pilots of each pilot's share of successful trials.
    pub(crate) success: f64,
    /// The human's share of the applied control, over the ticks where the two controls
    /// differ (`allocation::rules::human_share`); `None` without such a tick.
    pub(crate) human_share: Option<f64>,
    /// The share of ticks on which the human's and the autonomy's controls agree in sign,
    /// main and side engine.
    pub(crate) agreement: [f64; 2],
    /// The mean ergodic metric of the trials' paths (SPEC 9; lower is more ergodic).
    pub(crate) ergodicity: f64,
    /// Trials by outcome.
    pub(crate) outcomes: BTreeMap<&'static str, usize>,
    /// Whether no other rule of the group has both more success and more human share (at
    /// least as much of both, more of one).
    pub(crate) undominated: bool,
}

/// A paired comparison of two rules on the participants' success.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct Pair {
    pub(crate) a: &'static str,
    pub(crate) b: &'static str,
    /// Mean of (a's success - b's success) over the participants.
    pub(crate) difference: f64,
    pub(crate) t: Option<f64>,
    pub(crate) p: Option<f64>,
    pub(crate) p_holm: Option<f64>,
    /// Why the test could not be computed, when it could not.
    pub(crate) note: Option<String>,
}

/// The whole comparison.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct Comparison {
    pub(crate) participants: usize,
    pub(crate) seed: u64,
    pub(crate) condition: &'static str,
    pub(crate) variant: &'static str,
    pub(crate) trials_per_rule: u32,
    pub(crate) rows: Vec<Row>,
    pub(crate) pairs: Vec<Pair>,
}

/// One pilot's numbers under one rule.
struct PilotRun {
    trials: usize,
    successes: usize,
    outcomes: BTreeMap<&'static str, usize>,
    shares: Vec<f64>,
    agree: [usize; 2],
    ticks: usize,
    ergodic: Vec<f64>,
}

impl PilotRun {
    /// The pilot's share of successful trials.
    fn success(&self) -> f64 {
        self.successes as f64 / self.trials.max(1) as f64
    }
}

fn read_pilot(dir: &Path, metric: &ErgodicMetric) -> Result<PilotRun> {
    let trials = read_rows::<TrialRow<f64>>(&dir.join("trials.csv"))?;
    let steps = read_rows::<StepRow<f64>>(&dir.join("steps.csv"))?;
    let mut outcomes = BTreeMap::new();
    for t in &trials {
        *outcomes.entry(t.outcome.as_str()).or_insert(0) += 1;
    }
    let mut paths: BTreeMap<u32, Vec<[f64; 2]>> = BTreeMap::new();
    let (mut shares, mut agreed, mut ticks) = (Vec::new(), [0usize; 2], 0usize);
    for s in &steps {
        paths.entry(s.trial).or_default().push([s.x, s.y]);
        let (Some(a1), Some(a2)) = (s.ua1, s.ua2) else {
            continue;
        };
        let (h, a, u) = ([s.u1, s.u2], [a1, a2], [s.applied1, s.applied2]);
        if let Some(v) = human_share(h, a, u) {
            shares.push(v);
        }
        let ok = agree(h, a);
        ticks += 1;
        for i in 0..2 {
            agreed[i] += usize::from(ok[i]);
        }
    }
    Ok(PilotRun {
        trials: trials.len(),
        successes: trials
            .iter()
            .filter(|t| t.outcome == Outcome::Success)
            .count(),
        outcomes,
        shares,
        agree: agreed,
        ticks,
        ergodic: paths.values().map(|p| metric.metric(p)).collect(),
    })
}

fn group_of(unit: &Unit) -> String {
    match unit {
        Unit::Participant(_) => "participants".into(),
        Unit::Peer(p) => p.to_string(),
    }
}

/// Reads every unit's runs and computes the comparison. Every unit must be whole.
pub(crate) fn analyse(spec: &CompareSpec) -> Result<Comparison> {
    let metric = ErgodicMetric::new(Ergodic::default());
    let out = &spec.study.target.out;
    // (group, rule) -> the pilots' runs, in unit order.
    let mut runs: BTreeMap<(String, usize), Vec<PilotRun>> = BTreeMap::new();
    let mut groups: Vec<String> = Vec::new();
    for unit in units(spec) {
        let g = group_of(&unit);
        if !groups.contains(&g) {
            groups.push(g.clone());
        }
        for (k, &rule) in spec.rules.iter().enumerate() {
            let run = read_pilot(&rule_dir(out, &unit, rule), &metric)?;
            runs.entry((g.clone(), k)).or_default().push(run);
        }
    }
    let mut rows = Vec::new();
    for g in &groups {
        for (k, &rule) in spec.rules.iter().enumerate() {
            let rs = &runs[&(g.clone(), k)];
            let mut outcomes = BTreeMap::new();
            for r in rs {
                for (o, n) in &r.outcomes {
                    *outcomes.entry(*o).or_insert(0) += n;
                }
            }
            let shares: Vec<f64> = rs.iter().flat_map(|r| r.shares.iter().copied()).collect();
            let ticks: usize = rs.iter().map(|r| r.ticks).sum();
            let erg: Vec<f64> = rs.iter().flat_map(|r| r.ergodic.iter().copied()).collect();
            let success: Vec<f64> = rs.iter().map(PilotRun::success).collect();
            rows.push(Row {
                group: g.clone(),
                rule: rule.as_str(),
                pilots: rs.len(),
                trials: rs.iter().map(|r| r.trials).sum(),
                successes: rs.iter().map(|r| r.successes).sum(),
                success: mean(&success),
                human_share: (!shares.is_empty()).then(|| mean(&shares)),
                agreement: [0, 1].map(|i| {
                    rs.iter().map(|r| r.agree[i]).sum::<usize>() as f64 / ticks.max(1) as f64
                }),
                ergodicity: mean(&erg),
                outcomes,
                undominated: true,
            });
        }
    }
    mark_front(&mut rows);
    let pairs = pairs(spec, &runs);
    Ok(Comparison {
        participants: spec.study.participants,
        seed: spec.study.seed,
        condition: spec.condition.as_str(),
        variant: spec
            .study
            .setup
            .variants
            .first()
            .map_or("nonlinear", |v| v.as_str()),
        trials_per_rule: spec.trials,
        rows,
        pairs,
    })
}

/// Marks, within each group, the rules no other rule beats on both success and human share.
fn mark_front(rows: &mut [Row]) {
    let key = |r: &Row| (r.success, r.human_share.unwrap_or(0.0));
    let snapshot: Vec<(String, (f64, f64))> =
        rows.iter().map(|r| (r.group.clone(), key(r))).collect();
    for r in rows.iter_mut() {
        let (s, h) = key(r);
        r.undominated = !snapshot
            .iter()
            .any(|(g, (s2, h2))| *g == r.group && *s2 >= s && *h2 >= h && (*s2 > s || *h2 > h));
    }
}

/// Paired t-tests between every two rules on the participants' success, Holm-adjusted.
fn pairs(spec: &CompareSpec, runs: &BTreeMap<(String, usize), Vec<PilotRun>>) -> Vec<Pair> {
    let success = |k: usize| -> Vec<f64> {
        runs.get(&("participants".to_string(), k))
            .map(|rs| rs.iter().map(PilotRun::success).collect())
            .unwrap_or_default()
    };
    let mut out = Vec::new();
    let n = spec.rules.len();
    for i in 0..n {
        for j in i + 1..n {
            let (a, b) = (success(i), success(j));
            let d: Vec<f64> = a.iter().zip(&b).map(|(x, y)| x - y).collect();
            let test = paired_t_test(&a, &b).filter(|t| t.0.is_finite() && t.2.is_finite());
            let note = match (&test, a.len()) {
                (Some(_), _) => None,
                (None, n) if n < 2 => Some("fewer than 2 participants".to_string()),
                (None, _) if d.iter().all(|&x| x == d[0]) => Some(format!(
                    "every participant's difference is {:+.3}: no variance to test",
                    d[0]
                )),
                (None, _) => Some("the test could not be computed".to_string()),
            };
            out.push(Pair {
                a: spec.rules[i].as_str(),
                b: spec.rules[j].as_str(),
                difference: if d.is_empty() { 0.0 } else { mean(&d) },
                t: test.map(|t| t.0),
                p: test.map(|t| t.2),
                p_holm: None,
                note,
            });
        }
    }
    let tested: Vec<usize> = (0..out.len()).filter(|&k| out[k].p.is_some()).collect();
    let adjusted = holm(
        &tested
            .iter()
            .map(|&k| out[k].p.unwrap_or(1.0))
            .collect::<Vec<_>>(),
    );
    for (&k, p) in tested.iter().zip(adjusted) {
        out[k].p_holm = Some(p);
    }
    out
}

/// `compare.md`.
pub(crate) fn markdown(c: &Comparison, command: &str) -> String {
    let mut s = String::new();
    s += "# Allocation rules compared on the same pilots\n\n";
    s += &format!(
        "Made by `{command}`.\n\n{} simulated participants (the study's population, after the study's introduction), \
         each flying {} trials of the {} condition ({} variant) under every rule, from the same practice and the same trial seeds; \
         and the peers' pilots, flying the same trials under every rule (under Expert when the condition needs a participant's data). \
         These are simulated pilots, not people: the table says how the rules treat these models of people, and predicts, \
         not measures, what people would do.\n\n",
        c.participants, c.trials_per_rule, c.condition, c.variant
    );
    s += "Human share: how near the applied control is to the human's rather than the autonomy's, \
          |u - u_a| / (|u - u_h| + |u - u_a|) (L1), averaged over the ticks where the two differ \
          (1: the human's control applied; 0: the autonomy's; 1 - alpha under a blend). \
          Agreement: the share of ticks where the two controls agree in sign (main / side engine). \
          Ergodicity: the mean ergodic metric of the paths (lower is more ergodic). \
          Front: no other rule of the group has both more success and more human share.\n\n";
    s += "| pilots | rule | success | human share | agreement (main / side) | ergodicity | outcomes | front |\n";
    s += "| --- | --- | --- | --- | --- | --- | --- | --- |\n";
    for r in &c.rows {
        let outcomes: Vec<String> = r.outcomes.iter().map(|(o, n)| format!("{o} {n}")).collect();
        s += &format!(
            "| {} ({}) | {} | {} ({} of {}) | {} | {} / {} | {:.4} | {} | {} |\n",
            r.group,
            r.pilots,
            r.rule,
            percent(r.success, 1),
            r.successes,
            r.trials,
            r.human_share
                .map_or("no tick where the controls differ".into(), |s| percent(
                    s, 1
                )),
            percent(r.agreement[0], 1),
            percent(r.agreement[1], 1),
            r.ergodicity,
            outcomes.join(", "),
            if r.undominated { "yes" } else { "" }
        );
    }
    s += "\n## Paired tests on the participants' success\n\n";
    if c.pairs.is_empty() {
        s += "One rule was flown: there is no pair of rules to test.\n";
    } else {
        s += "Paired t-tests on each participant's share of successful trials, Holm-adjusted over all pairs.\n\n";
        s += "| rule a | rule b | mean difference (a - b) | t | p | p (Holm) |\n";
        s += "| --- | --- | --- | --- | --- | --- |\n";
    }
    for p in &c.pairs {
        let num = |v: Option<f64>, f: &dyn Fn(f64) -> String| v.map_or("-".into(), f);
        s += &format!(
            "| {} | {} | {:+.3} | {} | {} | {} |\n",
            p.a,
            p.b,
            p.difference,
            num(p.t, &|t| format!("{t:.2}")),
            p.note
                .clone()
                .unwrap_or_else(|| num(p.p, &|v| format!("{v:.4}"))),
            num(p.p_holm, &|v| format!("{v:.4}")),
        );
    }
    s += "\n![success against the human's share](success-vs-share.png)\n\nThe figure: one point per rule and pilot group, the participants' labelled; each group's front filled and joined.\n";
    s
}

/// Writes `compare.md`, `compare.json` and `success-vs-share.png` into `out`.
pub(crate) fn write(c: &Comparison, out: &Path, command: &str) -> Result<()> {
    let json = serde_json::to_string_pretty(c).map_err(Error::stopped)?;
    let put = |name: &str, text: &str| {
        std::fs::write(out.join(name), text).map_err(Error::io("write", out.join(name)))
    };
    put("compare.json", &(json + "\n"))?;
    put("compare.md", &markdown(c, command))?;
    let mut groups: Vec<(String, Vec<Point>)> = Vec::new();
    for r in &c.rows {
        if !groups.iter().any(|g| g.0 == r.group) {
            groups.push((r.group.clone(), Vec::new()));
        }
        let g = groups.iter_mut().find(|g| g.0 == r.group).expect("group");
        g.1.push(Point {
            label: r.rule.to_string(),
            x: r.human_share.unwrap_or(f64::NAN),
            y: r.success,
            front: r.undominated,
        });
    }
    scatter(
        &out.join("success-vs-share.png"),
        "Success against the human's share (filled: undominated; labelled: participants)",
        "human's share of the applied control",
        "success",
        &groups,
    )
}

/// One labelled point of [`scatter`]; `front` points are drawn filled and joined.
pub(crate) struct Point {
    pub(crate) label: String,
    pub(crate) x: f64,
    pub(crate) y: f64,
    pub(crate) front: bool,
}

/// Points, one series per group (a colour each), on axes from 0 to 1: each group's `front`
/// points filled and joined in x order, the others hollow; the first group's points labelled
/// (the others' would crowd them).
fn scatter(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    groups: &[(String, Vec<Point>)],
) -> Result<()> {
    plots::register_font();
    let e = plots::err(path);
    let root = BitMapBackend::new(path, (1000, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(&e)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (plots::FAMILY, 22))
        .margin(18)
        .x_label_area_size(44)
        .y_label_area_size(70)
        .build_cartesian_2d(-0.02f64..1.08, -0.02f64..1.05)
        .map_err(&e)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style((plots::FAMILY, 14))
        .draw()
        .map_err(&e)?;
    for (i, (name, points)) in groups.iter().enumerate() {
        let c = plots::colour(i + 1);
        let finite: Vec<&Point> = points
            .iter()
            .filter(|p| p.x.is_finite() && p.y.is_finite())
            .collect();
        let mut front: Vec<(f64, f64)> = finite
            .iter()
            .filter(|p| p.front)
            .map(|p| (p.x, p.y))
            .collect();
        front.sort_by(|a, b| a.0.total_cmp(&b.0));
        chart
            .draw_series(LineSeries::new(front, c.mix(0.6).stroke_width(2)))
            .map_err(&e)?
            .label(name.clone())
            .legend(move |(x, y)| Circle::new((x + 10, y), 5, c.filled()));
        for p in finite {
            let style = if p.front {
                c.filled()
            } else {
                c.stroke_width(2)
            };
            chart
                .draw_series(std::iter::once(Circle::new((p.x, p.y), 6, style)))
                .map_err(&e)?;
            if i > 0 {
                continue;
            }
            chart
                .draw_series(std::iter::once(Text::new(
                    p.label.clone(),
                    (p.x + 0.012, p.y + 0.012),
                    (plots::FAMILY, 13).into_font().color(&c),
                )))
                .map_err(&e)?;
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .label_font((plots::FAMILY, 14))
        .position(SeriesLabelPosition::LowerLeft)
        .draw()
        .map_err(&e)?;
    root.present().map_err(&e)?;
    Ok(())
}

/// Every rule, in the order `--rules` lists them by default.
pub(crate) fn all_rules() -> Vec<AllocationRule> {
    AllocationRule::VARIANTS.to_vec()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(group: &str, success: f64, share: f64) -> Row {
        Row {
            group: group.into(),
            rule: "x",
            pilots: 1,
            trials: 1,
            successes: 0,
            success,
            human_share: Some(share),
            agreement: [0.0; 2],
            ergodicity: 0.0,
            outcomes: BTreeMap::new(),
            undominated: true,
        }
    }

    #[test]
    fn the_front_keeps_what_no_rule_beats_on_both() {
        let mut rows = vec![
            row("p", 0.9, 0.0),
            row("p", 0.5, 0.5),
            row("p", 0.4, 0.4),
            row("p", 0.2, 1.0),
            row("q", 0.1, 0.1),
        ];
        mark_front(&mut rows);
        let front: Vec<bool> = rows.iter().map(|r| r.undominated).collect();
        assert_eq!(front, [true, true, false, true, true]);
    }
}
