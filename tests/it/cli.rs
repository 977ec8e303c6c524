//! The command line refuses bad input with a message and a non-zero exit, and never
//! overwrites a run.

use crate::common::{mbsc, simulate_ok};

#[test]
fn scene_with_a_wrong_field_is_refused_naming_it() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("bad.ron");
    std::fs::write(&scene, "(engines: (main_powr: 13.0))").unwrap();
    let out = tmp.path().join("run");
    let (code, _, err) = mbsc(&[
        "simulate",
        "--pilot",
        "expert",
        "--trials",
        "1",
        "--out",
        out.to_str().unwrap(),
        "--scene",
        scene.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("main_powr"), "{err}");
    assert!(!out.exists(), "nothing written for a refused scene");
}

#[test]
fn scene_with_a_value_out_of_range_is_refused_naming_it() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("bad.ron");
    std::fs::write(&scene, "(success: (max_distance: -1.0))").unwrap();
    let (code, _, err) = mbsc(&[
        "simulate",
        "--pilot",
        "expert",
        "--out",
        tmp.path().join("r").to_str().unwrap(),
        "--scene",
        scene.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("success.max_distance"), "{err}");
}

#[test]
fn shipped_scenes_load() {
    for f in [
        "scenes/study.ron",
        "scenes/realtime.ron",
        "scenes/authors-code.ron",
        "scenes/inner-product.ron",
        "scenes/noisy-population.ron",
        "scenes/calibration-start.ron",
        "scenes/online-applied.ron",
        "scenes/authors-online-node.ron",
    ] {
        let cfg = mbsc::config::SceneConfig::load(std::path::Path::new(f)).unwrap();
        let ticks = if f.contains("realtime") { 50.0 } else { 10.0 };
        assert_eq!(cfg.timing.ticks_per_second, ticks);
        assert_eq!(
            cfg.engines,
            mbsc::config::EngineConfig::default(),
            "{f} holds the study's engines"
        );
    }
    // study.ron spells out every default.
    let study = mbsc::config::SceneConfig::load(std::path::Path::new("scenes/study.ron")).unwrap();
    assert_eq!(study, mbsc::config::SceneConfig::default());
    // authors-code.ron is the study's scene with the code's choices of SPEC sections 1, 3, 5 (the
    // per-axis MDA rule of section 7 is already the default).
    let code =
        mbsc::config::SceneConfig::load(std::path::Path::new("scenes/authors-code.ron")).unwrap();
    let mut expected = mbsc::config::SceneConfig::default();
    expected.start.noise = mbsc::config::StartNoise::Uniform(0.2);
    expected.success.max_vx = 1.5;
    expected.learning.online_start = mbsc::config::OnlineStart::Constant(0.1);
    assert_eq!(code, expected);
    // authors-online-node.ron is the study's scene with every online-node difference set to
    // the authors' (docs/fidelity.md), and its outputs say so.
    let node =
        mbsc::config::SceneConfig::load(std::path::Path::new("scenes/authors-online-node.ron"))
            .unwrap();
    let mut expected = mbsc::config::SceneConfig::default();
    expected.learning.online_start = mbsc::config::OnlineStart::Constant(0.1);
    expected.online = mbsc::config::OnlineConfig {
        gate: mbsc::config::online::GateTick::Next,
        reset_skips_next: true,
        pinv_tolerance: mbsc::config::online::PinvTolerance::Armadillo,
        planner_weights: Some(mbsc::config::online::OnlineWeights::authors_online_node()),
        ..Default::default()
    };
    assert_eq!(node, expected);
    let said = node.notices().join("; ");
    assert!(
        said.contains("online.gate: Next")
            && said.contains("online.planner_weights (the authors' online node's)"),
        "{said}"
    );
    // inner-product.ron changes only the MDA rule, to the paper's printed one.
    let ip =
        mbsc::config::SceneConfig::load(std::path::Path::new("scenes/inner-product.ron")).unwrap();
    let mut expected = mbsc::config::SceneConfig::default();
    expected.allocation.rule = mbsc::config::AllocationRule::InnerProduct;
    assert_eq!(ip, expected);
    // online-applied.ron changes only the Online learner's input, and says so.
    let oa =
        mbsc::config::SceneConfig::load(std::path::Path::new("scenes/online-applied.ron")).unwrap();
    let mut expected = mbsc::config::SceneConfig::default();
    expected.online.sample_input = mbsc::config::online::SampleInput::Applied;
    assert_eq!(oa, expected);
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("r");
    let (code, out, err) = mbsc(&[
        "simulate",
        "--pilot",
        "noisy",
        "--condition",
        "online",
        "--trials",
        "1",
        "--scene",
        "scenes/online-applied.ron",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("online.sample_input: Applied"), "{out}");
}

#[test]
fn existing_output_folder_is_never_overwritten() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let (code, stdout, _) = mbsc(&[
        "simulate",
        "--pilot",
        "expert",
        "--trials",
        "2",
        "--seed",
        "4",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0);
    assert!(stdout.contains("2 trials"), "{stdout}");
    let before = std::fs::read(out.join("steps.csv")).unwrap();
    let (code, _, err) = mbsc(&[
        "simulate",
        "--pilot",
        "idle",
        "--trials",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("already exists"), "{err}");
    assert_eq!(std::fs::read(out.join("steps.csv")).unwrap(), before);
}

#[test]
fn unknown_pilot_is_refused() {
    let (code, _, err) = mbsc(&["simulate", "--pilot", "ace", "--out", "/nonexistent/x"]);
    assert_ne!(code, 0);
    assert!(err.contains("expert"), "{err}");
}

#[test]
fn fit_then_predict_prints_the_h_step_error() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    simulate_ok(&run, &["--pilot", "human", "--trials", "3", "--seed", "4"]);
    let model = tmp.path().join("m.ron");
    let steps = run.join("steps.csv");
    let (code, out, err) = mbsc(&[
        "fit",
        "--data",
        steps.to_str().unwrap(),
        "--basis",
        "nonlinear",
        "--out",
        model.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("fitted a nonlinear model"), "{out}");
    let m = mbsc::learning::model_file::LearnedModel::load(&model).unwrap();
    assert_eq!(m.model.k.nrows(), 25);
    assert!(
        m.handover.is_some(),
        "a nonlinear model carries its linear hand-over model"
    );
    // Never overwritten.
    let before = std::fs::read_to_string(&model).unwrap();
    let (code, _, err) = mbsc(&[
        "fit",
        "--data",
        steps.to_str().unwrap(),
        "--out",
        model.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("never overwritten"), "{err}");
    assert_eq!(std::fs::read_to_string(&model).unwrap(), before);
    let (code, out, err) = mbsc(&[
        "predict",
        "--model",
        model.to_str().unwrap(),
        "--data",
        "assets/data/box2d_novice_demo.csv",
        "--horizon",
        "4",
    ]);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(
        lines[0],
        "h,mean_error_m,var_error_m2,mean_velocity_error_m_s"
    );
    assert_eq!(lines.len(), 5);
    let errs: Vec<f64> = lines[1..]
        .iter()
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    assert!(
        errs[0] < 5e-3 && errs.windows(2).all(|w| w[1] > w[0]),
        "{errs:?}"
    );
    // A horizon no trial reaches, and data too short to predict, are refused, never NaN.
    let predict = |data: &std::path::Path, h: &str| {
        mbsc(&[
            "predict",
            "--model",
            model.to_str().unwrap(),
            "--data",
            data.to_str().unwrap(),
            "--horizon",
            h,
        ])
    };
    let (code, out, err) = predict(&steps, "100000");
    assert_eq!(code, 2, "{out}");
    assert!(
        err.contains("longer than any trial reaches") && !out.contains("NaN"),
        "{err}"
    );
    let one = tmp.path().join("one.csv");
    let text = std::fs::read_to_string(&steps).unwrap();
    std::fs::write(
        &one,
        text.lines().take(2).collect::<Vec<_>>().join("\n") + "\n",
    )
    .unwrap();
    let (code, out, err) = predict(&one, "1");
    assert_eq!(code, 2, "{out}");
    assert!(err.contains("too short to predict"), "{err}");
}

#[test]
fn bad_models_and_missing_models_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let bad = tmp.path().join("bad.ron");
    std::fs::write(&bad, "(format_version: 1, basis: nonlinear)").unwrap();
    let out = tmp.path().join("r");
    let (code, _, err) = mbsc(&[
        "simulate",
        "--pilot",
        "expert",
        "--condition",
        "expert",
        "--model",
        bad.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("bad.ron") && err.contains("not a model file"),
        "{err}"
    );
    assert!(!out.exists());
    let (code, _, err) = mbsc(&[
        "simulate",
        "--pilot",
        "expert",
        "--condition",
        "individual",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("individual condition needs --model"), "{err}");
    let (code, _, err) = mbsc(&[
        "predict",
        "--model",
        bad.to_str().unwrap(),
        "--data",
        "assets/data/box2d_novice_demo.csv",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("not a model file"), "{err}");
    let (code, _, err) = mbsc(&[
        "fit",
        "--data",
        bad.to_str().unwrap(),
        "--out",
        tmp.path().join("m.ron").to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("header"), "{err}");
}

#[test]
fn simulate_runs_each_condition_with_the_shipped_models() {
    let tmp = tempfile::tempdir().unwrap();
    for (c, v) in [
        ("expert", "nonlinear"),
        ("general", "linear"),
        ("online", "nonlinear"),
        ("online", "linear"),
    ] {
        let out = tmp.path().join(format!("{c}-{v}"));
        let stdout = simulate_ok(
            &out,
            &[
                "--pilot",
                "noisy",
                "--trials",
                "2",
                "--seed",
                "3",
                "--condition",
                c,
                "--variant",
                v,
            ],
        );
        assert!(stdout.contains("2 trials"), "{stdout}");
        let steps = std::fs::read_to_string(out.join("steps.csv")).unwrap();
        assert!(
            steps.lines().nth(1).unwrap().ends_with(c),
            "the condition is logged"
        );
    }
}

#[test]
fn bench_prints_one_json_object_per_line() {
    let (code, out, err) = mbsc(&["bench", "--scale", "0.001"]);
    assert_eq!(code, 0, "{err}");
    let names: Vec<String> = out
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            let us = v["us_per_op"].as_f64().unwrap();
            assert!(us > 0.0 && v["ops"].as_u64().unwrap() >= 1);
            let name = v["name"].as_str().unwrap().to_string();
            // A batched tick also gives each stage's time, timed in the same batch: the
            // tick's 14 stages in order and what the update spent outside them, which add up
            // to the whole.
            let stages = v.get("stages_us").and_then(|p| p.as_array());
            assert_eq!(stages.is_some(), name.starts_with("batched-"), "{l}");
            if let Some(stages) = stages {
                let named: Vec<_> = stages.iter().map(|s| s[0].as_str().unwrap()).collect();
                assert_eq!(named.len(), 15, "{l}");
                assert_eq!((named[7], named[14]), ("physics-step", "outside-the-tick"));
                let sum: f64 = stages.iter().map(|s| s[1].as_f64().unwrap()).sum();
                assert!((sum - us).abs() <= 1e-6 * us, "{l}");
                assert!(
                    stages[..14].iter().all(|s| s[1].as_f64().unwrap() >= 0.0),
                    "{l}"
                );
            }
            name
        })
        .collect();
    let every: Vec<String> = <mbsc::bench::Benchmark as strum::VariantArray>::VARIANTS
        .iter()
        .map(|b| b.to_string())
        .collect();
    assert_eq!(names, every, "every benchmark, in order");
    assert_eq!(every[4], "fit-5000");
}

#[test]
fn a_copied_binary_stands_alone_in_an_empty_folder() {
    // The binary copied away from its build (as `cargo install` leaves it), run from a folder
    // with no assets/: the shipped models are the ones built into it, every model condition
    // flies, and each run gets a fresh runs/simulate-<time> folder.
    let tmp = tempfile::tempdir().unwrap();
    let bin = tmp.path().join("bin");
    std::fs::create_dir(&bin).unwrap();
    let exe = bin.join("mbsc");
    std::fs::copy(env!("CARGO_BIN_EXE_mbsc"), &exe).unwrap();
    let here = tmp.path().join("empty");
    std::fs::create_dir(&here).unwrap();
    for c in ["expert", "general", "online", "expert"] {
        let out = std::process::Command::new(&exe)
            .args([
                "simulate",
                "--pilot",
                "expert",
                "--condition",
                c,
                "--trials",
                "1",
            ])
            .current_dir(&here)
            .output()
            .unwrap();
        let (stdout, stderr) = (
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr),
        );
        assert!(out.status.success(), "{c}: {stderr}");
        if c != "online" {
            assert!(
                stdout.contains(&format!("built-in assets/models/{c}.ron")),
                "{c}: {stdout}"
            );
        }
    }
    let runs: Vec<_> = std::fs::read_dir(here.join("runs"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert_eq!(runs.len(), 4, "{runs:?}");
    for r in &runs {
        assert!(r.starts_with("simulate-"), "{r}");
        assert!(here.join("runs").join(r).join("trials.csv").exists());
    }
}

#[test]
fn a_study_names_its_model_by_content_and_refuses_another() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("st");
    let study = |more: &[&str]| {
        let mut args = vec![
            "study",
            "--participants",
            "2",
            "--seed",
            "4",
            "--threads",
            "1",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(more);
        mbsc(&args)
    };
    let (code, _, err) = study(&[]);
    assert_eq!(code, 0, "{err}");
    let shipped = std::fs::read("assets/models/expert.ron").unwrap();
    let hash = mbsc::config::content_hash(&shipped);
    let record = std::fs::read_to_string(out.join("study.ron")).unwrap();
    assert!(
        record.contains(&hash) && !record.contains(env!("CARGO_MANIFEST_DIR")),
        "study.ron names the model by its hash, not by a path: {record}"
    );
    let participant =
        std::fs::read_to_string(out.join("participant-00").join("participant.ron")).unwrap();
    assert!(participant.contains(&hash), "{participant}");
    // The same file in another folder (another checkout): the same model, so a resume goes on.
    let copy = tmp.path().join("elsewhere").join("expert.ron");
    std::fs::create_dir_all(copy.parent().unwrap()).unwrap();
    std::fs::write(&copy, &shipped).unwrap();
    let (code, _, err) = study(&["--resume", "--expert-model", copy.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    // Another model: refused, naming both files and both hashes.
    let other = tmp.path().join("other.ron");
    std::fs::write(&other, [&shipped[..], b"\n// another file\n"].concat()).unwrap();
    let other_hash = mbsc::config::content_hash(&std::fs::read(&other).unwrap());
    let (code, _, err) = study(&["--resume", "--expert-model", other.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("expert.ron")
            && err.contains(&hash)
            && err.contains("other.ron")
            && err.contains(&other_hash),
        "{err}"
    );
}

#[test]
fn the_autonomy_pilot_needs_a_condition_with_a_model() {
    let (code, _, err) = mbsc(&["simulate", "--pilot", "autonomy", "--trials", "1"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("pick --condition individual, general or expert"),
        "{err}"
    );
}

#[test]
fn a_population_participant_flies_as_a_pilot() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("p2");
    simulate_ok(
        &out,
        &["--pilot", "participant-2", "--trials", "2", "--seed", "5"],
    );
    let trials = std::fs::read_to_string(out.join("trials.csv")).unwrap();
    assert!(
        trials
            .lines()
            .skip(1)
            .all(|l| l.contains(",participant-02,")),
        "{trials}"
    );
    for bad in ["participant-", "participant-x", "participant--1"] {
        let (code, _, err) = mbsc(&["simulate", "--pilot", bad, "--trials", "1"]);
        assert_eq!(code, 2, "{bad}");
        assert!(err.contains("participant-K"), "{bad}: {err}");
    }
}

#[test]
fn a_closed_pipe_ends_output_quietly() {
    // `mbsc predict ... | head -1`: the reader leaves before the program writes.
    use std::process::{Command, Stdio};
    let root = env!("CARGO_MANIFEST_DIR");
    let mut child = Command::new(env!("CARGO_BIN_EXE_mbsc"))
        .args([
            "predict",
            "--model",
            &format!("{root}/assets/models/expert.ron"),
            "--data",
            &format!("{root}/assets/data/box2d_novice_demo.csv"),
            "--horizon",
            "30",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(out.status.code(), Some(0), "{err}");
}

#[test]
fn what_used_to_pass_silently_is_refused_or_said() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let o = out.to_str().unwrap();
    for (args, names) in [
        (vec!["study", "--threads", "0", "--out", o], "--threads"),
        (
            vec!["study", "--participants", "1", "--out", o],
            "--participants",
        ),
        (vec!["bench", "--only", "nosuch"], "nosuch"),
        (
            vec![
                "simulate",
                "--pilot",
                "expert",
                "--max-ticks",
                "0",
                "--out",
                o,
            ],
            "--max-ticks",
        ),
        (
            vec![
                "simulate",
                "--pilot",
                "expert",
                "--trials",
                "4294967295",
                "--out",
                o,
            ],
            "--trials",
        ),
    ] {
        let (code, _, err) = mbsc(&args);
        assert_eq!(code, 2, "{args:?} was accepted");
        assert!(err.contains(names), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} left {}", out.display());
    }
    // The model files a run uses are printed with their paths.
    let (code, stdout, err) = mbsc(&[
        "simulate",
        "--pilot",
        "expert",
        "--trials",
        "1",
        "--condition",
        "expert",
        "--out",
        o,
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("models: expert from ") && stdout.contains("expert.ron"),
        "{stdout}"
    );
}

/// The leaf fields of `scenes/study.ron`: (line index, dotted path, value text).
fn scene_leaves(lines: &[&str]) -> Vec<(usize, String, String)> {
    let mut path: Vec<String> = Vec::new();
    let mut out = Vec::new();
    for (i, l) in lines.iter().enumerate() {
        let code = l.split("//").next().unwrap_or("").trim_end();
        let depth = (code.len() - code.trim_start().len()) / 4;
        let t = code.trim();
        if t.starts_with(')') {
            path.truncate(depth.saturating_sub(1));
            continue;
        }
        let Some((name, value)) = t.split_once(": ") else {
            continue;
        };
        path.truncate(depth.saturating_sub(1));
        // `(` opens a struct; `Operators((` an enum variant's struct.
        if value.ends_with('(') {
            path.push(name.to_string());
        } else {
            let mut p = path.clone();
            p.push(name.to_string());
            out.push((i, p.join("."), value.trim_end_matches(',').to_string()));
        }
    }
    out
}

#[test]
fn every_field_of_the_study_scene_is_checked_and_named() {
    let text = std::fs::read_to_string("scenes/study.ron").unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let leaves = scene_leaves(&lines);
    assert!(leaves.len() > 80, "only {} fields found", leaves.len());
    let mut tried = 0;
    for (i, path, value) in &leaves {
        let name = path.rsplit('.').next().unwrap();
        let indent = &lines[*i][..lines[*i].len() - lines[*i].trim_start().len()];
        let is_float = value.contains('.') && value.parse::<f64>().is_ok();
        let mut mutations = vec![("wrong type", format!("{indent}{name}: \"x\","))];
        if is_float {
            mutations.push(("NaN", format!("{indent}{name}: NaN,")));
            mutations.push(("inf", format!("{indent}{name}: inf,")));
            mutations.push(("out of range", format!("{indent}{name}: -1e300,")));
        }
        for (kind, line) in mutations {
            let mut t = lines.clone();
            t[*i] = &line;
            let scene = t.join("\n");
            let got = std::panic::catch_unwind(|| {
                mbsc::config::SceneConfig::from_ron_str(&scene, "s.ron")
            });
            let got = got.unwrap_or_else(|_| panic!("{path} {kind}: panicked"));
            tried += 1;
            let e = got.expect_err(&format!("{path} {kind} was accepted"));
            assert!(
                e.to_string().contains(name),
                "{path} {kind}: the message does not name the field: {e}"
            );
        }
        // An unknown field beside it is named; a missing one takes the study's value.
        let mut t = lines.clone();
        let unknown = format!("{indent}{name}_typo: 1,");
        t.insert(*i, &unknown);
        let e = mbsc::config::SceneConfig::from_ron_str(&t.join("\n"), "s.ron").unwrap_err();
        assert!(
            e.to_string().contains(&format!("{name}_typo")),
            "{path}: {e}"
        );
        let mut t = lines.clone();
        t.remove(*i);
        // A missing field takes the study's value, or (where a whole group must be given, as
        // a participant's parameters) is refused by name.
        match mbsc::config::SceneConfig::from_ron_str(&t.join("\n"), "s.ron") {
            Ok(c) => assert_eq!(c, mbsc::config::SceneConfig::default(), "{path} missing"),
            Err(e) => assert!(e.to_string().contains(name), "{path} missing: {e}"),
        }
    }
    assert!(tried > 250, "{tried}");
    // On the command line: one line, exit 2.
    let tmp = tempfile::tempdir().unwrap();
    let bad = tmp.path().join("bad.ron");
    std::fs::write(&bad, "(physics: (dt: \"fast\"))").unwrap();
    let (code, _, err) = mbsc(&[
        "simulate",
        "--pilot",
        "idle",
        "--scene",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("field `physics.dt`") && err.lines().count() == 1,
        "{err}"
    );
}

#[test]
fn replay_refuses_a_cut_short_steps_file_naming_the_trial() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("r");
    simulate_ok(&run, &["--pilot", "expert", "--trials", "3", "--seed", "4"]);
    assert_eq!(mbsc::session::playhead::load_run(&run).unwrap().0.len(), 3);
    // `head -n 400 R/steps.csv > T/steps.csv; cp R/trials.csv T/`, as the issue did.
    let cut = tmp.path().join("t");
    std::fs::create_dir_all(&cut).unwrap();
    let steps = std::fs::read_to_string(run.join("steps.csv")).unwrap();
    let first: Vec<&str> = steps.lines().take(400).collect();
    std::fs::write(cut.join("steps.csv"), first.join("\n") + "\n").unwrap();
    std::fs::copy(run.join("trials.csv"), cut.join("trials.csv")).unwrap();
    let e = mbsc::session::playhead::load_run(&cut).unwrap_err();
    assert!(
        e.to_string().contains("of its")
            && e.to_string().contains("steps")
            && e.to_string().contains("cut short or damaged"),
        "{e}"
    );
    // Steps of a trial that trials.csv does not list: what a crash leaves. The trial is
    // shown, recovered as aborted, and the reader says so.
    let trials = std::fs::read_to_string(run.join("trials.csv")).unwrap();
    let fewer: Vec<&str> = trials.lines().take(3).collect();
    std::fs::write(cut.join("steps.csv"), &steps).unwrap();
    std::fs::write(cut.join("trials.csv"), fewer.join("\n") + "\n").unwrap();
    let (t, notes) = mbsc::session::playhead::load_run(&cut).unwrap();
    assert_eq!(t.len(), 3);
    assert!(t[2].recovered() && t[2].row.outcome == mbsc::state::Outcome::Aborted);
    assert!(
        notes[0].contains("trial 2 has") && notes[0].contains("recovered after a crash"),
        "{notes:?}"
    );
}

#[test]
fn study_resume_refuses_a_folder_it_did_not_begin() {
    let tmp = tempfile::tempdir().unwrap();
    let sessions = tmp.path().join("sessions");
    std::fs::create_dir_all(sessions.join("P05").join("intro")).unwrap();
    let resume = |out: &std::path::Path| {
        mbsc(&[
            "study",
            "--participants",
            "4",
            "--resume",
            "--out",
            out.to_str().unwrap(),
        ])
    };
    let (code, _, err) = resume(&sessions);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("people's sessions (P05)") && err.contains("never beside a person's data"),
        "{err}"
    );
    assert!(!sessions.join("study.ron").exists(), "nothing is written");
    assert!(
        !sessions.join("participant-00").exists(),
        "nothing is written"
    );
    // A folder of participant folders without the study's study.ron: not one it began either.
    let bare = tmp.path().join("bare");
    std::fs::create_dir_all(bare.join("participant-00")).unwrap();
    let (code, _, err) = resume(&bare);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("no study.ron"), "{err}");
    // People's incomplete sessions: the report says to finish them in the game.
    let (code, _, err) = mbsc(&[
        "report",
        "--in",
        sessions.to_str().unwrap(),
        "--out",
        tmp.path().join("rep").to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("in the game") && !err.contains("study --resume"),
        "{err}"
    );
}

#[test]
fn a_negative_number_is_refused_naming_its_option() {
    for (opt, v) in [("--trials", "-3"), ("--seed", "-1")] {
        let (code, _, err) = mbsc(&["simulate", "--pilot", "expert", opt, v]);
        assert_eq!(code, 2, "{err}");
        assert!(
            err.contains(opt) && !err.contains("unexpected argument"),
            "{err}"
        );
    }
}
