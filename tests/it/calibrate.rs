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
