//! The report's sections (SPEC 9), one function each. Each returns its markdown and the
//! families of tests it computed; [`super::findings`] reads the families.
use crate::error::Result;

use super::family::{Family, fmt_mean, group_mean};
use super::read::{ALL_FIVE, OFFLINE, OnlineCounts, SOURCES, Trial, VariantData, block_trials};
use crate::analysis::ergodic::Ergodic;
use crate::analysis::plots;
use crate::analysis::stats::{self, TestResult};
use crate::config::Named;
use crate::config::{Condition, Variant};
use crate::state::Phase;
use std::fmt::Write as _;
use std::path::Path;

/// What a variant's sections computed.
#[derive(Default)]
pub(crate) struct VariantResults {
    pub(crate) variant: Variant,
    pub(crate) success: Family,
    /// All trajectories, the unsuccessful ones, the successful ones.
    pub(crate) ergodic: [Family; 3],
    /// Main and side thruster.
    pub(crate) agreement: [Family; 2],
    pub(crate) online_first: Family,
    pub(crate) online_last: Family,
    /// Share of participants succeeding in each Online trial.
    pub(crate) online_curve: Vec<f64>,
    /// What the Online learner learned, by trial within Online (trials that record it).
    pub(crate) online_samples: Vec<OnlineByTrial>,
    /// Per participant: mean offline Koopman success minus User Only success (of 10).
    pub(crate) improvement: Vec<f64>,
    pub(crate) markdown: String,
}

impl VariantResults {
    pub(crate) fn tests(&self) -> Vec<TestResult> {
        let mut all: Vec<&Family> = vec![&self.success];
        all.extend(self.ergodic.iter());
        all.extend(self.agreement.iter());
        all.extend([&self.online_first, &self.online_last]);
        all.iter().flat_map(|f| f.tests().cloned()).collect()
    }
}

fn online_trials(s: &[Trial]) -> Vec<&Trial> {
    s.iter()
        .filter(|t| t.phase == Some(Phase::Online))
        .collect()
}

fn successes<'a>(t: impl Iterator<Item = &'a Trial>) -> f64 {
    t.filter(|t| t.success()).count() as f64
}

/// Every section of one variant.
pub(crate) fn variant(v: &VariantData, out: Option<&Path>) -> Result<VariantResults> {
    let mut r = VariantResults {
        variant: v.variant,
        ..VariantResults::default()
    };
    let mut md = format!("## Variant: {}\n\n", v.variant);
    md += &success(v, out, &mut r)?;
    md += &trajectories(v, out)?;
    md += &ergodicity(v, out, &mut r)?;
    md += &agreement(v, out, &mut r)?;
    md += &learning(v, out, &mut r)?;
    md += &online(v, &mut r);
    md += &online_samples(v, &mut r);
    r.improvement = (0..v.sessions.len())
        .map(|i| {
            let g = |k: usize| r.success.groups[k].1[i];
            (g(1) + g(2) + g(3)) / 3.0 - g(0)
        })
        .collect();
    r.markdown = md;
    Ok(r)
}

/// Success per participant and condition: ANOVA, pairs, box plot with the Holm stars.
fn success(v: &VariantData, out: Option<&Path>, r: &mut VariantResults) -> Result<String> {
    let groups: Vec<(Condition, Vec<f64>)> = OFFLINE
        .iter()
        .map(|c| {
            let per = v
                .sessions
                .iter()
                .map(|s| successes(block_trials(s, *c)))
                .collect();
            (*c, per)
        })
        .collect();
    let vn = &v.variant;
    r.success = Family::compute(
        &format!("{vn}: success by condition"),
        &format!("{vn}: success"),
        groups,
    );
    let mut md = String::from(
        "### Success (successful trials of 10, per participant)\n\n| condition | mean | min | max |\n| --- | --- | --- | --- |\n",
    );
    for (c, s) in &r.success.groups {
        let lo = s.iter().copied().reduce(f64::min);
        let hi = s.iter().copied().reduce(f64::max);
        let _ = writeln!(
            md,
            "| {c} | {} | {} | {} |",
            fmt_mean(group_mean(s)),
            lo.map_or("-".into(), |x| x.to_string()),
            hi.map_or("-".into(), |x| x.to_string())
        );
    }
    let online: Vec<f64> = v
        .sessions
        .iter()
        .map(|s| successes(online_trials(s).into_iter()))
        .collect();
    let _ = writeln!(
        md,
        "| online (of 15) | {} | | |\n",
        fmt_mean(group_mean(&online))
    );
    md += &r.success.table();
    let brackets = if r.success.significant() {
        r.success
            .pairs
            .iter()
            .filter_map(|p| {
                let at = |g: &str| OFFLINE.iter().position(|c| c.as_str() == g);
                let ph = p.p_holm.filter(|p| *p < 0.05)?;
                Some((
                    at(&p.groups[0])?,
                    at(&p.groups[1])?,
                    stats::stars(ph).to_string(),
                ))
            })
            .collect()
    } else {
        Vec::new()
    };
    let fig = format!("success-{vn}.png");
    if let Some(out) = out {
        plots::box_plot(
            &out.join(&fig),
            &format!("Success per participant ({vn})"),
            "successful trials of 10",
            &r.success.groups,
            &brackets,
        )?;
    }
    let _ = writeln!(md, "\n![success]({fig})\n");
    Ok(md)
}

/// Every trajectory at low opacity, per condition x success/failure.
fn trajectories(v: &VariantData, out: Option<&Path>) -> Result<String> {
    let mut panels = Vec::new();
    for ok in [true, false] {
        for c in ALL_FIVE {
            let trajs: Vec<Vec<[f64; 2]>> = v
                .sessions
                .iter()
                .flat_map(|s| {
                    s.iter()
                        .filter(|t| t.condition == c && t.success() == ok)
                        .map(Trial::xy)
                })
                .collect();
            panels.push((
                format!("{c}, {}", if ok { "success" } else { "failure" }),
                trajs,
            ));
        }
    }
    let fig = format!("trajectories-{}.png", v.variant);
    let e = Ergodic::default();
    if let Some(out) = out {
        plots::trajectory_chart(
            &out.join(&fig),
            &format!("Trajectories ({}; goal-relative x, y in m)", v.variant),
            &panels,
            5,
            (e.lo, e.hi),
        )?;
    }
    Ok(format!("### Trajectories\n\n![trajectories]({fig})\n\n"))
}

/// The ergodic metric of each block trajectory of the four offline conditions: all of them,
/// the unsuccessful and the successful ones, each with its ANOVA and pairs (the paper's
/// F(3, 640), F(3, 310), F(3, 325)).
fn ergodicity(v: &VariantData, out: Option<&Path>, r: &mut VariantResults) -> Result<String> {
    let mut md = String::from(
        "### Ergodicity with respect to a Gaussian at the goal\n\nDomain x in [-10, 10] m, y in [-6, 7.33] m (the world, goal-relative); 10 x 10 cosine coefficients; Gaussian sigma 1 m (the goal circle's radius); the time average runs over the trial's recorded ticks, up to its end (a success ends the trial on arrival). Lower is closer to the goal distribution (more ergodic).\n\n",
    );
    let vn = &v.variant;
    type Keep = fn(&Trial) -> bool;
    let subsets: [(&str, Keep); 3] = [
        ("all trials", |_| true),
        ("unsuccessful trials", |t| !t.success()),
        ("successful trials", Trial::success),
    ];
    for (k, (label, keep)) in subsets.iter().enumerate() {
        let groups: Vec<(Condition, Vec<f64>)> = OFFLINE
            .iter()
            .map(|c| {
                let vals = v
                    .sessions
                    .iter()
                    .flat_map(|s| block_trials(s, *c).filter(|t| keep(t) && !t.x.is_empty()))
                    .map(Trial::ergodic)
                    .collect();
                (*c, vals)
            })
            .collect();
        let (name, pairs) = if k == 0 {
            (
                format!("{vn}: ergodic metric by condition"),
                format!("{vn}: ergodic metric"),
            )
        } else {
            (
                format!("{vn}: ergodic metric by condition ({label})"),
                format!("{vn}: ergodic metric, {label}"),
            )
        };
        r.ergodic[k] = Family::compute(&name, &pairs, groups);
        let _ = writeln!(md, "{}:\n\n{}", capitalised(label), r.ergodic[k].table());
    }
    md += &super::contents::outcome_counts(v);
    md += &super::contents::trajectory_contents(v, &r.ergodic[0]);
    let fig = format!("ergodicity-{vn}.png");
    if let Some(out) = out {
        plots::box_plot(
            &out.join(&fig),
            &format!("Ergodic metric per trajectory ({vn})"),
            "metric",
            &r.ergodic[0].groups,
            &[],
        )?;
    }
    let _ = writeln!(md, "![ergodicity]({fig})\n");
    Ok(md)
}

fn capitalised(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().chain(c).collect())
        .unwrap_or_default()
}

/// MDA agreement per thruster by model source (Individual, General, Expert), per participant.
fn agreement(v: &VariantData, out: Option<&Path>, r: &mut VariantResults) -> Result<String> {
    let mut md = String::from(
        "### MDA agreement per thruster by model source\n\nShare of a participant's ticks in that condition whose input MDA admitted, per thruster.\n\n",
    );
    let mut plotted = Vec::new();
    for (k, thruster) in ["main", "side"].iter().enumerate() {
        let groups: Vec<(Condition, Vec<f64>)> = SOURCES
            .iter()
            .map(|c| {
                let vals = v
                    .sessions
                    .iter()
                    .filter_map(|s| {
                        let (adm, n) = block_trials(s, *c).fold((0u64, 0usize), |(a, n), t| {
                            (a + t.admitted[k], n + t.x.len())
                        });
                        (n > 0).then(|| adm as f64 / n as f64)
                    })
                    .collect();
                (*c, vals)
            })
            .collect();
        r.agreement[k] = Family::compute(
            &format!("{}: {thruster} agreement by model source", v.variant),
            &format!("{}: {thruster} agreement", v.variant),
            groups,
        );
        let _ = writeln!(
            md,
            "{} thruster:\n\n{}",
            capitalised(thruster),
            r.agreement[k].table()
        );
        plotted.extend(
            r.agreement[k]
                .groups
                .iter()
                .map(|(c, vals)| (format!("{c} {thruster}"), vals.clone())),
        );
    }
    let fig = format!("agreement-{}.png", v.variant);
    if let Some(out) = out {
        plots::box_plot(
            &out.join(&fig),
            &format!("MDA agreement ({})", v.variant),
            "share of ticks admitted",
            &plotted,
            &[],
        )?;
    }
    let _ = writeln!(md, "![agreement]({fig})\n");
    Ok(md)
}

/// Success by trial number within each condition (the online learning curve).
fn learning(v: &VariantData, out: Option<&Path>, r: &mut VariantResults) -> Result<String> {
    let mut curves = Vec::new();
    for c in ALL_FIVE {
        let per: Vec<Vec<bool>> = v
            .sessions
            .iter()
            .map(|s| {
                s.iter()
                    .filter(|t| t.condition == c)
                    .map(Trial::success)
                    .collect()
            })
            .collect();
        let n = per.iter().map(Vec::len).max().unwrap_or(0);
        let curve: Vec<(f64, f64)> = (0..n)
            .filter_map(|k| {
                let vals: Vec<f64> = per
                    .iter()
                    .filter_map(|p| p.get(k).map(|&b| f64::from(u8::from(b))))
                    .collect();
                Some(((k + 1) as f64, group_mean(&vals)?))
            })
            .collect();
        if c == Condition::Online {
            r.online_curve = curve.iter().map(|p| p.1).collect();
        }
        curves.push((c.to_string(), curve));
    }
    let fig = format!("learning-{}.png", v.variant);
    if let Some(out) = out {
        plots::line_chart(
            &out.join(&fig),
            &format!("Success by trial number ({})", v.variant),
            "trial within the condition",
            "share of participants succeeding",
            &curves,
        )?;
    }
    Ok(format!(
        "### Success by trial number\n\n![learning]({fig})\n\n"
    ))
}

/// Online's first and last trials, as many as a block holds (the paper: ten of fifteen), as a
/// fifth condition beside the four offline ones (successes per participant; the paper's
/// F(4, 74) twice).
fn online(v: &VariantData, r: &mut VariantResults) -> String {
    let vn = &v.variant;
    let mut md = String::from(
        "### Online Koopman against the offline conditions\n\nSuccesses per participant; Online counted over its first trials, as many as a block of the other conditions holds (ten in the paper's protocol), then over its last as many.\n\n",
    );
    for (k, which) in ["first", "last"].iter().enumerate() {
        let mut groups = r.success.groups.clone();
        let per: Vec<f64> = v
            .sessions
            .iter()
            .map(|s| {
                let o = online_trials(s);
                let block = block_trials(s, Condition::UserOnly).count();
                let part = if k == 0 {
                    &o[..o.len().min(block)]
                } else {
                    &o[o.len().saturating_sub(block)..]
                };
                successes(part.iter().copied())
            })
            .collect();
        groups.push((Condition::Online, per));
        let f = Family::compute(
            &format!("{vn}: success with online's {which} trials"),
            &format!("{vn}: success, online's {which} trials"),
            groups,
        );
        let _ = writeln!(md, "Online's {which} trials:\n\n{}", f.table());
        if k == 0 {
            r.online_first = f;
        } else {
            r.online_last = f;
        }
    }
    md
}

/// One trial number within Online, over the participants whose log records what the learner
/// learned (`stats.json`'s `online_samples`).
#[derive(Debug, Clone, serde::Serialize)]
pub(crate) struct OnlineByTrial {
    /// The trial within Online, from 1.
    pub(crate) trial: usize,
    pub(crate) participants: usize,
    /// The share of those participants who succeeded.
    pub(crate) success: f64,
    /// The mean number of samples learned in the trial.
    pub(crate) samples: f64,
    /// Of all those samples, the share pairing the transition with a thrust MDA cut on the
    /// main and on the side axis (`None`: no sample learned).
    pub(crate) cut_main: Option<f64>,
    pub(crate) cut_side: Option<f64>,
}

/// A count and its share of `of`, as the Online table prints them.
fn share(n: u32, of: u32) -> String {
    if of == 0 {
        format!("{n}")
    } else {
        format!("{n} ({:.0}%)", 100.0 * f64::from(n) / f64::from(of))
    }
}

/// What the Online learner learned, per trial and participant: the samples, and the share of
/// them pairing the transition with a human input MDA cut (the measured cause of
/// Online's slow learning under the authors' `raw` learner; `docs/participants.md`).
fn online_samples(v: &VariantData, r: &mut VariantResults) -> String {
    let per: Vec<(&str, Vec<(&Trial, OnlineCounts)>)> = v
        .names
        .iter()
        .zip(&v.sessions)
        .map(|(name, s)| {
            let o = online_trials(s)
                .into_iter()
                .filter_map(|t| t.online.map(|c| (t, c)))
                .collect();
            (*name, o)
        })
        .collect();
    let mut md = String::from("### What the Online learner learned\n\n");
    let any_online = v.sessions.iter().any(|s| !online_trials(s).is_empty());
    if per.iter().all(|p| p.1.is_empty()) {
        md += if any_online {
            "Not recorded: these logs are older than `trials.csv`'s `online_samples` columns.\n\n"
        } else {
            "No Online trials.\n\n"
        };
        return md;
    }
    md += "Per Online trial: the samples learned (the transitions the learner took), and how many of them pair the transition with a thrust of the person's that MDA cut on the main or the side axis (their raw input fires that engine, the control that reached the lander does not). Under the authors' `raw` learner each of those teaches the model a thrust that never reached the lander (`docs/participants.md`, \"Why Online learns slowly\").\n\n";
    md += "| trial within Online | participants | success | samples learned (mean) | cut main | cut side |\n| --- | --- | --- | --- | --- | --- |\n";
    let n = per.iter().map(|p| p.1.len()).max().unwrap_or(0);
    for k in 0..n {
        let at: Vec<&(&Trial, OnlineCounts)> = per.iter().filter_map(|p| p.1.get(k)).collect();
        let total: u32 = at.iter().map(|a| a.1.samples).sum();
        let cut = |i: usize| at.iter().map(|a| a.1.cut[i]).sum::<u32>();
        let frac = |c: u32| (total > 0).then(|| f64::from(c) / f64::from(total));
        let row = OnlineByTrial {
            trial: k + 1,
            participants: at.len(),
            success: at.iter().filter(|a| a.0.success()).count() as f64 / at.len() as f64,
            samples: f64::from(total) / at.len() as f64,
            cut_main: frac(cut(0)),
            cut_side: frac(cut(1)),
        };
        let pct = |f: Option<f64>| f.map_or("-".to_string(), |f| format!("{:.0}%", 100.0 * f));
        let _ = writeln!(
            md,
            "| {} | {} | {:.2} | {:.0} | {} | {} |",
            row.trial,
            row.participants,
            row.success,
            row.samples,
            pct(row.cut_main),
            pct(row.cut_side)
        );
        r.online_samples.push(row);
    }
    md += "\n<details><summary>Per participant and trial</summary>\n\n| participant | trial within Online | trial | outcome | samples learned | cut main | cut side |\n| --- | --- | --- | --- | --- | --- | --- |\n";
    for (name, trials) in &per {
        for (k, (t, c)) in trials.iter().enumerate() {
            let _ = writeln!(
                md,
                "| {name} | {} | {} | {} | {} | {} | {} |",
                k + 1,
                t.index,
                t.outcome,
                c.samples,
                share(c.cut[0], c.samples),
                share(c.cut[1], c.samples)
            );
        }
    }
    md += "\n</details>\n\n";
    md
}
