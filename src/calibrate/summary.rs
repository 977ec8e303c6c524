//! What a finished calibration writes: `fitted-scene.ron` (the scene with the fitted
//! population), `calibration.md` (the fitted parameters, the three targets against the fit
//! with intervals over the replicate studies, convergence), `calibration.json` and
//! `convergence.png`.
use crate::error::{Error, Result};

use super::hierarchy::POPULATION_FILE;
use super::traits::{TRAITS, get, is_fitted};
use super::{CalibrateSpec, Evaluation, KNOBS, means};
use crate::analysis::plots;
use crate::analysis::targets::{TargetFile, Targets};
use crate::bookkeeping::files::write_new_file;
use crate::config::population::{OperatorPopulation, PopulationConfig};
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, StudentsT};
use std::fmt::Write;
use std::path::Path;

/// The best candidate of a calibration.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct Fit {
    /// CMA-ES's final mean, flown on the replicate seeds: the fitted population.
    pub(crate) fitted: Evaluation,
    /// The best single candidate flown (for the convergence; not the fit, being the luckiest
    /// of many noisy flights).
    pub(crate) best: Evaluation,
    pub(crate) evaluations: usize,
    /// Per generation: the best distance so far and the generation's median.
    pub(crate) convergence: Vec<(f64, f64)>,
}

/// Mean and 95% t-interval of `v` (`None` with fewer than two values).
pub(crate) fn interval(v: &[f64]) -> Option<(f64, f64, f64)> {
    let n = v.len();
    if n < 2 {
        return None;
    }
    let m = crate::analysis::stats::mean(v);
    let sd = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
    let t = StudentsT::new(0.0, 1.0, (n - 1) as f64)
        .ok()?
        .inverse_cdf(0.975);
    let h = t * sd / (n as f64).sqrt();
    Some((m, m - h, m + h))
}

/// One row of the targets table: the replicates' values of one number.
fn target_row(name: &str, paper: &str, vals: &[Option<f64>], digits: usize) -> String {
    let v: Vec<f64> = vals.iter().flatten().copied().collect();
    let each = vals
        .iter()
        .map(|x| x.map_or("-".to_string(), |x| format!("{x:.digits$}")))
        .collect::<Vec<_>>()
        .join(", ");
    let fit = match (interval(&v), v.first()) {
        (Some((m, lo, hi)), _) => {
            format!("{m:.digits$} [{lo:.digits$}, {hi:.digits$}]")
        }
        (None, Some(x)) => format!("{x:.digits$} (one replicate: no interval)"),
        (None, None) => "cannot be computed: no such trials".into(),
    };
    format!("| {name} | {paper} | {fit} | {each} |\n")
}

/// The targets table of `reps` against `targets` (shared with `mbsc power`'s summary).
pub(crate) fn targets_table(reps: &[Targets], targets: &TargetFile) -> String {
    let mut md = format!(
        "| number | {} | simulated: mean [95% interval over the replicate studies] | each replicate |\n| --- | --- | --- | --- |\n",
        targets.column
    );
    let col = |f: fn(&Targets) -> Option<f64>| reps.iter().map(f).collect::<Vec<_>>();
    md += &target_row(
        "success over the four blocks (fitted)",
        &targets.success.shown,
        &col(|t| t.success),
        3,
    );
    md += &target_row(
        "mean Online trial, ticks (fitted)",
        &targets.online_ticks.shown,
        &col(|t| t.online_ticks),
        1,
    );
    md += &target_row(
        "success ANOVA eta squared (fitted)",
        &targets.eta_squared.shown,
        &col(|t| t.eta_squared),
        3,
    );
    md += &target_row(
        "trials ending at the safety cap (share)",
        "none (no time limit)",
        &col(|t| Some(t.timeouts)),
        4,
    );
    md
}

/// The held-out numbers, the people's against the fit's replicate studies' (empty when the
/// targets have none): predictions, since no fit saw them.
fn held_out_table(
    targets: &TargetFile,
    simulated: &[Vec<crate::analysis::targets::HeldOut>],
) -> String {
    if targets.held_out.is_empty() {
        return String::new();
    }
    let mut md = format!(
        "\n## Held out: numbers the fit did not see\n\n| number | {} (mean ± standard error) | simulated: mean over the replicate studies | each replicate |\n| --- | --- | --- | --- |\n",
        targets.column
    );
    for h in &targets.held_out {
        let each: Vec<f64> = simulated
            .iter()
            .filter_map(|rep| rep.iter().find(|s| s.name == h.name).map(|s| s.value))
            .collect();
        let sim = if each.is_empty() {
            "cannot be computed: no such trials in the simulated studies".to_string()
        } else {
            format!("{:.3}", crate::analysis::stats::mean(&each))
        };
        let list: Vec<String> = each.iter().map(|v| format!("{v:.3}")).collect();
        let _ = writeln!(
            md,
            "| {} | {:.3} ± {:.3} | {sim} | {} |",
            h.name,
            h.value,
            h.standard_error,
            list.join(", ")
        );
    }
    md
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

/// The best candidate and the convergence of a finished calibration.
pub(crate) fn fit(generations: &[Vec<Evaluation>], fitted: Evaluation) -> Result<Fit> {
    let all: Vec<&Evaluation> = generations.iter().flatten().collect();
    let best = (*all
        .iter()
        .min_by(|a, b| a.distance.total_cmp(&b.distance))
        .ok_or_else(|| Error::stopped("the calibration flew no candidate"))?)
    .clone();
    let mut so_far = f64::INFINITY;
    let convergence: Vec<(f64, f64)> = generations
        .iter()
        .map(|g| {
            let ds: Vec<f64> = g.iter().map(|e| e.distance).collect();
            so_far = ds.iter().copied().fold(so_far, f64::min);
            (so_far, median(ds))
        })
        .collect();
    Ok(Fit {
        fitted,
        best,
        evaluations: all.len() + 1,
        convergence,
    })
}

/// The summary's file written last: there, the summary is whole.
pub(crate) const SUMMARY_LAST: &str = "calibration.md";

/// Writes the summary files of a finished calibration into `out` (the run folder publishes
/// them: `RunFolder::publish`).
pub(crate) fn write(
    spec: &CalibrateSpec,
    out: &Path,
    base: &OperatorPopulation,
    fit: &Fit,
) -> Result<()> {
    let (best, fitted) = (&fit.best, &fit.fitted);
    let mut scene = spec.setup.scene().clone();
    scene.population = PopulationConfig::Operators(fitted.population);
    write_new_file(
        &out.join("fitted-scene.ron"),
        &format!(
            "// The scene with the population `mbsc calibrate` fitted (seed {}, {} generations of {} candidates, {} replicate studies of {} participants each).\n{}\n",
            spec.seed,
            spec.generations,
            spec.candidates,
            spec.replicates,
            spec.participants,
            scene.to_ron_string()
        ),
    )?;
    let mut md = String::from("# Calibration of the simulated participants\n\n");
    // What the scene changes of the authors' MDA rule or Online learner (nothing by default).
    for n in spec.setup.scene().notices() {
        let _ = writeln!(md, "**Note: {n}.**\n");
    }
    let _ = writeln!(
        md,
        "CMA-ES (the `cmaes` crate), seed {}: {} generations of {} candidates ({} flown), each candidate flown on the same {} replicate studies of {} participants (nonlinear variant; common random numbers, on calibration seeds apart from the shipped study and power seeds). Objective: the squared differences from the paper's three numbers in units of 0.05 (success), 20 ticks (Online length) and 0.05 (eta squared). No other number enters it: every other finding is a held-out prediction.\n",
        spec.seed,
        spec.generations,
        spec.candidates,
        fit.evaluations,
        spec.replicates,
        spec.participants
    );
    md += "## The fitted parameters\n\n| parameter | start | fitted | search range |\n| --- | --- | --- | --- |\n";
    for k in &KNOBS {
        let _ = writeln!(
            md,
            "| population.{} | {:.4} | {:.4} | [{}, {}]{} |",
            k.name,
            (k.get)(base),
            (k.get)(&fitted.population),
            k.lo,
            k.hi,
            if k.log { ", log scale" } else { "" }
        );
    }
    let _ = writeln!(
        md,
        "\nThe fit is CMA-ES's mean after the last generation, flown on the same replicate studies: distance {:.3}. (The best single candidate, generation {} candidate {}, flew {:.3}; being the luckiest of {} noisy flights, it is not the fit.)\n\n## The targets against the fit\n",
        fitted.distance,
        best.generation,
        best.candidate,
        best.distance,
        fit.evaluations - 1
    );
    md += &targets_table(&fitted.replicates, &spec.targets);
    md += &held_out_table(&spec.targets, &fitted.held_out);
    md += "\n## Convergence\n\n![convergence](convergence.png)\n\n| generation | best so far | generation's median |\n| --- | --- | --- |\n";
    for (g, (b, m)) in fit.convergence.iter().enumerate() {
        let _ = writeln!(md, "| {g} | {b:.3} | {m:.3} |");
    }
    #[derive(Serialize)]
    struct Json<'a> {
        fit: &'a Fit,
        fitted_means: [Option<f64>; 3],
        knobs: Vec<&'static str>,
    }
    write_new_file(
        &out.join("calibration.json"),
        &serde_json::to_string_pretty(&Json {
            fit,
            fitted_means: means(&fit.fitted.replicates),
            knobs: KNOBS.iter().map(|k| k.name).collect(),
        })
        .map_err(Error::stopped)?,
    )?;
    let series = vec![
        (
            "best so far".to_string(),
            fit.convergence
                .iter()
                .enumerate()
                .map(|(g, c)| (g as f64, c.0))
                .collect(),
        ),
        (
            "generation's median".to_string(),
            fit.convergence
                .iter()
                .enumerate()
                .map(|(g, c)| (g as f64, c.1))
                .collect(),
        ),
    ];
    plots::line_chart(
        &out.join("convergence.png"),
        "Calibration: distance from the paper's three numbers",
        "generation",
        "distance",
        &series,
    )?;
    if let Some(p) = &spec.pilots {
        md += &pilots_section(spec, out, p)?;
    }
    // Last, so that its presence means the summary is whole.
    write_new_file(&out.join("calibration.md"), &md)
}

/// With `--pilots`: `population.ron`, each pilot's traits, the population from them, and the
/// fit beside the pilots.
fn pilots_section(spec: &CalibrateSpec, out: &Path, p: &super::FittedPilots) -> Result<String> {
    let file = &p.population;
    write_new_file(&out.join(POPULATION_FILE), &file.to_ron()?)?;
    let mut md = String::from("\n## Each pilot's traits, from their User Only trials\n\n");
    let _ = writeln!(
        md,
        "{}. Each value with its 90% interval; agreement is the share of the pilot's recorded decisions (both sticks) the fitted operator makes alike. Held at the starting population's values: {}.\n",
        file.method,
        if file.held.is_empty() {
            "none but the remnant".to_string()
        } else {
            format!("{} and the remnant", file.held.join(", "))
        }
    );
    let shown: Vec<&str> = TRAITS
        .iter()
        .copied()
        .filter(|t| is_fitted(t, &file.held))
        .collect();
    md += "| pilot | User Only trials | agreement |";
    for t in &shown {
        let _ = write!(md, " {t} |");
    }
    md += "\n| --- | --- | --- |";
    md += &" --- |".repeat(shown.len());
    md += "\n";
    for f in &file.pilots {
        let _ = write!(md, "| {} | {} | {:.3} |", f.pilot, f.trials, f.agreement);
        for t in &shown {
            if let Some(x) = f.of(t) {
                let _ = write!(
                    md,
                    " {} [{}, {}] |",
                    short(x.value),
                    short(x.ci90.0),
                    short(x.ci90.1)
                );
            }
        }
        md += "\n";
    }
    md += "\n## The population from the pilots (`population.ron`)\n\n| trait | centre | spread across people |\n| --- | --- | --- |\n";
    for t in TRAITS {
        let spread =
            super::hierarchy::spread_of(&file.population, t).map_or("-".to_string(), short);
        let _ = writeln!(
            md,
            "| {t} | {} | {spread} |",
            short(get(&file.population.centre, t))
        );
    }
    let _ = writeln!(
        md,
        "\n`{POPULATION_FILE}` in this folder holds {} draws of the population (the bootstrap over the pilots): `mbsc power --population` flies them.\n",
        file.draws.len()
    );
    let work = out.join("beside");
    let fit = super::beside::fly(
        &spec.setup,
        file.population,
        p.people.len(),
        spec.seed,
        &work,
    )?;
    md += &super::beside::write(
        out,
        &p.people,
        &spec.targets,
        &fit,
        spec.setup.scene().engines.side_threshold,
    )?;
    Ok(md)
}

/// A trait's value to four decimals, without trailing zeros.
fn short(v: f64) -> String {
    format!("{:.4}", v)
        .trim_end_matches('0')
        .trim_end_matches('.')
        .to_string()
}
