//! `mbsc power` and `mbsc calibrate` (with `--pilots` and `--recover`): how many participants,
//! and the simulated participants they are counted with.
use crate::error::{Error, Result};

use super::args::*;
use super::commands::study_setup;
use super::{load_scene, rule_notice};
use crate::calibrate::hierarchy::{PilotFitting, PopulationFile};
use crate::calibrate::traits::{HELD_BY_DEFAULT, TRAITS};
use crate::experiment::Wait;
use crate::terminal::say;

/// `mbsc power`.
pub(crate) fn power(a: &PowerArgs) -> Result<()> {
    let mut sizes = a.participants.clone();
    sizes.sort_unstable();
    sizes.dedup();
    if let Some(&s) = sizes.iter().find(|&&s| s < 2) {
        return Err(Error::config(format!(
            "--participants: every size must be at least 2 (got {s}): each participant's General model is fitted on other participants' data"
        )));
    }
    let setup = study_setup(&a.choices, StudyVariants::Both)?;
    let target = a.target.target("power")?;
    let out = target.out.clone();
    let population = a
        .population
        .as_ref()
        .map(|p| PopulationFile::read(p))
        .transpose()?;
    let spec = crate::power::PowerSpec {
        setup,
        sizes,
        replicates: a.replicates,
        seed: a.choices.seed,
        target,
        population,
    };
    let t0 = std::time::Instant::now();
    let (ran, done) = crate::power::run(&spec)?;
    let secs = t0.elapsed().as_secs_f64();
    let state = if done == a.replicates {
        format!(
            "all {done} replicates done; wrote {}/power.md",
            out.display()
        )
    } else {
        format!(
            "{done} of {} replicates done; the summary is written when the last shard finishes (or run the same command with --resume)",
            a.replicates
        )
    };
    say(&format!(
        "ran {ran} replicate(s) in {secs:.1} s; {state}\n{}",
        rule_notice(spec.setup.scene())
    ));
    Ok(())
}

/// `mbsc calibrate`.
pub(crate) fn calibrate(a: &CalibrateArgs) -> Result<()> {
    if a.participants < 4 {
        return Err(Error::config(format!(
            "--participants must be at least 4 (got {}): each General model needs three other participants (SPEC 8)",
            a.participants
        )));
    }
    if !(a.sigma.is_finite() && a.sigma > 0.0 && a.sigma <= 1.0) {
        return Err(Error::config(format!(
            "--sigma must be in (0, 1] (got {})",
            a.sigma
        )));
    }
    let held = held_traits(a.hold.as_deref())?;
    if !a.recover.is_empty() {
        return recover(a, held);
    }
    let scene = load_scene(a.scene.as_ref())?;
    let pilots = match &a.pilots {
        Some(dir) => Some(crate::calibrate::pilots::pilot_targets(dir, &scene)?),
        None => None,
    };
    let setup = calibrate_setup(a, pilots.as_ref().map(|p| p.protocol.clone()))?;
    let target = a.target.target("calibrate")?;
    let out = target.out.clone();
    let fitted_pilots = fit_pilots(a, &held, pilots.as_ref(), &scene, setup.threads)?;
    // The population-level fit starts from the population of the pilots' own fits.
    let setup = match &fitted_pilots {
        Some(f) => setup.with_population(crate::config::PopulationConfig::Operators(
            f.population.population,
        )),
        None => setup,
    };
    let spec = crate::calibrate::CalibrateSpec {
        setup,
        participants: a.participants,
        replicates: a.replicates,
        generations: usize::from(a.generations),
        candidates: a.candidates,
        sigma: a.sigma,
        seed: a.seed,
        target,
        wait: a.wait.then(|| Wait::seconds(a.wait_timeout)),
        targets: match (&a.targets, pilots) {
            (Some(path), _) => crate::analysis::targets::TargetFile::load(path)?,
            (None, Some(p)) => {
                say(&format!(
                    "{} pilots: fitting {} (success), {} (Online ticks), {} (eta squared)\n",
                    p.count,
                    p.targets.success.shown,
                    p.targets.online_ticks.shown,
                    p.targets.eta_squared.shown
                ));
                p.targets
            }
            (None, None) => crate::analysis::targets::TargetFile::paper(),
        },
        pilots: fitted_pilots,
    };
    let t0 = std::time::Instant::now();
    let ended = crate::calibrate::run(&spec)?;
    let secs = t0.elapsed().as_secs_f64();
    use crate::calibrate::Ended;
    match ended {
        Ended::Done(fit) => say(&format!(
            "calibrated in {secs:.1} s: the final mean flew distance {:.3} (the best of {} candidates {:.3}); wrote {}/calibration.md and {}/fitted-scene.ron\n",
            fit.fitted.distance,
            fit.evaluations - 1,
            fit.best.distance,
            out.display(),
            out.display()
        )),
        Ended::ShardDone { generation, flown } => say(&format!(
            "flew {flown} candidate(s) of generation {generation} in {secs:.1} s; the other shards' are not all there yet: run every shard again (or with --wait) to go on\n"
        )),
    }
    Ok(())
}

/// With `--pilots`: each pilot's traits from their User Only trials, and the population from
/// them (`scene`'s traits where held).
fn fit_pilots(
    a: &CalibrateArgs,
    held: &[String],
    pilots: Option<&crate::calibrate::pilots::Pilots>,
    scene: &crate::config::SceneConfig,
    threads: usize,
) -> Result<Option<crate::calibrate::FittedPilots>> {
    Ok(match (pilots, &a.pilots) {
        (Some(p), Some(dir)) => {
            let t0 = std::time::Instant::now();
            let fitting = PilotFitting {
                resamples: a.bootstrap as usize,
                draws: a.draws as usize,
                seed: a.seed,
                held: held.to_vec(),
            };
            let file = crate::calibrate::hierarchy::fit_population(
                &p.people,
                &crate::calibrate::operator_population(scene)?,
                &fitting,
                threads,
                format!("{} pilots in {}", p.count, dir.display()),
            )?;
            say(&format!(
                "fitted each pilot's traits from their User Only trials and the population from them in {:.1} s\n",
                t0.elapsed().as_secs_f64()
            ));
            Some(crate::calibrate::FittedPilots {
                people: p.people.clone(),
                population: file,
            })
        }
        _ => None,
    })
}

/// The studies `mbsc calibrate` flies: the nonlinear variant of the scene, with `protocol`
/// (the pilots') in place of the scene's when given.
fn calibrate_setup(
    a: &CalibrateArgs,
    protocol: Option<crate::config::ProtocolConfig>,
) -> Result<crate::study::spec::StudySetup> {
    let choices = StudyChoices {
        variant: Some(StudyVariants::Nonlinear),
        seed: a.seed,
        scene: a.scene.clone(),
        expert_model: a.expert_model.clone(),
        rule: None,
        threads: a.threads,
        batching: a.batching.clone(),
        protocol,
    };
    study_setup(&choices, StudyVariants::Nonlinear)
}

/// `--hold`: the traits held at the scene population's values (`none`: none; absent: the
/// ones a recovery found unidentifiable from a lab's pilots).
fn held_traits(hold: Option<&[String]>) -> Result<Vec<String>> {
    let Some(names) = hold else {
        return Ok(HELD_BY_DEFAULT.iter().map(|s| s.to_string()).collect());
    };
    if names.len() == 1 && names[0] == "none" {
        return Ok(Vec::new());
    }
    for n in names {
        if !TRAITS.contains(&n.as_str()) {
            return Err(Error::config(format!(
                "--hold: no operator trait is called `{n}` (the traits: {}; or `none`)",
                TRAITS.join(", ")
            )));
        }
    }
    Ok(names.to_vec())
}

/// `mbsc calibrate --recover SIZES`.
fn recover(a: &CalibrateArgs, held: Vec<String>) -> Result<()> {
    let mut sizes = a.recover.clone();
    sizes.sort_unstable();
    sizes.dedup();
    let setup = calibrate_setup(a, None)?;
    let target = a.target.target("calibrate")?;
    let out = target.out.clone();
    let spec = crate::calibrate::recover::RecoverSpec {
        setup,
        sizes,
        replicates: a.replicates,
        seed: a.seed,
        fitting: PilotFitting {
            resamples: a.bootstrap as usize,
            draws: 0,
            seed: a.seed,
            held,
        },
        target,
    };
    let t0 = std::time::Instant::now();
    let (ran, done) = crate::calibrate::recover::run(&spec)?;
    let secs = t0.elapsed().as_secs_f64();
    let total = spec.sizes.len() * spec.replicates as usize;
    say(&format!(
        "flew and fitted {ran} recovery studies in {secs:.1} s; {}\n",
        if done == total {
            format!("wrote {}/recovery.md", out.display())
        } else {
            format!("{done} of {total} done: the report is written when the last shard finishes")
        }
    ));
    Ok(())
}
