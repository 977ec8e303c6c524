//! The power tables, once every replicate is in: for each finding and size, the share of
//! replicates in which it held (a test that could not be computed did not find the effect),
//! with its 95% Wilson interval; the effect sizes' median and quartiles; one power curve per
//! finding (a figure per family of tests, the 80% line drawn). It depends only on the replicates'
//! files, so shards run in any order give byte-identical tables.
use crate::error::{Error, Result};

use super::online_curve::OnlineAtSize;
use super::{Replicate, read_replicate, replicate_file};
use crate::analysis::plots;
use crate::analysis::report::{FindingId, OnlineCurve};
use crate::analysis::stats::wilson_95;
use crate::analysis::stats::{percent, quantile};
use crate::analysis::targets::{TargetFile, Targets};
use crate::bookkeeping::files::write_new_file;
use crate::calibrate::summary::targets_table;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::Path;

/// The power conventionally asked for.
pub(crate) const TARGET_POWER: f64 = 0.8;

/// One finding at one size.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct PowerCell {
    pub(crate) participants: usize,
    /// Replicates in which the finding held, and in which its test could be computed.
    pub(crate) held: u32,
    pub(crate) computed: u32,
    pub(crate) power: f64,
    pub(crate) ci95: (f64, f64),
}

#[derive(Debug, Clone, Serialize)]
pub(crate) struct FindingPower {
    pub(crate) section: String,
    #[serde(rename = "claim")]
    pub(crate) id: FindingId,
    pub(crate) paper: String,
    pub(crate) cells: Vec<PowerCell>,
    /// The smallest size whose power reaches 80%, when one does.
    pub(crate) sufficient_size: Option<usize>,
}

/// An effect size's spread over the replicates at one size.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct EffectSpread {
    pub(crate) participants: usize,
    /// Replicates in which it was defined.
    pub(crate) n: usize,
    pub(crate) median: Option<f64>,
    pub(crate) q1: Option<f64>,
    pub(crate) q3: Option<f64>,
}

#[derive(Debug, Clone, Serialize)]
pub(crate) struct PowerFile {
    pub(crate) replicates: u32,
    pub(crate) sizes: Vec<usize>,
    pub(crate) findings: Vec<FindingPower>,
    pub(crate) effects: BTreeMap<String, Vec<EffectSpread>>,
    /// Per size, each replicate's population numbers (the calibration's targets).
    pub(crate) population: Vec<(usize, Vec<Targets>)>,
    /// Per size, Online's learning curve over the studies (the main variant).
    pub(crate) online: Vec<OnlineAtSize>,
    /// With `--population`'s draws: each finding's size for 80% power over the population's
    /// uncertainty.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) sample_sizes: Option<super::sample_size::SampleSizes>,
}

/// The power table from the replicates.
pub(crate) fn tabulate(reps: &[Replicate], sizes: &[usize]) -> PowerFile {
    let n = reps.len() as u32;
    let mut findings: Vec<FindingPower> = Vec::new();
    let mut effects: BTreeMap<String, Vec<EffectSpread>> = BTreeMap::new();
    for (k, &size) in sizes.iter().enumerate() {
        // The findings in the order of the first replicate's table.
        let first = reps.first().map_or(&[][..], |r| &r.sizes[k].verdicts[..]);
        for (i, v) in first.iter().enumerate() {
            let (mut held, mut computed) = (0, 0);
            for r in reps {
                if let Some(h) = r.sizes[k].verdicts.iter().find(|w| w.id == v.id) {
                    computed += u32::from(h.holds.is_some());
                    held += u32::from(h.holds == Some(true));
                }
            }
            let cell = PowerCell {
                participants: size,
                held,
                computed,
                power: if n > 0 {
                    f64::from(held) / f64::from(n)
                } else {
                    0.0
                },
                ci95: wilson_95(held, n),
            };
            if k == 0 {
                findings.push(FindingPower {
                    section: v.section.clone(),
                    id: v.id,
                    paper: v.paper.clone(),
                    cells: Vec::new(),
                    sufficient_size: None,
                });
            }
            if let Some(f) = findings.get_mut(i) {
                f.cells.push(cell);
            }
        }
        let names: Vec<String> = reps
            .first()
            .map(|r| r.sizes[k].effects.iter().map(|e| e.name.clone()).collect())
            .unwrap_or_default();
        for name in names {
            let mut vals: Vec<f64> = reps
                .iter()
                .filter_map(|r| r.sizes[k].effects.iter().find(|e| e.name == name)?.value)
                .filter(|v| v.is_finite())
                .collect();
            vals.sort_by(f64::total_cmp);
            effects.entry(name).or_default().push(EffectSpread {
                participants: size,
                n: vals.len(),
                median: quantile(&vals, 0.5),
                q1: quantile(&vals, 0.25),
                q3: quantile(&vals, 0.75),
            });
        }
    }
    for f in &mut findings {
        f.sufficient_size = f
            .cells
            .iter()
            .find(|c| c.power >= TARGET_POWER)
            .map(|c| c.participants);
    }
    let population = sizes
        .iter()
        .enumerate()
        .map(|(k, &size)| {
            let t = reps
                .iter()
                .filter_map(|r| r.sizes.get(k)?.targets)
                .collect();
            (size, t)
        })
        .collect();
    let online = sizes
        .iter()
        .enumerate()
        .filter_map(|(k, &size)| {
            let curves: Vec<&OnlineCurve> = reps
                .iter()
                .filter_map(|r| r.sizes.get(k)?.online.as_ref())
                .collect();
            OnlineAtSize::of(size, &curves)
        })
        .collect();
    PowerFile {
        replicates: n,
        sizes: sizes.to_vec(),
        findings,
        effects,
        population,
        online,
        sample_sizes: None,
    }
}

/// `81% [72%, 87%]`, saying when the test could not be computed in some studies.
fn cell_text(c: &PowerCell, replicates: u32) -> String {
    if c.computed == 0 {
        return "cannot be computed".into();
    }
    let mut s = format!(
        "{} [{}, {}]",
        percent(c.power, 0),
        percent(c.ci95.0, 0),
        percent(c.ci95.1, 0)
    );
    if c.computed < replicates {
        s += &format!(" (computable in {} of {replicates})", c.computed);
    }
    s
}

fn fmt_opt(x: Option<f64>) -> String {
    x.map_or("-".into(), |v| format!("{v:.3}"))
}

/// `power.md`.
/// The summary with the scene's notes (`SceneConfig::notices`) in bold under its title.
fn with_notes(md: &str, notes: &[String]) -> String {
    if notes.is_empty() {
        return md.to_string();
    }
    let (title, rest) = md.split_once("\n\n").unwrap_or((md, ""));
    let lines: String = notes
        .iter()
        .map(|n| format!("**Note: {n}.**\n\n"))
        .collect();
    format!("{title}\n\n{lines}{rest}")
}

pub(crate) fn markdown(p: &PowerFile) -> String {
    let mut md = format!(
        "# How many participants? Power of the paper's findings\n\n{} simulated studies per size, each a new draw of the population from its own seed; sizes nested within a study (its first {} participants are also its first of the larger sizes). A finding's power is the share of studies in which it held, in the paper's direction, at alpha = 0.05, after Holm where the paper used it, and for a pairwise claim only after a significant ANOVA (the findings table of `mbsc report`). A test that could not be computed did not find the effect. Intervals: 95% Wilson. For a claim of *no* effect (\"no other pair differs\", agreement, User Only against Online) the share is how often a study agrees with the paper, which falls as the study grows if there is a small true effect; it is not a power.\n\n",
        p.replicates,
        p.sizes.first().copied().unwrap_or(0)
    );
    for (k, &size) in p.sizes.iter().enumerate() {
        let most = p
            .findings
            .iter()
            .filter(|f| f.cells.get(k).is_some_and(|c| c.power > 0.5))
            .count();
        let _ = writeln!(
            md,
            "With {size} participants, {most} of the {} findings hold in more than half of the studies.",
            p.findings.len()
        );
    }
    md += "\n";
    md += "| section | the paper's claim | paper |";
    for s in &p.sizes {
        let _ = write!(md, " {s} participants |");
    }
    md += " 80% power at |\n| --- | --- | --- |";
    for _ in &p.sizes {
        md += " --- |";
    }
    md += " --- |\n";
    for f in &p.findings {
        let _ = write!(md, "| {} | {} | {} |", f.section, f.id, f.paper);
        for c in &f.cells {
            let _ = write!(md, " {} |", cell_text(c, p.replicates));
        }
        let _ = writeln!(
            md,
            " {} |",
            f.sufficient_size
                .map_or("not within these sizes".into(), |s| format!("{s}"))
        );
    }
    md += "\n## In words\n\n";
    for f in &p.findings {
        let parts: Vec<String> = f
            .cells
            .iter()
            .map(|c| {
                format!(
                    "with {} participants in {} of studies",
                    c.participants,
                    percent(c.power, 0)
                )
            })
            .collect();
        let _ = writeln!(md, "- {}: holds {}.", f.id, parts.join(", "));
    }
    md += "\n## Effect sizes (median [first quartile, third quartile] over the studies)\n\n| effect |";
    for s in &p.sizes {
        let _ = write!(md, " {s} participants |");
    }
    md += "\n| --- |";
    for _ in &p.sizes {
        md += " --- |";
    }
    md += "\n";
    for (name, spread) in &p.effects {
        let _ = write!(md, "| {name} |");
        for e in spread {
            let _ = write!(
                md,
                " {} [{}, {}] |",
                fmt_opt(e.median),
                fmt_opt(e.q1),
                fmt_opt(e.q3)
            );
        }
        md += "\n";
    }
    md += "\n## The simulated population (the calibration's three numbers, and the safety cap)\n\n";
    let paper = TargetFile::paper();
    for (size, t) in &p.population {
        if t.is_empty() {
            continue;
        }
        let _ = writeln!(md, "{size} participants:\n");
        md += &targets_table(t, &paper);
        md += "\n";
    }
    md += &super::online_curve::markdown(&p.online);
    if let Some(s) = &p.sample_sizes {
        md += &super::sample_size::markdown(s, &p.sizes);
    }
    for family in families(p) {
        let _ = writeln!(md, "![{family}]({})\n", figure_name(&family));
    }
    md
}

/// The figure a finding's curve goes in: its test family ("Success", "Ergodicity, all
/// trajectories", ...: [`crate::analysis::report::Claim::family`]); a few curves to a figure.
fn family_of(f: &FindingPower) -> String {
    f.id.claim.family()
}

fn families(p: &PowerFile) -> Vec<String> {
    let mut s: Vec<String> = Vec::new();
    for f in &p.findings {
        let fam = family_of(f);
        if !s.contains(&fam) {
            s.push(fam);
        }
    }
    s
}

fn figure_name(section: &str) -> String {
    let slug: String = section
        .to_lowercase()
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
        .collect();
    format!("power-{slug}.png")
}

/// The summary's file written last: there, the summary is whole.
pub(crate) const SUMMARY_LAST: &str = "power.md";

/// Writes `power.md`, `power.json` and the figures into `dir`, from the replicates in `out`
/// (the run folder publishes them: `RunFolder::publish`).
pub(crate) fn write(
    out: &Path,
    dir: &Path,
    sizes: &[usize],
    replicates: u32,
    sample_sizes: impl FnOnce(&[Replicate]) -> Option<super::sample_size::SampleSizes>,
    notes: &[String],
) -> Result<()> {
    let reps: Vec<Replicate> = (0..replicates)
        .map(|r| read_replicate(&replicate_file(out, r)))
        .collect::<Result<_, _>>()?;
    let mut p = tabulate(&reps, sizes);
    p.sample_sizes = sample_sizes(&reps);
    for family in families(&p) {
        let mut series: Vec<(String, Vec<(f64, f64)>)> = p
            .findings
            .iter()
            .filter(|f| family_of(f) == family)
            .map(|f| {
                let pts = f
                    .cells
                    .iter()
                    .map(|c| (c.participants as f64, c.power))
                    .collect();
                (f.id.to_string(), pts)
            })
            .collect();
        let (lo, hi) = (
            *sizes.first().unwrap_or(&0) as f64,
            *sizes.last().unwrap_or(&0) as f64,
        );
        series.push((
            "80% power".into(),
            vec![(lo, TARGET_POWER), (hi, TARGET_POWER)],
        ));
        plots::line_chart(
            &dir.join(figure_name(&family)),
            &format!("Power: {family}"),
            "participants",
            "share of studies in which the finding holds",
            &series,
        )?;
    }
    write_new_file(
        &dir.join("power.json"),
        &serde_json::to_string_pretty(&p).map_err(Error::stopped)?,
    )?;
    write_new_file(&dir.join(SUMMARY_LAST), &with_notes(&markdown(&p), notes))
}

#[cfg(test)]
mod tests {
    use super::super::{AtSize, Effect, Verdict};
    use super::*;

    fn rep(r: u32, holds: [Option<bool>; 2], d: f64) -> Replicate {
        let v = |h| Verdict {
            section: "Efficacy".into(),
            id: FindingId::of(
                crate::analysis::report::finding_id::Claim::SuccessEffect,
                crate::config::Variant::Nonlinear,
            ),
            paper: "p < 0.01".into(),
            holds: h,
        };
        Replicate {
            replicate: r,
            seed: u64::from(r),
            sizes: holds
                .iter()
                .zip([8, 16])
                .map(|(&h, n)| AtSize {
                    participants: n,
                    verdicts: vec![v(h)],
                    effects: vec![Effect {
                        name: "d".into(),
                        value: Some(d * n as f64),
                    }],
                    targets: None,
                    // Study r reaches the offline level at trial r + 3 (study 3 never does).
                    online: Some(OnlineCurve {
                        success_by_trial: vec![0.1 * f64::from(r); 6],
                        offline_level: 0.5,
                        reaches_at: (r < 3).then_some(r as usize + 3),
                    }),
                })
                .collect(),
        }
    }

    #[test]
    fn power_is_the_share_of_studies_that_found_it() {
        let reps = vec![
            rep(0, [Some(true), Some(true)], 1.0),
            rep(1, [Some(false), Some(true)], 2.0),
            rep(2, [None, Some(true)], 3.0),
            rep(3, [Some(true), Some(false)], 4.0),
        ];
        let p = tabulate(&reps, &[8, 16]);
        let c = &p.findings[0].cells;
        assert_eq!((c[0].held, c[0].computed), (2, 3));
        assert_eq!(
            c[0].power, 0.5,
            "a test that cannot be computed does not find it"
        );
        assert_eq!(c[1].power, 0.75);
        assert_eq!(c[1].ci95, wilson_95(3, 4));
        assert_eq!(p.findings[0].sufficient_size, None);
        let e = &p.effects["d"];
        assert_eq!(e[0].median, Some(20.0));
        assert_eq!(e[1].q1, Some(28.0));
        let md = markdown(&p);
        assert!(
            md.contains(
                "| Efficacy | Success: the condition has an effect (nonlinear) | p < 0.01 | 50% ["
            ),
            "{md}"
        );
        assert!(
            md.contains("with 16 participants in 75% of studies"),
            "{md}"
        );
        // Online's curve: the mean success by trial, the share reached by each trial.
        let o = &p.online[1];
        assert_eq!((o.participants, o.studies, o.never), (16, 4, 1));
        assert!((o.success_by_trial[0] - 0.15).abs() < 1e-12, "{o:?}");
        assert_eq!(o.reached_by_trial, vec![0.0, 0.0, 0.25, 0.5, 0.75, 0.75]);
        assert_eq!(o.median_reach, Some(4.0));
        assert!(md.contains("| 4 | 0.15 | 50% | 0.15 | 50% |"), "{md}");
        assert!(md.contains("| trial 4 | never in 1 of 4 |"), "{md}");
    }
}
