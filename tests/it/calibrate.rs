//! `mbsc calibrate`: the same seed gives the same fit, whole or in shards, and what it writes.

use crate::common::mbsc;

fn calibrate(out: &std::path::Path, extra: &[&str]) -> (i32, String, String) {
    let mut args = vec![
        "calibrate",
        "--participants",
        "4",
        "--replicates",
        "1",
        "--generations",
        "2",
        "--candidates",
        "4",
        "--seed",
        "9",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    mbsc(&args)
}

#[test]
fn a_calibration_gives_the_same_fit_whole_or_in_shards() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = tmp.path().join("whole");
    let (code, out, err) = calibrate(&whole, &["--threads", "2"]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("calibrated in"), "{out}");
    for f in [
        "calibration.md",
        "calibration.json",
        "convergence.png",
        "fitted-scene.ron",
    ] {
        assert!(whole.join(f).is_file(), "{f}");
    }
    let md = std::fs::read_to_string(whole.join("calibration.md")).unwrap();
    assert!(
        md.contains("success over the four blocks (fitted)") && !md.contains("NaN"),
        "{md}"
    );
    // The fitted scene loads, and its population is an operator population.
    let scene = mbsc::config::SceneConfig::load(&whole.join("fitted-scene.ron")).unwrap();
    assert!(matches!(
        scene.population,
        mbsc::config::PopulationConfig::Operators(_)
    ));
    // Two shards, each run until its part of a generation is flown, then again.
    let sharded = tmp.path().join("sharded");
    let mut rounds = 0;
    while !sharded.join("calibration.md").exists() {
        for s in ["0/2", "1/2"] {
            let (code, out, err) = calibrate(&sharded, &["--shard", s, "--threads", "1"]);
            assert_eq!(code, 0, "{out}{err}");
        }
        rounds += 1;
        assert!(rounds <= 3, "the shards did not finish in 3 rounds");
    }
    for f in ["calibration.md", "calibration.json", "fitted-scene.ron"] {
        assert_eq!(
            std::fs::read(whole.join(f)).unwrap(),
            std::fs::read(sharded.join(f)).unwrap(),
            "{f} differs"
        );
    }
    // A finished folder is not run again without --resume; with other parameters, never.
    let (code, _, err) = calibrate(&whole, &[]);
    assert_eq!(code, 2);
    assert!(err.contains("--resume"), "{err}");
    let (code, _, err) = mbsc(&[
        "calibrate",
        "--participants",
        "4",
        "--replicates",
        "2",
        "--out",
        whole.to_str().unwrap(),
        "--resume",
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("other parameters")
            && err.contains("`replicates` is 1 in calibrate.ron, 2 now"),
        "{err}"
    );
    // A population the calibration cannot fit is refused by name.
    let (code, _, err) = mbsc(&[
        "calibrate",
        "--scene",
        "scenes/noisy-population.ron",
        "--out",
        tmp.path().join("noisy").to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("Operators"), "{err}");
}

#[test]
fn the_targets_come_from_a_file_the_papers_by_default() {
    let tmp = tempfile::tempdir().unwrap();
    let paper = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/targets/paper.ron"),
    )
    .unwrap();
    // The paper's file given by name: the same run, file for file, as the default.
    let given = tmp.path().join("paper.ron");
    std::fs::write(&given, &paper).unwrap();
    let (default, named) = (tmp.path().join("default"), tmp.path().join("named"));
    let (code, out, err) = calibrate(&default, &[]);
    assert_eq!(code, 0, "{out}{err}");
    let (code, out, err) = calibrate(&named, &["--targets", given.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}{err}");
    for f in [
        "calibrate.ron",
        "calibration.md",
        "calibration.json",
        "fitted-scene.ron",
    ] {
        assert_eq!(
            std::fs::read(default.join(f)).unwrap(),
            std::fs::read(named.join(f)).unwrap(),
            "{f} differs"
        );
    }
    // Other numbers: fitted against, recorded in the parameters file, named in the table.
    let pilots = tmp.path().join("pilots.ron");
    std::fs::write(
        &pilots,
        paper
            .replace("column: \"paper\"", "column: \"pilots\"")
            .replace("value: 180.0", "value: 400.0"),
    )
    .unwrap();
    let other = tmp.path().join("other");
    let (code, out, err) = calibrate(&other, &["--targets", pilots.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}{err}");
    let params = std::fs::read_to_string(other.join("calibrate.ron")).unwrap();
    assert!(
        params.contains("targets:") && params.contains("400.0"),
        "{params}"
    );
    let md = std::fs::read_to_string(other.join("calibration.md")).unwrap();
    assert!(md.contains("| number | pilots |"), "{md}");
    assert_ne!(
        std::fs::read(default.join("calibration.json")).unwrap(),
        std::fs::read(other.join("calibration.json")).unwrap(),
        "another target moves the fit"
    );
    // A bad file: a clear message naming the field, exit 2.
    std::fs::write(&pilots, paper.replace("scale: 20.0", "scale: -1.0")).unwrap();
    let (code, _, err) = calibrate(
        &tmp.path().join("bad"),
        &["--targets", pilots.to_str().unwrap()],
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("`online_ticks.scale` must be > 0"), "{err}");
    assert!(
        !tmp.path().join("bad").exists(),
        "nothing is written for a bad targets file"
    );
}

/// Block success by hand from a pilot's `nonlinear/trials.csv`: (successes, block trials).
fn block_success_by_hand(trials_csv: &std::path::Path) -> (usize, usize) {
    let text = std::fs::read_to_string(trials_csv).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let (phase, outcome) = (col("phase"), col("outcome"));
    let (mut ok, mut n) = (0, 0);
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        if f[phase].starts_with("block") {
            n += 1;
            ok += usize::from(f[outcome] == "success");
        }
    }
    (ok, n)
}

#[test]
fn pilots_recorded_as_people_give_the_targets_and_their_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let sessions = tmp.path().join("sessions");
    // Three pilots recorded as a lab records people: the menu's protocol, simulated operators
    // of known traits (the scene's participants 0-2) at the controls.
    for k in 0..3 {
        let (code, out, err) = mbsc(&[
            "rehearse",
            "--participant",
            &format!("P0{k}"),
            "--pilot",
            &format!("participant-{k}"),
            "--out",
            sessions.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{out}{err}");
    }
    let out_dir = tmp.path().join("fit");
    let (code, out, err) = calibrate(
        &out_dir,
        &[
            "--pilots",
            sessions.to_str().unwrap(),
            "--bootstrap",
            "10",
            "--draws",
            "3",
        ],
    );
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("3 pilots: fitting"), "{out}");
    let params = std::fs::read_to_string(out_dir.join("calibrate.ron")).unwrap();
    // The pooled block success, as counted by hand from the pilots' trials.
    let (mut ok, mut n) = (0, 0);
    for k in 0..3 {
        let (a, b) = block_success_by_hand(&sessions.join(format!("P0{k}/nonlinear/trials.csv")));
        ok += a;
        n += b;
    }
    assert!(n > 0);
    let value = ok as f64 / n as f64;
    let recorded = params
        .split("targets: Some(")
        .nth(1)
        .expect("the targets recorded");
    let success = recorded.split("success: (").nth(1).unwrap();
    let got: f64 = success
        .split("value: ")
        .nth(1)
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((got - value).abs() < 1e-12, "{got} vs {value} by hand");
    assert!(params.contains("column: \"pilots\""), "{params}");
    assert!(params.contains("User Only success in training"), "{params}");
    let md = std::fs::read_to_string(out_dir.join("calibration.md")).unwrap();
    assert!(
        md.contains("| number | pilots |") && md.contains("(3 pilots)"),
        "{md}"
    );
    // Each pilot's traits, fitted from their User Only sticks: those the sticks show exactly
    // (delay, refractory period, press) are the traits the pilot was drawn with.
    let population = std::fs::read_to_string(out_dir.join("population.ron")).unwrap();
    let scene = mbsc::config::SceneConfig::default();
    for k in 0..3 {
        let mbsc::config::population::ParticipantParams::Operator(truth) =
            scene.population.participant(0, k)
        else {
            panic!("an operator population");
        };
        let fitted = population
            .split(&format!("pilot: \"P0{k}\""))
            .nth(1)
            .expect("the pilot's fit");
        let field = |name: &str| -> f64 {
            fitted
                .split(&format!("{name}: "))
                .nth(1)
                .unwrap()
                .split(',')
                .next()
                .unwrap()
                .parse()
                .unwrap()
        };
        assert_eq!(field("delay_ticks") as usize, truth.delay_ticks, "P0{k}");
        assert_eq!(
            field("refractory_ticks") as usize,
            truth.refractory_ticks,
            "P0{k}"
        );
        assert!((field("press") - truth.press).abs() < 1e-6, "P0{k}");
    }
    assert!(
        md.contains("## Each pilot's traits") && md.contains("| P02 |"),
        "{md}"
    );
    for f in [
        "pilots-success.png",
        "pilots-success-by-trial.png",
        "pilots-trial-length.png",
        "pilots-ergodicity.png",
    ] {
        assert!(out_dir.join(f).is_file(), "{f}");
    }
    // Power over the fitted population's draws answers with an interval.
    let power = tmp.path().join("power");
    let (code, out, err) = mbsc(&[
        "power",
        "--population",
        out_dir.join("population.ron").to_str().unwrap(),
        "--participants",
        "4",
        "--replicates",
        "3",
        "--variant",
        "nonlinear",
        "--seed",
        "2",
        "--out",
        power.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}{err}");
    let md = std::fs::read_to_string(power.join("power.md")).unwrap();
    assert!(
        md.contains("over the population's uncertainty") && md.contains("| conservative |"),
        "{md}"
    );
    assert!(
        std::fs::read_to_string(power.join("power.ron"))
            .unwrap()
            .contains("population_draws")
    );
    // One pilot gives no spread: refused, naming why; and --pilots with --targets is refused.
    let one = tmp.path().join("one");
    std::fs::create_dir_all(&one).unwrap();
    copy_dir(&sessions.join("P00"), &one.join("P00"));
    let (code, _, err) = calibrate(&tmp.path().join("x"), &["--pilots", one.to_str().unwrap()]);
    // A trait the operator does not have is refused by name.
    let (code2, _, err2) = calibrate(
        &tmp.path().join("z"),
        &["--pilots", sessions.to_str().unwrap(), "--hold", "courage"],
    );
    assert_eq!(code2, 2, "{err2}");
    assert!(
        err2.contains("no operator trait is called `courage`"),
        "{err2}"
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("at least 2"), "{err}");
    let (code, _, err) = calibrate(
        &tmp.path().join("y"),
        &["--pilots", sessions.to_str().unwrap(), "--targets", "t.ron"],
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("cannot be used with"), "{err}");
}

fn copy_dir(from: &std::path::Path, to: &std::path::Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        if e.path().is_dir() {
            copy_dir(&e.path(), &to.join(e.file_name()));
        } else {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
}

/// `recovery.json`'s row of `name` at size `n`.
fn recovered(json: &serde_json::Value, name: &str, n: u64) -> serde_json::Value {
    json["traits"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["trait"] == name && r["size"] == n)
        .unwrap_or_else(|| panic!("{name} at {n}"))
        .clone()
}

#[test]
fn recovery_gives_back_the_traits_pilots_were_drawn_with() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("recovery");
    let recover = |out: &std::path::Path, hold: &str| {
        mbsc(&[
            "calibrate",
            "--recover",
            "4",
            "--replicates",
            "1",
            "--bootstrap",
            "10",
            "--seed",
            "3",
            "--scene",
            "scenes/recovery-population.ron",
            "--hold",
            hold,
            "--out",
            out.to_str().unwrap(),
        ])
    };
    let (code, stdout, err) = recover(&out, "none");
    assert_eq!(code, 0, "{stdout}{err}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("recovery.json")).unwrap()).unwrap();
    // The press is read off the sticks: exact, and inside every interval.
    let press = recovered(&json, "press", 4);
    assert!(press["bias"].as_f64().unwrap().abs() < 1e-6, "{press}");
    assert_eq!(press["coverage"].as_f64().unwrap(), 1.0, "{press}");
    // The refractory period is the grid the sticks change on: no pilot's is missed.
    assert_eq!(
        recovered(&json, "refractory_ticks", 4)["bias"]
            .as_f64()
            .unwrap(),
        0.0
    );
    // The lead is read from the decisions: it follows the truth across the pilots.
    let lead = recovered(&json, "lead", 4);
    assert!(lead["correlation"].as_f64().unwrap() > 0.8, "{lead}");
    // The remnant is never fitted.
    assert!(
        json["traits"]
            .as_array()
            .unwrap()
            .iter()
            .all(|r| r["trait"] != "remnant")
    );
    let md = std::fs::read_to_string(out.join("recovery.md")).unwrap();
    assert!(
        md.contains("| lead | 4 | 4 |") && !md.contains("NaN"),
        "{md}"
    );
    // A held trait is not fitted, so not recovered.
    let held = tmp.path().join("held");
    let (code, stdout, err) = recover(&held, "lead");
    assert_eq!(code, 0, "{stdout}{err}");
    let md = std::fs::read_to_string(held.join("recovery.md")).unwrap();
    assert!(
        !md.contains("| lead |")
            && md.contains("Held at the known population's values, not fitted: lead."),
        "{md}"
    );
}
