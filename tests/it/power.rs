//! `mbsc power`: shards and a resumed run give the files of one uninterrupted run.

use crate::common::mbsc;
use std::path::Path;

/// `mbsc power` on sizes 3 and 2 with `replicates` replicates into `out`, then `more`:
/// (exit code, stdout, stderr).
fn run_power(out: &Path, replicates: &str, more: &[&str]) -> (i32, String, String) {
    let mut args = vec![
        "power",
        "--participants",
        "3,2",
        "--replicates",
        replicates,
        "--seed",
        "7",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(more);
    mbsc(&args)
}

/// As [`run_power`] with 2 replicates, which must succeed; its standard output.
fn power(out: &Path, more: &[&str]) -> String {
    let (code, stdout, err) = run_power(out, "2", more);
    assert_eq!(code, 0, "{more:?}: {err}");
    stdout
}

/// Every file of a finished power run, by name.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    for sub in ["", "replicates"] {
        for e in std::fs::read_dir(dir.join(sub)).unwrap() {
            let p = e.unwrap().path();
            if p.is_file() {
                let name = format!("{sub}/{}", p.file_name().unwrap().to_string_lossy());
                out.push((name, std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn shards_and_a_resumed_run_give_the_files_of_one_run() {
    let tmp = tempfile::tempdir().unwrap();
    let one = tmp.path().join("one");
    let said = power(&one, &[]);
    assert!(said.contains("all 2 replicates done"), "{said}");
    let md = std::fs::read_to_string(one.join("power.md")).unwrap();
    assert!(
        md.contains("| Efficacy | Success: the condition has an effect (nonlinear) |"),
        "{md}"
    );
    assert!(md.contains("with 3 participants in "), "{md}");
    assert!(one.join("power-success.png").is_file());
    assert!(!one.join("work").exists(), "no study left behind");
    // Two shards into one folder, the second first.
    let sharded = tmp.path().join("sharded");
    let said = power(&sharded, &["--shard", "1/2"]);
    assert!(said.contains("1 of 2 replicates done"), "{said}");
    assert!(
        !sharded.join("power.md").exists(),
        "no summary before every replicate is in"
    );
    power(&sharded, &["--shard", "0/2"]);
    assert_eq!(files(&one), files(&sharded));
    // One thread, two landers an App (the shards above flew one replicate each, the first run
    // both together, their sessions in one queue): the same files.
    let narrow = tmp.path().join("narrow");
    power(&narrow, &["--threads", "1", "--batch", "2"]);
    assert_eq!(files(&one), files(&narrow));
    // A run stopped in its second replicate: the first's file is kept, the one in flight left
    // a study behind; --resume finishes it with the same files.
    let stopped = tmp.path().join("stopped");
    power(&stopped, &[]);
    for f in ["power.md", "power.json", "replicates/replicate-0001.json"] {
        std::fs::remove_file(stopped.join(f)).unwrap();
    }
    for e in std::fs::read_dir(&stopped).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "png") {
            std::fs::remove_file(p).unwrap();
        }
    }
    std::fs::create_dir_all(stopped.join("work/replicate-0001/participant-00")).unwrap();
    let (code, _, err) = run_power(&stopped, "2", &[]);
    assert_eq!(
        code, 2,
        "a finished replicate is not run again without --resume"
    );
    assert!(err.contains("--resume"), "{err}");
    power(&stopped, &["--resume"]);
    assert_eq!(files(&one), files(&stopped));
    // Other parameters into the same folder are refused.
    let (code, _, err) = run_power(&one, "3", &["--resume"]);
    assert_eq!(code, 2);
    assert!(err.contains("other parameters"), "{err}");
}

#[test]
fn a_size_below_two_is_refused() {
    let (code, _, err) = mbsc(&["power", "--participants", "1,8", "--replicates", "2"]);
    assert_eq!(code, 2);
    assert!(err.contains("at least 2"), "{err}");
}

#[test]
fn a_power_run_with_another_online_learner_says_so_in_its_summary() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("p");
    let (code, stdout, err) = mbsc(&[
        "power",
        "--participants",
        "2",
        "--replicates",
        "1",
        "--variant",
        "nonlinear",
        "--scene",
        "scenes/online-applied.ron",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("online.sample_input: Applied"), "{stdout}");
    let md = std::fs::read_to_string(out.join("power.md")).unwrap();
    let head: Vec<&str> = md.lines().take(3).collect();
    assert!(
        head[2].starts_with(
            "**Note: the Online learner pairs each admitted tick with the applied control"
        ),
        "{md}"
    );
}

#[test]
fn a_population_given_without_uncertainty_flies_as_its_scene_does() {
    let tmp = tempfile::tempdir().unwrap();
    let (plain, given) = (tmp.path().join("plain"), tmp.path().join("given"));
    power(&plain, &["--variant", "nonlinear"]);
    power(
        &given,
        &[
            "--variant",
            "nonlinear",
            "--population",
            "scenes/paper-population.ron",
        ],
    );
    assert_eq!(files(&plain), files(&given));
    // A population file that is not one is refused, naming the file.
    let bad = tmp.path().join("bad.ron");
    std::fs::write(
        &bad,
        "(source: \"x\", method: \"y\", population: (lead_log_sd: 9.0))",
    )
    .unwrap();
    let (code, _, err) = run_power(
        &tmp.path().join("x"),
        "2",
        &["--population", bad.to_str().unwrap()],
    );
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("bad.ron") && err.contains("lead_log_sd"),
        "{err}"
    );
}
