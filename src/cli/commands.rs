//! What each command does, from its parsed arguments.
use crate::error::{Error, Result};

use super::args::*;
use super::flight_args::*;
use super::{load_scene, out_or_fresh, rule_notice, set_rule};
use crate::app::{self};
use crate::autonomy::alone::AutonomyPilot;
use crate::bookkeeping::writer::RunWriter;
use crate::condition::library::ModelLibrary;
use crate::config::Condition;
use crate::config::Named;
use crate::input::roster::{PilotChoice, ScriptedPilot};
use crate::learning::model_file::LearnedModel;
use crate::study::participant::chosen_pilot;
use crate::study::spec::{ExpertModel, StudySetup, StudySpec};
use crate::terminal::say;
use strum::VariantArray;

/// `mbsc simulate`.
pub(crate) fn simulate(a: &SimulateArgs) -> Result<()> {
    let scene = load_scene(a.scene.as_ref())?;
    if a.trials == 0 {
        return Err(Error::config("--trials must be at least 1"));
    }
    let mut spec = a.shared.spec(scene, a.seed, Some(a.trials))?;
    // The model files the run uses, with their paths.
    for c in Condition::VARIANTS {
        if let Some(origin) = spec.models.origin(*c) {
            say(&format!("models: {c} from {origin}\n"));
        }
    }
    let pilot: Box<dyn crate::input::pilot::Pilot> = if a.pilot == PilotChoice::Autonomy {
        // The condition's planner flies alone, under User Only.
        let c = spec.condition;
        if matches!(c, Condition::UserOnly | Condition::Online) {
            return Err(Error::config(format!(
                "--pilot {} flies a condition's model by itself: pick --condition individual, general or expert (got {})",
                PilotChoice::AUTONOMY,
                c.as_str()
            )));
        }
        let planner = spec.models.planner_for(c, spec.variant, &spec.scene)?;
        let source = a
            .shared
            .model
            .as_ref()
            .and_then(|m| m.file_stem())
            .map_or_else(
                || c.as_str().to_string(),
                |s| s.to_string_lossy().into_owned(),
            );
        spec.condition = Condition::UserOnly;
        Box::new(AutonomyPilot::new(planner, &source, spec.variant))
    } else {
        chosen_pilot(a.pilot, &spec.scene, a.seed)?
    };
    let out = out_or_fresh(a.out.as_ref(), "simulate")?;
    let writer = RunWriter::create(&out)?;
    let mut app = app::headless_app(&spec);
    app::set_pilot(&mut app, pilot);
    app::set_writer(&mut app, writer);
    let report = app::run_to_end(&mut app, a.max_ticks)?;
    say(&format!(
        "{}; wrote {}\n{}",
        report.summary(),
        out.display(),
        rule_notice(&spec.scene)
    ));
    Ok(())
}

/// The study setup of `study`, `compare`, `power` and `calibrate` from their shared
/// choices: the scene (with `--rule`), the variants, the Expert model and the threads.
pub(super) fn study_setup(c: &StudyChoices, default_variants: StudyVariants) -> Result<StudySetup> {
    use std::io::IsTerminal;
    let mut scene = load_scene(c.scene.as_ref())?;
    set_rule(&mut scene, c.rule);
    if let Some(p) = &c.protocol {
        scene.protocol = p.clone();
        scene.validate()?;
    }
    let expert = match c.expert_model.as_ref() {
        Some(path) => {
            let (model, source) = LearnedModel::load_with_source(path)?;
            model.check_tick(scene.physics.dt, &path.display().to_string())?;
            ExpertModel {
                model,
                origin: path.display().to_string(),
                source,
            }
        }
        None => {
            let s = ModelLibrary::shipped_model(Condition::Expert, &scene)
                .ok_or_else(|| Error::config("the expert condition ships no model"))??;
            ExpertModel {
                model: s.model,
                origin: s.shown,
                source: s.source,
            }
        }
    };
    let threads = c.threads.map_or_else(
        || std::thread::available_parallelism().map_or(1, |n| n.get()),
        usize::from,
    );
    let mut setup = StudySetup::new(
        scene,
        c.variant.unwrap_or(default_variants).variants(),
        expert,
        threads,
        std::io::stderr().is_terminal(),
    )?;
    setup.batch = c
        .batching
        .batch
        .map_or(crate::study::batch::DEFAULT_BATCH, usize::from);
    setup.packing = c.batching.packing;
    say(&format!(
        "models: expert from {} (blake3 {})\n",
        setup.expert.origin, setup.expert.source.blake3
    ));
    Ok(setup)
}

/// `mbsc compare`.
pub(crate) fn compare(a: &CompareArgs) -> Result<()> {
    use crate::compare::{self, CompareSpec, PEERS};
    if a.participants < 2 {
        return Err(Error::config(format!(
            "--participants must be at least 2 (got {}): each General model is fitted on the other participants' data (SPEC 8)",
            a.participants
        )));
    }
    if a.condition == Condition::UserOnly {
        return Err(Error::config(
            "--condition user-only has no autonomy to share the control with: choose individual, general, expert or online",
        ));
    }
    if a.choices.rule.is_some() {
        return Err(Error::config(
            "mbsc compare takes --rules (a list), not --rule",
        ));
    }
    let rules = if a.rules.is_empty() {
        crate::compare::summary::all_rules()
    } else {
        let mut seen = Vec::new();
        for r in &a.rules {
            if seen.contains(r) {
                return Err(Error::config(format!("--rules names {} twice", r.as_str())));
            }
            seen.push(*r);
        }
        seen
    };
    let peers: Vec<ScriptedPilot> = match a.peers.as_slice() {
        [] => PEERS.to_vec(),
        [PeerChoice::None] => Vec::new(),
        given => given
            .iter()
            .map(|p| match p {
                PeerChoice::Pilot(p) => Ok(*p),
                PeerChoice::None => Err(Error::config(
                    "--peers none stands alone: no other pilot beside it",
                )),
            })
            .collect::<Result<_, _>>()?,
    };
    let setup = study_setup(&a.choices, StudyVariants::Nonlinear)?;
    if setup.variants.len() != 1 {
        return Err(Error::config(
            "mbsc compare flies one variant: --variant nonlinear or linear",
        ));
    }
    let target = a.target.target("compare")?;
    let out = target.out.clone();
    let spec = CompareSpec {
        study: StudySpec::new(setup, a.participants, a.choices.seed, target),
        rules,
        condition: a.condition,
        trials: a.trials,
        peers,
    };
    let t0 = std::time::Instant::now();
    let ran = compare::run(&spec)?;
    say(&format!(
        "flew {} pilot(s) x {} rule(s) in {:.1} s\n",
        ran.len(),
        spec.rules.len(),
        t0.elapsed().as_secs_f64()
    ));
    let missing: Vec<String> = compare::units(&spec)
        .iter()
        .filter(|u| !compare::unit_done(&spec, u))
        .map(compare::Unit::folder)
        .collect();
    if !missing.is_empty() {
        say(&format!(
            "the report waits for {} pilot(s) of other shards ({}); when they are done, run this command again with --resume\n",
            missing.len(),
            missing.join(", ")
        ));
        return Ok(());
    }
    let command = compare_command(a, &spec);
    let c = crate::compare::summary::analyse(&spec)?;
    crate::compare::summary::write(&c, &out, &command)?;
    say(&format!("wrote {}", out.join("compare.md").display()));
    say("\n");
    Ok(())
}

/// The command that makes a comparison, as its report names it (without shards or resume,
/// which do not change the files).
fn compare_command(a: &CompareArgs, spec: &crate::compare::CompareSpec) -> String {
    let rules: Vec<&str> = spec.rules.iter().map(|r| r.as_str()).collect();
    let mut c = format!(
        "mbsc compare --rules {} --participants {} --condition {} --trials {} --seed {}",
        rules.join(","),
        a.participants,
        a.condition.as_str(),
        a.trials,
        a.choices.seed
    );
    if spec.peers.is_empty() {
        c += " --peers none";
    } else {
        let names: Vec<&str> = spec.peers.iter().map(|p| p.as_str()).collect();
        c += &format!(" --peers {}", names.join(","));
    }
    if let Some(s) = &a.choices.scene {
        c += &format!(" --scene {}", s.display());
    }
    c
}

/// `mbsc study`.
pub(crate) fn study(a: &StudyArgs) -> Result<()> {
    if a.participants < 2 {
        return Err(Error::config(format!(
            "--participants must be at least 2 (got {}): each participant's General Koopman model is fitted on the other participants' data (SPEC 8)",
            a.participants
        )));
    }
    let setup = study_setup(&a.choices, StudyVariants::Nonlinear)?;
    let target = a.target.target("study")?;
    let (out, shard) = (target.out.clone(), target.shard);
    let spec = StudySpec::new(setup, a.participants, a.choices.seed, target);
    let novices = spec.protocol().general_novices;
    let others = (a.participants - 1).min(novices);
    if others < novices {
        say(&format!(
            "note: each General model is fitted on {others} other participant(s)' data; the protocol asks for {} (run at least {} participants)\n",
            novices,
            novices + 1
        ));
    }
    let t0 = std::time::Instant::now();
    let ran = crate::study::runner::run(&spec)?;
    say(&format!(
        "ran {} participants ({}) x {} variant(s) in {:.1} s; wrote {}\n",
        ran.len(),
        if shard.is_whole() {
            "all".into()
        } else {
            format!("shard {shard}")
        },
        spec.setup.variants.len(),
        t0.elapsed().as_secs_f64(),
        out.display()
    ));
    say(&rule_notice(spec.scene()));
    Ok(())
}

/// `mbsc play`.
#[cfg(feature = "gui")]
pub(crate) fn play(a: PlayArgs) -> Result<()> {
    crate::view::play_app::run(a.options()?)
}

/// `mbsc replay`: a recorded trial in the window.
#[cfg(feature = "gui")]
pub(crate) fn replay(a: &ReplayArgs) -> Result<()> {
    let scene = load_scene(a.scene.as_ref())?;
    let (trials, notes) = crate::session::playhead::load_run(&a.run)?;
    for n in notes {
        say(&format!("note: {n}\n"));
    }
    let first = crate::session::playhead::find_trial(&trials, a.trial)?;
    let tps = scene.timing.ticks_per_second;
    let t = &trials[first];
    let length = (t.steps.len().saturating_sub(1)) as f64 / tps;
    if a.at > length {
        return Err(Error::config(format!(
            "--at {} s is past the end of trial {} ({length:.1} s of {} ticks at {tps} ticks per second)",
            a.at,
            t.row.trial,
            t.steps.len()
        )));
    }
    crate::view::replay::run(crate::view::replay::ReplayOptions {
        scene,
        run: a.run.clone(),
        trials,
        first,
        speed: a.speed,
        at: a.at,
        window: a.window,
        screenshot: a.screenshot.clone(),
        frames: a.frames,
    })
}

#[cfg(not(feature = "gui"))]
pub(crate) fn replay(_a: &ReplayArgs) -> Result<()> {
    Err(Error::config(
        "this mbsc was built without the `gui` feature; rebuild with default features to replay",
    ))
}

#[cfg(not(feature = "gui"))]
pub(crate) fn play(_a: PlayArgs) -> Result<()> {
    Err(Error::config(
        "this mbsc was built without the `gui` feature; rebuild with default features to play",
    ))
}
