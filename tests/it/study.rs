//! The study runner and the report, on a short protocol.

use crate::common::{mbsc, report, tree};

/// A short protocol: no training, 3 data trials, 2 trials per condition, 3 online trials.
const SHORT: &str = "(protocol: (training_minutes: 0.0, data_collection_trials: 3, trials_per_condition: 2, online_trials: 3))";

/// Writes the short protocol's scene into `dir`; its path.
fn short_scene(dir: &std::path::Path) -> std::path::PathBuf {
    let scene = dir.join("short.ron");
    std::fs::write(&scene, SHORT).unwrap();
    scene
}

fn trials_csv(dir: &std::path::Path) -> Vec<(String, String, String)> {
    let mut r = csv::Reader::from_path(dir.join("trials.csv")).unwrap();
    r.records()
        .map(|x| x.unwrap())
        .map(|x| (x[1].to_string(), x[2].to_string(), x[4].to_string()))
        .collect()
}

#[test]
fn a_study_runs_the_protocol_and_the_report_reads_it() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = short_scene(tmp.path());
    let out = tmp.path().join("study");
    // Four participants at seed 5 into `out`, with the short scene.
    let study = |more: &[&str]| {
        let mut args = vec![
            "study",
            "--participants",
            "4",
            "--seed",
            "5",
            "--out",
            out.to_str().unwrap(),
            "--scene",
            scene.to_str().unwrap(),
        ];
        args.extend_from_slice(more);
        mbsc(&args)
    };
    let (code, stdout, err) = study(&["--variant", "both"]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("ran 4 participants"), "{stdout}");
    let mut first_blocks = vec![];
    for q in 0..4 {
        let p = out.join(format!("participant-{q:02}"));
        let intro = trials_csv(&p.join("intro"));
        assert_eq!(intro.len(), 3);
        assert!(
            intro.iter().all(|t| t.0 == "user-only" && t.1 == "data"),
            "{intro:?}"
        );
        assert!(p.join("models/individual.ron").exists() && p.join("models/general.ron").exists());
        mbsc::learning::model_file::LearnedModel::load(&p.join("models/individual.ron")).unwrap();
        for v in ["nonlinear", "linear"] {
            let t = trials_csv(&p.join(v));
            let phases: Vec<&str> = t.iter().map(|x| x.1.as_str()).collect();
            assert_eq!(
                phases,
                [
                    "block1", "block1", "block2", "block2", "block3", "block3", "block4", "block4",
                    "online", "online", "online"
                ]
            );
            let conds: Vec<&str> = t.iter().step_by(2).take(4).map(|x| x.0.as_str()).collect();
            let mut sorted = conds.clone();
            sorted.sort();
            assert_eq!(sorted, ["expert", "general", "individual", "user-only"]);
            assert!(t[8..].iter().all(|x| x.0 == "online"));
            if v == "nonlinear" {
                first_blocks.push(conds[0].to_string());
            }
            // What the Online learner learned is in each Online row, and only there.
            let mut r = csv::Reader::from_path(p.join(v).join("trials.csv")).unwrap();
            let head = r.headers().unwrap().clone();
            let col = |name: &str| head.iter().position(|h| h == name).unwrap();
            for row in r.records().map(Result::unwrap) {
                let get = |name: &str| row[col(name)].to_string();
                if get("condition") == "online" {
                    assert_eq!(get("online_learner"), "raw", "{row:?}");
                    let n: u32 = get("online_samples").parse().unwrap();
                    let ticks: u32 = get("ticks").parse().unwrap();
                    assert!(n > 0 && n < ticks, "{row:?}");
                    for c in ["online_cut_main", "online_cut_side"] {
                        assert!(get(c).parse::<u32>().unwrap() <= n, "{row:?}");
                    }
                } else {
                    assert!(get("online_learner").is_empty() && get("online_samples").is_empty());
                }
            }
        }
    }
    // The Latin square gives the four participants four different first conditions.
    first_blocks.sort();
    first_blocks.dedup();
    assert_eq!(first_blocks.len(), 4, "{first_blocks:?}");
    // A second run into the same folder refuses instead of overwriting.
    let (code, _, err) = study(&[]);
    assert_eq!(code, 2);
    assert!(err.contains("never overwritten"), "{err}");
    // The report.
    let rep = tmp.path().join("report");
    let (code, stdout, err) = report(&out, &rep, &[]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("report.md"), "{stdout}");
    let md = std::fs::read_to_string(rep.join("report.md")).unwrap();
    assert!(
        md.contains("The paper's findings, test by test")
            && md.contains("## Variant: nonlinear")
            && md.contains("## Nonlinear against linear MbSC (beyond the paper)"),
        "{md}"
    );
    // The Online table: a row per trial within Online, and one per participant and trial.
    let table = md
        .split("### What the Online learner learned")
        .nth(1)
        .unwrap();
    assert!(table.contains("| 3 | 4 |"), "{table}");
    assert!(table.contains("| participant-03 | 3 |"), "{table}");
    assert!(md.contains("Online learner: raw (the authors')."), "{md}");
    for f in [
        "success-nonlinear.png",
        "trajectories-linear.png",
        "ergodicity-nonlinear.png",
        "agreement-nonlinear.png",
        "learning-linear.png",
        "hstep.png",
        "variants.png",
    ] {
        let bytes = std::fs::read(rep.join(f)).unwrap();
        assert!(bytes.len() > 5000 && bytes.starts_with(b"\x89PNG"), "{f}");
    }
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(rep.join("stats.json")).unwrap()).unwrap();
    let tests = stats["tests"].as_array().unwrap();
    let anova = tests
        .iter()
        .find(|t| t["name"] == "nonlinear: success by condition")
        .unwrap();
    assert_eq!(
        anova["df"],
        serde_json::json!([3.0, 12.0]),
        "4 conditions x 4 participants"
    );
    assert!(anova["p"].as_f64().unwrap() >= 0.0 && anova["p"].as_f64().unwrap() <= 1.0);
    assert!(!stats["findings"].as_array().unwrap().is_empty());
    let by_trial = stats["online_samples"]["nonlinear"].as_array().unwrap();
    assert_eq!(by_trial.len(), 3);
    assert!(
        by_trial[0]["samples"].as_f64().unwrap() > 0.0,
        "{by_trial:?}"
    );
    assert_eq!(stats["online_learners"], serde_json::json!(["raw"]));
    // The report refuses to write over itself.
    let (code, _, _) = report(&out, &rep, &[]);
    assert_eq!(code, 2);
}

#[test]
fn shards_together_equal_one_run() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = short_scene(tmp.path());
    let whole = tmp.path().join("whole");
    let split = tmp.path().join("split");
    let s = scene.to_str().unwrap();
    assert_eq!(
        mbsc(&[
            "study",
            "--participants",
            "3",
            "--seed",
            "9",
            "--out",
            whole.to_str().unwrap(),
            "--scene",
            s
        ])
        .0,
        0
    );
    for shard in ["0/2", "1/2"] {
        let (code, stdout, err) = mbsc(&[
            "study",
            "--participants",
            "3",
            "--seed",
            "9",
            "--out",
            split.to_str().unwrap(),
            "--scene",
            s,
            "--shard",
            shard,
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(stdout.contains(&format!("shard {shard}")), "{stdout}");
    }
    for q in 0..3 {
        for f in [
            "intro/steps.csv",
            "nonlinear/steps.csv",
            "nonlinear/trials.csv",
            "models/general.ron",
        ] {
            let rel = format!("participant-{q:02}/{f}");
            assert_eq!(
                std::fs::read(whole.join(&rel)).unwrap(),
                std::fs::read(split.join(&rel)).unwrap(),
                "{rel}"
            );
        }
    }
    let (code, _, err) = mbsc(&[
        "study",
        "--participants",
        "3",
        "--out",
        tmp.path().join("x").to_str().unwrap(),
        "--shard",
        "2/2",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("--shard must be I/M"), "{err}");
}

#[test]
fn a_killed_study_is_refused_by_the_report_and_finished_by_resume() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = short_scene(tmp.path());
    let s = scene.to_str().unwrap();
    let whole = tmp.path().join("whole");
    let args = |out: &std::path::Path| {
        vec![
            "study".to_string(),
            "--participants".into(),
            "4".into(),
            "--seed".into(),
            "7".into(),
            "--variant".into(),
            "both".into(),
            "--threads".into(),
            "2".into(),
            "--scene".into(),
            s.into(),
            "--out".into(),
            out.display().to_string(),
        ]
    };
    let a: Vec<String> = args(&whole);
    let (code, _, err) = mbsc(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(code, 0, "{err}");
    let want = tree(&whole);
    // Killed at several points, then resumed (twice for the last: a resume may be killed too).
    for (k, ms) in [120u64, 450, 900].iter().enumerate() {
        let out = tmp.path().join(format!("killed-{k}"));
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_mbsc"))
            .args(args(&out))
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(*ms));
        child.kill().ok();
        child.wait().unwrap();
        if out.exists() && tree(&out) != want {
            // What is there is not reported as whole.
            let (code, _, err) = report(&out, &tmp.path().join(format!("r{k}")), &[]);
            assert_eq!(code, 2, "a killed study was reported");
            assert!(
                err.contains("incomplete") && err.contains("--resume"),
                "{err}"
            );
            // And rerunning without --resume refuses rather than overwrite.
            let (code, _, err) = mbsc(&args(&out).iter().map(String::as_str).collect::<Vec<_>>());
            if out.join("participant-00").exists() {
                assert_eq!(code, 2, "{err}");
            }
        }
        let mut r = args(&out);
        r.push("--resume".into());
        let (code, _, err) = mbsc(&r.iter().map(String::as_str).collect::<Vec<_>>());
        assert_eq!(code, 0, "{err}");
        assert!(
            tree(&out) == want,
            "the resumed study {k} differs from an uninterrupted one"
        );
    }
    // A damaged study: one participant's CSV cut mid-row; the report refuses, or with
    // --allow-incomplete reports the others and says who is left out.
    let cut = whole.join("participant-02/nonlinear/steps.csv");
    let text = std::fs::read_to_string(&cut).unwrap();
    std::fs::write(&cut, &text[..text.len() - 7]).unwrap();
    let rep = tmp.path().join("rep");
    let (code, _, err) = report(&whole, &rep, &[]);
    assert_eq!(code, 2);
    assert!(err.contains("participant-02"), "{err}");
    let (code, _, err) = report(&whole, &rep, &["--allow-incomplete"]);
    assert_eq!(code, 0, "{err}");
    let md = std::fs::read_to_string(rep.join("report.md")).unwrap();
    assert!(
        md.contains("Incomplete study") && md.contains("| participant-02 |") && !md.contains("NaN"),
        "{md}"
    );
    assert!(md.contains("3 participants from"), "{md}");
    // A participant's folder removed altogether is missed too (study.ron names four).
    std::fs::remove_dir_all(whole.join("participant-01")).unwrap();
    let (code, _, err) = report(&whole, &tmp.path().join("rep2"), &[]);
    assert_eq!(code, 2);
    assert!(err.contains("participant-01: no folder"), "{err}");
}

/// Issue 33: the sessions fly as landers of a batch; every file is the same for any batch
/// size, packing, thread count or shard (the first run: one lander per App, one thread).
#[test]
fn batch_sizes_threads_and_shards_write_the_same_files() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = short_scene(tmp.path());
    let s = scene.to_str().unwrap();
    let run = |name: &str, extra: &[&str], shards: usize| {
        let out = tmp.path().join(name);
        for i in 0..shards {
            let shard = format!("{i}/{shards}");
            let mut args = vec![
                "study",
                "--participants",
                "3",
                "--variant",
                "both",
                "--seed",
                "4",
                "--scene",
                s,
                "--out",
                out.to_str().unwrap(),
            ];
            args.extend_from_slice(extra);
            if shards > 1 {
                args.extend_from_slice(&["--shard", &shard]);
            }
            let (code, _, err) = mbsc(&args);
            assert_eq!(code, 0, "{name}: {err}");
        }
        tree(&out)
    };
    let one = run("b1", &["--batch", "1", "--threads", "1"], 1);
    assert!(
        one.keys().any(|k| k.ends_with("linear/steps.csv")),
        "{:?}",
        one.keys()
    );
    for (name, extra, shards) in [
        ("b2-t2", &["--batch", "2", "--threads", "2"][..], 1),
        (
            "b16-idle",
            &["--batch", "16", "--threads", "1", "--packing", "idle"][..],
            1,
        ),
        ("b2-shards", &["--batch", "2", "--threads", "2"][..], 2),
    ] {
        let other = run(name, extra, shards);
        assert_eq!(
            one.keys().collect::<Vec<_>>(),
            other.keys().collect::<Vec<_>>(),
            "{name}: the same files"
        );
        for (k, bytes) in &one {
            assert!(
                other[k] == *bytes,
                "{name}: {k} differs from one lander per App"
            );
        }
    }
    // A comparison's sessions (a fixed number of trials, no protocol) batch the same way.
    let compare = |name: &str, b: &str| {
        let out = tmp.path().join(name);
        let (code, _, err) = mbsc(&[
            "compare",
            "--participants",
            "3",
            "--trials",
            "2",
            "--rules",
            "per-axis,blend",
            "--seed",
            "4",
            "--scene",
            s,
            "--batch",
            b,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{name}: {err}");
        tree(&out)
    };
    assert_eq!(compare("c1", "1"), compare("c5", "5"));
}
