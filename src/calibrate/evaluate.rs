//! Flying a generation's candidates: every candidate's replicate studies, then their numbers
//! (and the targets' held-out ones) into one evaluation file each.

use super::{CalibrateSpec, Evaluation, distance, evaluation_file, pilots, population_at};
use crate::analysis::report::{participant_dirs, read_study};
use crate::analysis::targets::{HeldOut, Targets, targets};
use crate::config::population::{OperatorPopulation, PopulationConfig};
use crate::error::{Error, Result};
use crate::experiment::{RunFolder, RunTarget, parallel};
use crate::seed;
use crate::study::runner;
use crate::study::spec::{StudySetup, StudySpec};
use std::collections::BTreeMap;

/// Flies candidates `candidates` (each its index and point) of generation `g` on every
/// replicate seed, and writes each candidate's file once its replicates are analysed; `each`
/// is told of every file written.
///
/// Every candidate's replicate studies, candidate by candidate, fly from one queue on the
/// setup's threads, [`runner::studies_at_once`] at a time (`runner::run_together`, their
/// populations differing); each is then analysed on the threads and removed.
pub(super) fn evaluate(
    spec: &CalibrateSpec,
    folder: &RunFolder,
    base: &OperatorPopulation,
    g: usize,
    candidates: Vec<(usize, Vec<f64>)>,
    each: impl Fn(),
) -> Result<()> {
    let setups: Vec<StudySetup> = candidates
        .iter()
        .map(|(_, x)| {
            let population = PopulationConfig::Operators(population_at(base, x));
            spec.setup.with_population(population).quiet()
        })
        .collect();
    let work = |i: usize, r: u32| {
        spec.target
            .out
            .join("work")
            .join(format!("gen-{g:03}-{:02}-rep-{r:02}", candidates[i].0))
    };
    let studies: Vec<(usize, u32)> = (0..candidates.len())
        .flat_map(|i| (0..spec.replicates).map(move |r| (i, r)))
        .collect();
    let mut replicates: Vec<BTreeMap<u32, (Targets, Vec<HeldOut>)>> =
        candidates.iter().map(|_| BTreeMap::new()).collect();
    let at_once = runner::studies_at_once(&spec.setup, spec.participants);
    for group in studies.chunks(at_once) {
        let mut flying = Vec::new();
        for &(i, r) in group {
            let w = work(i, r);
            if w.exists() {
                std::fs::remove_dir_all(&w).map_err(Error::io("clear", &w))?;
            }
            flying.push(StudySpec::new(
                setups[i].clone(),
                spec.participants,
                seed::calibration_seed(spec.seed, r),
                RunTarget::whole(&w),
            ));
        }
        runner::run_together(&flying)?;
        type Analysed = (usize, u32, Targets, Vec<HeldOut>);
        let analysed: std::sync::Mutex<Vec<Analysed>> = Default::default();
        let side_threshold = spec.setup.scene().engines.side_threshold;
        parallel(group.to_vec(), spec.setup.threads, |(i, r)| {
            let w = work(i, r);
            let people = read_study(&participant_dirs(&w)?)?;
            let t = targets(&people, crate::config::Variant::Nonlinear);
            let h = if spec.targets.held_out.is_empty() {
                Vec::new()
            } else {
                pilots::held_out(&people, side_threshold)
            };
            std::fs::remove_dir_all(&w).map_err(Error::io("remove", w))?;
            analysed.lock().expect("analysed").push((i, r, t, h));
            Ok(())
        })?;
        for (i, r, t, h) in analysed.into_inner().expect("analysed") {
            replicates[i].insert(r, (t, h));
        }
        // The candidates whose last replicate this group flew.
        let whole = group
            .iter()
            .filter(|&&(_, r)| r + 1 == spec.replicates)
            .map(|&(i, _)| i);
        for i in whole {
            let (k, x) = candidates[i].clone();
            let population = population_at(base, &x);
            let (replicates, held_out): (Vec<Targets>, Vec<Vec<HeldOut>>) =
                std::mem::take(&mut replicates[i]).into_values().unzip();
            let held_out = if held_out.iter().all(Vec::is_empty) {
                Vec::new()
            } else {
                held_out
            };
            let ev = Evaluation {
                generation: g,
                candidate: k,
                distance: distance(&x, &replicates, &spec.targets),
                x,
                population,
                replicates,
                held_out,
            };
            folder.write_result(
                &evaluation_file(&spec.target.out, g, k),
                &serde_json::to_string_pretty(&ev).map_err(Error::stopped)?,
            )?;
            each();
        }
    }
    Ok(())
}
