//! The report's statistics against an independent computation on the raw logs: the textbook
//! one-way ANOVA (sums of squares), Student's pooled two-sample t and Holm's step-down,
//! computed here from `trials.csv` and `steps.csv` read by column name.

use crate::common::{mbsc, report};
use statrs::distribution::{ContinuousCDF, FisherSnedecor, StudentsT};
use std::path::Path;

const SHORT: &str = "(protocol: (training_minutes: 0.0, data_collection_trials: 3, trials_per_condition: 3, online_trials: 4))";
const CONDITIONS: [&str; 4] = ["user-only", "individual", "general", "expert"];

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// (F, df1, df2, p) from the sums of squares.
fn textbook_anova(groups: &[Vec<f64>]) -> (f64, f64, f64, f64) {
    let all: Vec<f64> = groups.iter().flatten().copied().collect();
    let grand = mean(&all);
    let ssb: f64 = groups
        .iter()
        .map(|g| g.len() as f64 * (mean(g) - grand).powi(2))
        .sum();
    let ssw: f64 = groups
        .iter()
        .map(|g| g.iter().map(|v| (v - mean(g)).powi(2)).sum::<f64>())
        .sum();
    let (d1, d2) = ((groups.len() - 1) as f64, (all.len() - groups.len()) as f64);
    let f = (ssb / d1) / (ssw / d2);
    (f, d1, d2, FisherSnedecor::new(d1, d2).unwrap().sf(f))
}

/// (t, df, two-sided p), pooled variance.
fn student_t(a: &[f64], b: &[f64]) -> (f64, f64, f64) {
    let ss = |x: &[f64]| x.iter().map(|v| (v - mean(x)).powi(2)).sum::<f64>();
    let df = (a.len() + b.len() - 2) as f64;
    let sp2 = (ss(a) + ss(b)) / df;
    let t = (mean(a) - mean(b)) / (sp2 * (1.0 / a.len() as f64 + 1.0 / b.len() as f64)).sqrt();
    let p = 2.0 * (1.0 - StudentsT::new(0.0, 1.0, df).unwrap().cdf(t.abs()));
    (t, df, p)
}

/// Holm's step-down: the i-th smallest p times (m - i), made monotone, capped at 1.
fn holm_step_down(p: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_by(|&a, &b| p[a].partial_cmp(&p[b]).unwrap());
    let mut adj = vec![0.0; p.len()];
    let mut running: f64 = 0.0;
    for (i, &k) in order.iter().enumerate() {
        running = running.max(((p.len() - i) as f64 * p[k]).min(1.0));
        adj[k] = running;
    }
    adj
}

/// Rows of a CSV as maps from column name to value.
fn rows(path: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let h = r.headers().unwrap().clone();
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            h.iter()
                .zip(rec.iter())
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect()
        })
        .collect()
}

fn close(a: f64, b: f64, what: &str) {
    assert!(
        (a - b).abs() <= 1e-9 * b.abs().max(1.0),
        "{what}: report {a} vs independent {b}"
    );
}

/// The test named `name` in stats.json.
fn test<'a>(tests: &'a [serde_json::Value], name: &str) -> &'a serde_json::Value {
    tests
        .iter()
        .find(|t| t["name"] == name)
        .unwrap_or_else(|| panic!("stats.json has no test `{name}`"))
}

/// A short study of `n` participants flying `variant` with `scene_text`, and its report:
/// the study and report folders and what each command printed.
fn study_and_report(
    tmp: &Path,
    scene_text: &str,
    n: usize,
    variant: &str,
) -> (std::path::PathBuf, std::path::PathBuf, String, String) {
    let scene = tmp.join("short.ron");
    std::fs::write(&scene, scene_text).unwrap();
    let (study, rep) = (tmp.join("study"), tmp.join("report"));
    let n = n.to_string();
    let (code, study_out, err) = mbsc(&[
        "study",
        "--participants",
        &n,
        "--seed",
        "4",
        "--variant",
        variant,
        "--out",
        study.to_str().unwrap(),
        "--scene",
        scene.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, report_out, err) = report(&study, &rep, &[]);
    assert_eq!(code, 0, "{err}");
    (study, rep, study_out, report_out)
}

#[test]
fn the_reports_statistics_equal_an_independent_computation_on_the_raw_logs() {
    let tmp = tempfile::tempdir().unwrap();
    let n = 6;
    let (study, rep, _, stdout) = study_and_report(tmp.path(), SHORT, n, "nonlinear");
    assert!(
        !stdout.contains("inner-product"),
        "the default rule is per-axis: {stdout}"
    );
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(rep.join("stats.json")).unwrap()).unwrap();
    assert_eq!(stats["mda_rules"], serde_json::json!(["per-axis"]));
    let tests = stats["tests"].as_array().unwrap();

    // Successes per participant and condition, and Online's first and last three.
    let mut success = vec![vec![0.0; n]; 4];
    let mut online = [vec![0.0; n], vec![0.0; n]];
    // Admitted share per participant and model source, main and side.
    let mut agree = [vec![vec![0.0; n]; 3], vec![vec![0.0; n]; 3]];
    for q in 0..n {
        let dir = study.join(format!("participant-{q:02}/nonlinear"));
        let trials = rows(&dir.join("trials.csv"));
        let ok = |t: &std::collections::HashMap<String, String>| t["outcome"] == "success";
        for t in &trials {
            if let Some(c) = CONDITIONS
                .iter()
                .position(|c| t["condition"] == *c && t["phase"].starts_with("block"))
            {
                success[c][q] += f64::from(u8::from(ok(t)));
            }
        }
        let on: Vec<_> = trials.iter().filter(|t| t["phase"] == "online").collect();
        assert_eq!(on.len(), 4);
        online[0][q] = on[..3].iter().filter(|t| ok(t)).count() as f64;
        online[1][q] = on[1..].iter().filter(|t| ok(t)).count() as f64;
        let steps = rows(&dir.join("steps.csv"));
        for (k, src) in ["individual", "general", "expert"].iter().enumerate() {
            let mine: Vec<_> = steps.iter().filter(|s| s["condition"] == *src).collect();
            for (a, col) in ["admitted1", "admitted2"].iter().enumerate() {
                agree[a][k][q] =
                    mine.iter().filter(|s| s[*col] == "1").count() as f64 / mine.len() as f64;
            }
        }
    }

    // The success ANOVA and its six Holm-adjusted pairs.
    let (f, d1, d2, p) = textbook_anova(&success);
    let a = test(tests, "nonlinear: success by condition");
    close(a["statistic"].as_f64().unwrap(), f, "success F");
    assert_eq!(a["df"], serde_json::json!([d1, d2]));
    assert_eq!(d2, (4 * n - 4) as f64);
    close(a["p"].as_f64().unwrap(), p, "success p");
    let mut pairs = vec![];
    for i in 0..4 {
        for j in i + 1..4 {
            pairs.push((i, j, student_t(&success[i], &success[j])));
        }
    }
    let adj = holm_step_down(&pairs.iter().map(|x| x.2.2).collect::<Vec<_>>());
    for ((i, j, (t, df, p)), h) in pairs.iter().zip(adj) {
        let r = test(
            tests,
            &format!(
                "nonlinear: success: {} vs {}",
                CONDITIONS[*i], CONDITIONS[*j]
            ),
        );
        close(r["statistic"].as_f64().unwrap(), *t, "t");
        assert_eq!(r["df"], serde_json::json!([df]));
        close(r["p"].as_f64().unwrap(), *p, "t p");
        close(r["p_holm"].as_f64().unwrap(), h, "Holm p");
    }

    // Online as a fifth condition, first and last three trials (a block's worth).
    for (k, which) in ["first", "last"].iter().enumerate() {
        let mut g = success.clone();
        g.push(online[k].clone());
        let (f, d1, d2, p) = textbook_anova(&g);
        let a = test(
            tests,
            &format!("nonlinear: success with online's {which} trials"),
        );
        close(a["statistic"].as_f64().unwrap(), f, "online F");
        assert_eq!(a["df"], serde_json::json!([d1, d2]));
        close(a["p"].as_f64().unwrap(), p, "online p");
    }

    // Agreement by model source, main and side.
    for (k, thruster) in ["main", "side"].iter().enumerate() {
        let (f, d1, d2, p) = textbook_anova(&agree[k]);
        let a = test(
            tests,
            &format!("nonlinear: {thruster} agreement by model source"),
        );
        close(a["statistic"].as_f64().unwrap(), f, "agreement F");
        assert_eq!(a["df"], serde_json::json!([d1, d2]));
        close(a["p"].as_f64().unwrap(), p, "agreement p");
    }

    // The findings table names the paper's statistic beside ours, for each of its tests.
    let findings = stats["findings"].as_array().unwrap();
    let paper: Vec<&str> = findings
        .iter()
        .map(|f| f["paper"].as_str().unwrap())
        .collect();
    for want in [
        "F(3, 59) = 4.58, p < 0.01",
        "F(3, 640) = 12.97, p < 0.00001",
        "F(3, 310) = 6.60, p < 0.0005",
        "F(3, 325) = 7.20, p < 0.0005",
        "F(2, 44) = 0.87, p = 0.43",
        "F(2, 44) = 0.38, p = 0.69",
        "F(4, 74) = 5.35, p < 0.001",
        "F(4, 74) = 3.55, p < 0.05",
    ] {
        assert!(paper.contains(&want), "no row for the paper's {want}");
    }
    let md = std::fs::read_to_string(rep.join("report.md")).unwrap();
    assert!(
        md.contains("MDA rule: per-axis") && !md.contains("NaN"),
        "{md}"
    );
}

#[test]
fn a_report_on_inner_product_data_says_so() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = SHORT.replacen(
        "(protocol",
        "(allocation: (rule: inner_product), protocol",
        1,
    );
    let (study, rep, study_out, stdout) = study_and_report(tmp.path(), &scene, 2, "linear");
    assert!(study_out.contains("inner-product"), "{study_out}");
    let trials = rows(&study.join("participant-00/linear/trials.csv"));
    assert!(trials.iter().all(|t| t["mda_rule"] == "inner-product"));
    assert!(stdout.contains("inner-product"), "{stdout}");
    let md = std::fs::read_to_string(rep.join("report.md")).unwrap();
    assert!(
        md.contains("MDA rule: inner-product, the paper's printed Algorithm 1"),
        "{md}"
    );
}

#[test]
fn a_report_names_the_online_learner_and_the_trials_flown_without_their_autonomy() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = SHORT.replacen("(protocol", "(online: (sample_input: Applied), protocol", 1);
    let (study, rep, study_out, _) = study_and_report(tmp.path(), &scene, 2, "linear");
    assert!(
        study_out.contains("online.sample_input: Applied"),
        "{study_out}"
    );
    let dir = study.join("participant-00/linear");
    let trials = rows(&dir.join("trials.csv"));
    for t in &trials {
        let online = t["condition"] == "online";
        assert_eq!(t["online_learner"] == "applied", online, "{t:?}");
    }
    let md = std::fs::read_to_string(rep.join("report.md")).unwrap();
    assert!(
        md.contains("**Online learner: applied: the Online learner pairs"),
        "{md}"
    );
    assert!(
        !md.contains("## Trials flown without their autonomy"),
        "{md}"
    );
    // One Individual trial's autonomy column blanked, as the game recorded a condition it
    // never installed: the report lists it and still counts it.
    let blanked: u32 = trials
        .iter()
        .find(|t| t["condition"] == "individual")
        .unwrap()["trial"]
        .parse()
        .unwrap();
    let steps = std::fs::read_to_string(dir.join("steps.csv")).unwrap();
    let out: String = steps
        .lines()
        .enumerate()
        .map(|(i, l)| {
            let mut f: Vec<&str> = l.split(',').collect();
            if i > 0 && f[0] == blanked.to_string() {
                f[10] = "";
                f[11] = "";
            }
            f.join(",") + "\n"
        })
        .collect();
    std::fs::write(dir.join("steps.csv"), out).unwrap();
    let again = tmp.path().join("report-again");
    let (code, _, err) = report(&study, &again, &[]);
    assert_eq!(code, 0, "{err}");
    let md = std::fs::read_to_string(again.join("report.md")).unwrap();
    assert!(
        md.contains("## Trials flown without their autonomy"),
        "{md}"
    );
    assert!(
        md.contains(&format!(
            "| participant-00 | linear | {blanked} | individual |"
        )),
        "{md}"
    );
}
