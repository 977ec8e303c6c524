//! `mbsc calibrate`: fit the operator population's centre and spreads to three of the paper's
//! numbers by simulated minimum distance over whole simulated studies (Grazzini and Richiardi
//! 2015): success over the four blocks, the mean Online trial length, and the success ANOVA's
//! eta squared ([`crate::analysis::targets`]). Nothing else enters the objective; every other
//! finding stays a held-out prediction.
//!
//! The optimiser is CMA-ES (the `cmaes` crate) over the [`KNOBS`], each mapped to [0, 1]
//! (log-scaled where it spans decades). Every candidate is flown on the same replicate study
//! seeds (common random numbers), derived from `--seed` through [`calibration_seed`], a stream
//! of its own apart from those of `mbsc study --seed S` and `mbsc power --seed S`.
//!
//! CMA-ES is a deterministic function of its seed and the objective values it is told, so the
//! state is never stored: each finished candidate is a file `evaluations/gen-GGG-KK.json`
//! (written whole, then renamed into place), and every run replays the optimiser from the
//! start over those files until it meets a generation with candidates not yet flown. Those are
//! flown on `--threads` threads, or, with `--shard I/M`, only the ones with `K % M == I` (a job
//! array's task), and `--wait` makes such a task wait for the others before going on. The same
//! seed and budget give the same fit whatever the threads, shards and resumes.
//!
//! Layout of DIR: `calibrate.ron` (the parameters: shards and resumes must match),
//! `evaluations/`, `work/` (studies in flight), then `calibration.md`, `calibration.json`,
//! `fitted-scene.ron` and `convergence.png` once the budget is spent.

pub mod objective;
pub mod summary;

use super::report::{participant_dirs, read_study};
use super::targets::{Targets, targets};
use crate::bookkeeping::log::{claim_parameters, write_new_file};
use crate::config::population::{OperatorPopulation, PopulationConfig};
use crate::seed;
use crate::study::runner::{self, StudySpec};
pub use objective::{KNOBS, Knob, SCALES, distance, means, population_at};
use serde::{Deserialize, Serialize};
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Everything a calibration needs. `study` holds the scene (whose population must be
/// `Operators`: its values are the starting point), protocol, threads and the expert model.
#[derive(Debug, Clone)]
pub struct CalibrateSpec {
    pub study: StudySpec,
    pub participants: usize,
    pub replicates: u32,
    pub generations: usize,
    pub candidates: usize,
    /// CMA-ES's first step, in unit coordinates.
    pub sigma: f64,
    pub seed: u64,
    pub out: PathBuf,
    pub shard: (usize, usize),
    pub resume: bool,
    pub wait: bool,
    pub progress: bool,
}

/// `evaluations/gen-GGG-KK.json`: one candidate flown.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Evaluation {
    pub generation: usize,
    pub candidate: usize,
    /// The point in unit coordinates.
    pub x: Vec<f64>,
    pub population: OperatorPopulation,
    /// One per replicate study, in replicate order.
    pub replicates: Vec<Targets>,
    pub distance: f64,
}

/// The study seed of calibration replicate `r`: a stream apart from the seeds of `mbsc study`
/// (the seed itself) and `mbsc power` (`replicate_seed`).
pub fn calibration_seed(seed: u64, r: u32) -> u64 {
    seed::mix64(seed::mix64(seed ^ seed::CALIBRATION_STREAM) ^ seed::mix64(u64::from(r) + 1))
}

fn base_population(spec: &CalibrateSpec) -> Result<OperatorPopulation, String> {
    match spec.study.scene.population {
        PopulationConfig::Operators(p) => Ok(p),
        PopulationConfig::NoisyExperts(_) => Err(
            "mbsc calibrate fits the operator population: the scene's `population` must be `Operators(...)`"
                .into(),
        ),
    }
}

fn evaluation_file(out: &Path, g: usize, k: usize) -> PathBuf {
    out.join("evaluations")
        .join(format!("gen-{g:03}-{k:02}.json"))
}

/// Every finished evaluation in `out`, by (generation, candidate).
fn read_evaluations(out: &Path) -> Result<BTreeMap<(usize, usize), Evaluation>, String> {
    let dir = out.join("evaluations");
    let mut all = BTreeMap::new();
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return Ok(all);
    };
    for e in entries.filter_map(Result::ok) {
        let path = e.path();
        if path.extension().and_then(|x| x.to_str()) != Some("json") {
            continue;
        }
        let text =
            std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let ev: Evaluation =
            serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        all.insert((ev.generation, ev.candidate), ev);
    }
    Ok(all)
}

/// Where the optimiser stands after replaying every evaluation on file.
pub struct Replay {
    /// Generations whose candidates are all flown, each with its candidates in order.
    pub generations: Vec<Vec<Evaluation>>,
    /// The first generation with candidates not yet flown: its index and every candidate's
    /// point (flown or not).
    pub pending: Option<(usize, Vec<Vec<f64>>)>,
    /// Once every generation is flown: CMA-ES's mean after the last one, the fit. The mean
    /// averages over the best half of each generation, so the noise of one lucky flight (the
    /// winner's curse of taking the best single candidate) does not choose it.
    pub mean: Option<Vec<f64>>,
}

/// The same point, to within rounding (the files hold the points in decimal).
fn same_point(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(p, q)| (p - q).abs() <= 1e-12)
}

/// Replays CMA-ES over the evaluations on file.
fn replay(
    spec: &CalibrateSpec,
    start: &[f64],
    done: &BTreeMap<(usize, usize), Evaluation>,
) -> Result<Replay, String> {
    let calls = RefCell::new(0usize);
    let missing: RefCell<Vec<(usize, Vec<f64>)>> = RefCell::new(Vec::new());
    let clash: RefCell<Option<String>> = RefCell::new(None);
    let lambda = spec.candidates;
    let objective = |x: &cmaes::DVector<f64>| -> f64 {
        let n = *calls.borrow();
        *calls.borrow_mut() += 1;
        let (g, k) = (n / lambda, n % lambda);
        let x: Vec<f64> = x.iter().copied().collect();
        match done.get(&(g, k)) {
            Some(ev) if same_point(&ev.x, &x) => ev.distance,
            Some(_) => {
                clash.borrow_mut().get_or_insert(format!(
                    "{} holds another point than this calibration's: it came from other parameters",
                    evaluation_file(&spec.out, g, k).display()
                ));
                0.0
            }
            None => {
                missing.borrow_mut().push((k, x));
                0.0
            }
        }
    };
    let mut cma = cmaes::CMAESOptions::new(start.to_vec(), spec.sigma)
        .population_size(lambda)
        .seed(spec.seed)
        .max_generations(spec.generations)
        .parallel_update(false)
        .build(objective)
        .map_err(|e| format!("CMA-ES options: {e:?}"))?;
    let mut generations = Vec::new();
    for g in 0..spec.generations {
        let before = *calls.borrow();
        let ended = cma.next();
        if let Some(e) = clash.borrow_mut().take() {
            return Err(e);
        }
        let points = *calls.borrow() - before;
        if !missing.borrow().is_empty() {
            // Every point of the generation, the flown ones from their files.
            let mut xs: Vec<Vec<f64>> = (0..points)
                .map(|k| done.get(&(g, k)).map(|e| e.x.clone()).unwrap_or_default())
                .collect();
            for (k, x) in missing.borrow_mut().drain(..) {
                xs[k] = x;
            }
            return Ok(Replay {
                generations,
                pending: Some((g, xs)),
                mean: None,
            });
        }
        generations.push((0..points).map(|k| done[&(g, k)].clone()).collect());
        if ended.is_some() {
            break;
        }
    }
    Ok(Replay {
        generations,
        pending: None,
        mean: Some(cma.mean().iter().copied().collect()),
    })
}

/// Flies candidate `x` of generation `g` on every replicate seed; writes its file.
fn evaluate(
    spec: &CalibrateSpec,
    base: &OperatorPopulation,
    g: usize,
    k: usize,
    x: Vec<f64>,
) -> Result<(), String> {
    let population = population_at(base, &x);
    let mut scene = spec.study.scene.clone();
    scene.population = PopulationConfig::Operators(population);
    let mut replicates = Vec::new();
    for r in 0..spec.replicates {
        let work = spec
            .out
            .join("work")
            .join(format!("gen-{g:03}-{k:02}-rep-{r:02}"));
        if work.exists() {
            std::fs::remove_dir_all(&work)
                .map_err(|e| format!("cannot clear {}: {e}", work.display()))?;
        }
        let study = StudySpec {
            scene: scene.clone(),
            population: scene.population,
            participants: spec.participants,
            seed: calibration_seed(spec.seed, r),
            out: work.clone(),
            shard: (0, 1),
            threads: 1,
            progress: false,
            resume: false,
            ..spec.study.clone()
        };
        runner::run(&study)?;
        let people = read_study(&participant_dirs(&work)?)?;
        replicates.push(targets(&people, crate::config::Variant::Nonlinear));
        std::fs::remove_dir_all(&work)
            .map_err(|e| format!("cannot remove {}: {e}", work.display()))?;
    }
    let ev = Evaluation {
        generation: g,
        candidate: k,
        distance: distance(&x, &replicates),
        x,
        population,
        replicates,
    };
    let path = evaluation_file(&spec.out, g, k);
    let part = path.with_extension("json.part");
    let _ = std::fs::remove_file(&part);
    write_new_file(
        &part,
        &serde_json::to_string_pretty(&ev).map_err(|e| e.to_string())?,
    )?;
    std::fs::rename(&part, &path).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// `DIR/calibrate.ron`: the run's parameters; a shard or a resume with other ones is refused.
fn claim_folder(spec: &CalibrateSpec) -> Result<(), String> {
    #[derive(Serialize)]
    struct CalibrateFile<'a> {
        participants: usize,
        replicates: u32,
        generations: usize,
        candidates: usize,
        sigma: f64,
        seed: u64,
        knobs: Vec<&'static str>,
        expert_model: &'a crate::learning::model_file::ModelSource,
        scene_blake3: String,
        scene: &'a crate::config::SceneConfig,
    }
    spec.study
        .expert_source
        .check_recorded(&spec.out.join("calibrate.ron"), &spec.study.expert_origin)?;
    claim_parameters(
        &spec.out.join("calibrate.ron"),
        &CalibrateFile {
            participants: spec.participants,
            replicates: spec.replicates,
            generations: spec.generations,
            candidates: spec.candidates,
            sigma: spec.sigma,
            seed: spec.seed,
            knobs: KNOBS.iter().map(|k| k.name).collect(),
            expert_model: &spec.study.expert_source,
            scene_blake3: spec.study.scene.content_hash(),
            scene: &spec.study.scene,
        },
        "a calibration with other parameters (size, replicates, budget, seed, model or scene)",
    )
}

/// How a call of [`run`] ended.
pub enum Ended {
    /// The budget is spent; the summary is written.
    Done(Box<summary::Fit>),
    /// This shard's part of generation `g` is flown; others' are missing.
    ShardDone { generation: usize, flown: usize },
}

/// Runs the calibration (or this shard's part of it) as far as it can go.
pub fn run(spec: &CalibrateSpec) -> Result<Ended, String> {
    if spec.candidates < 4 {
        return Err(format!(
            "--candidates must be at least 4 (got {}): CMA-ES needs a few points a generation",
            spec.candidates
        ));
    }
    let base = base_population(spec)?;
    let start: Vec<f64> = KNOBS
        .iter()
        .map(|k| k.to_unit((k.get)(&base)).clamp(0.0, 1.0))
        .collect();
    crate::study::own_folder::CALIBRATE_RUN.refuse_foreign(&spec.out)?;
    std::fs::create_dir_all(spec.out.join("evaluations"))
        .map_err(|e| format!("cannot create {}: {e}", spec.out.display()))?;
    claim_folder(spec)?;
    let mut done = read_evaluations(&spec.out)?;
    if !done.is_empty() && !spec.resume && spec.shard.1 == 1 {
        return Err(format!(
            "{} already holds evaluations; recorded results are never overwritten (finish a stopped calibration with --resume, or choose a new --out)",
            spec.out.display()
        ));
    }
    // Every generation's candidates, then the final mean.
    let total = (spec.generations * spec.candidates) as u64 + 1;
    let bar = crate::terminal::progress_bar(
        spec.progress,
        total,
        "{bar:40} {pos}/{len} candidates, {elapsed} so far, about {eta} left",
    );
    bar.set_position(done.len() as u64);
    loop {
        let state = replay(spec, &start, &done)?;
        let Some((g, xs)) = state.pending else {
            // The fit: CMA-ES's final mean, flown as "generation" G's one candidate, by shard 0.
            let last = spec.generations;
            if !done.contains_key(&(last, 0)) {
                let mean = state.mean.clone().unwrap_or_default();
                if spec.shard.0 == 0 {
                    evaluate(spec, &base, last, 0, mean)?;
                    bar.inc(1);
                } else if spec.wait {
                    std::thread::sleep(std::time::Duration::from_secs(2));
                } else {
                    bar.finish_and_clear();
                    return Ok(Ended::ShardDone {
                        generation: last,
                        flown: 0,
                    });
                }
                done = read_evaluations(&spec.out)?;
                continue;
            }
            let fitted = done[&(last, 0)].clone();
            if !same_point(&fitted.x, &state.mean.clone().unwrap_or_default()) {
                return Err(format!(
                    "{} holds another point than this calibration's final mean: it came from other parameters",
                    evaluation_file(&spec.out, last, 0).display()
                ));
            }
            bar.finish_and_clear();
            let _ = std::fs::remove_dir(spec.out.join("work"));
            // Shard 0 (or a run without shards) writes the summary; the others only report.
            let fit = summary::fit(&state.generations, fitted)?;
            if spec.shard.0 == 0 {
                summary::write(spec, &base, &fit)?;
            }
            return Ok(Ended::Done(Box::new(fit)));
        };
        let (si, sm) = spec.shard;
        let mine: Vec<(usize, Vec<f64>)> = xs
            .into_iter()
            .enumerate()
            .filter(|(k, _)| k % sm == si && !done.contains_key(&(g, *k)))
            .collect();
        let flown = mine.len();
        let bar_ref = &bar;
        runner::parallel(mine, spec.study.threads, |(k, x)| {
            evaluate(spec, &base, g, k, x)?;
            bar_ref.inc(1);
            Ok(())
        })?;
        done = read_evaluations(&spec.out)?;
        let complete = (0..spec.candidates).all(|k| done.contains_key(&(g, k)));
        if !complete {
            if !spec.wait {
                bar.finish_and_clear();
                return Ok(Ended::ShardDone {
                    generation: g,
                    flown,
                });
            }
            // Another shard is flying the rest of this generation.
            while !(0..spec.candidates).all(|k| done.contains_key(&(g, k))) {
                std::thread::sleep(std::time::Duration::from_secs(2));
                done = read_evaluations(&spec.out)?;
            }
        }
        bar.set_position(done.len() as u64);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn calibration_seeds_are_their_own() {
        assert_ne!(calibration_seed(1, 0), calibration_seed(1, 1));
        assert_ne!(
            calibration_seed(1, 0),
            crate::analysis::power::replicate_seed(1, 0)
        );
        assert_ne!(calibration_seed(1, 0), 1);
    }
}
