//! `mbsc report`: reads a study folder (simulated or people's sessions in the same layout) and
//! writes `report.md`, `stats.json` and the figures of SPEC section 9.

use super::ergodic::{Ergodic, ErgodicMetric};
use super::plots;
use super::stats::{self, TestResult};
use crate::learning::basis::Basis;
use crate::learning::data::Trajectory;
use crate::learning::koopman::{fit_trajectories, horizon_errors};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The offline conditions in the paper's order, and Online.
pub const OFFLINE: [&str; 4] = ["user-only", "individual", "general", "expert"];
pub const SHARED: [&str; 4] = ["individual", "general", "expert", "online"];
pub const VARIANTS: [&str; 2] = ["nonlinear", "linear"];
/// Horizon of the H-step error figure (SPEC 5).
pub const HORIZON: usize = 30;

/// One recorded trial.
#[derive(Debug, Clone, Default)]
pub struct Trial {
    pub index: u32,
    pub condition: String,
    pub phase: String,
    pub outcome: String,
    pub x: Vec<[f64; 6]>,
    pub u: Vec<[f64; 2]>,
    pub admitted: [u64; 2],
}

impl Trial {
    pub fn success(&self) -> bool {
        self.outcome == "success"
    }
    fn trajectory(&self) -> Trajectory {
        Trajectory {
            trial: i64::from(self.index),
            x: self.x.clone(),
            u: self.u.clone(),
        }
    }
    fn xy(&self) -> Vec<[f64; 2]> {
        self.x.iter().map(|s| [s[0], s[1]]).collect()
    }
}

/// One participant: the introduction and a session per variant.
#[derive(Debug, Clone, Default)]
pub struct Participant {
    pub name: String,
    pub intro: Vec<Trial>,
    pub sessions: BTreeMap<String, Vec<Trial>>,
}

fn col(h: &csv::StringRecord, name: &str, file: &Path) -> Result<usize, String> {
    h.iter()
        .position(|c| c == name)
        .ok_or_else(|| format!("{}: no column `{name}`", file.display()))
}

/// Reads a run folder's `trials.csv` and `steps.csv`.
pub fn read_run(dir: &Path) -> Result<Vec<Trial>, String> {
    let tf = dir.join("trials.csv");
    let mut r = csv::Reader::from_path(&tf).map_err(|e| format!("{}: {e}", tf.display()))?;
    let h = r
        .headers()
        .map_err(|e| format!("{}: {e}", tf.display()))?
        .clone();
    let (ti, tc, tp, to) = (
        col(&h, "trial", &tf)?,
        col(&h, "condition", &tf)?,
        col(&h, "phase", &tf)?,
        col(&h, "outcome", &tf)?,
    );
    let mut trials: BTreeMap<u32, Trial> = BTreeMap::new();
    for (line, rec) in r.records().enumerate() {
        let rec = rec.map_err(|e| format!("{}: {e}", tf.display()))?;
        let index: u32 = rec[ti]
            .parse()
            .map_err(|_| format!("{}: line {}: bad trial index", tf.display(), line + 2))?;
        trials.insert(
            index,
            Trial {
                index,
                condition: rec[tc].to_string(),
                phase: rec[tp].to_string(),
                outcome: rec[to].to_string(),
                ..Trial::default()
            },
        );
    }
    let sf = dir.join("steps.csv");
    let mut r = csv::Reader::from_path(&sf).map_err(|e| format!("{}: {e}", sf.display()))?;
    let h = r
        .headers()
        .map_err(|e| format!("{}: {e}", sf.display()))?
        .clone();
    let names = [
        "trial",
        "x",
        "y",
        "theta",
        "xdot",
        "ydot",
        "thetadot",
        "u1",
        "u2",
        "admitted1",
        "admitted2",
    ];
    let idx: Vec<usize> = names
        .iter()
        .map(|n| col(&h, n, &sf))
        .collect::<Result<_, _>>()?;
    for (line, rec) in r.records().enumerate() {
        let rec = rec.map_err(|e| format!("{}: {e}", sf.display()))?;
        let f = |k: usize| -> Result<f64, String> {
            rec[idx[k]]
                .parse::<f64>()
                .map_err(|_| format!("{}: line {}: bad `{}`", sf.display(), line + 2, names[k]))
        };
        let index = f(0)? as u32;
        let Some(t) = trials.get_mut(&index) else {
            continue;
        };
        t.x.push([f(1)?, f(2)?, f(3)?, f(4)?, f(5)?, f(6)?]);
        t.u.push([f(7)?, f(8)?]);
        t.admitted[0] += u64::from(f(9)? > 0.5);
        t.admitted[1] += u64::from(f(10)? > 0.5);
    }
    Ok(trials.into_values().collect())
}

/// Reads every `participant-*` folder under `root`.
pub fn read_study(root: &Path) -> Result<Vec<Participant>, String> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(root)
        .map_err(|e| format!("cannot read {}: {e}", root.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.is_dir()
                && p.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.starts_with("participant-"))
        })
        .collect();
    dirs.sort();
    if dirs.is_empty() {
        return Err(format!(
            "{} holds no participant-* folders (the layout `mbsc study --out` writes)",
            root.display()
        ));
    }
    let mut out = Vec::new();
    for d in dirs {
        let mut p = Participant {
            name: d.file_name().unwrap_or_default().to_string_lossy().into(),
            ..Participant::default()
        };
        if d.join("intro").is_dir() {
            p.intro = read_run(&d.join("intro"))?;
        }
        for v in VARIANTS {
            if d.join(v).is_dir() {
                p.sessions.insert(v.to_string(), read_run(&d.join(v))?);
            }
        }
        out.push(p);
    }
    Ok(out)
}

fn mean(x: &[f64]) -> f64 {
    if x.is_empty() {
        f64::NAN
    } else {
        x.iter().sum::<f64>() / x.len() as f64
    }
}

fn anova_result(name: &str, groups: &[(String, Vec<f64>)]) -> Option<TestResult> {
    let g: Vec<Vec<f64>> = groups
        .iter()
        .map(|g| g.1.iter().copied().filter(|v| v.is_finite()).collect())
        .collect();
    let (f, d1, d2, p) = stats::anova(&g)?;
    Some(TestResult {
        name: name.into(),
        kind: "anova",
        groups: groups.iter().map(|g| g.0.clone()).collect(),
        means: g.iter().map(|v| mean(v)).collect(),
        statistic: f,
        df: vec![d1, d2],
        p,
        p_holm: None,
    })
}

/// Pairwise t-tests of `groups` (all pairs), Holm-adjusted as one family.
fn pairwise(name: &str, groups: &[(String, Vec<f64>)], paired: bool) -> Vec<TestResult> {
    let mut out = Vec::new();
    for i in 0..groups.len() {
        for j in i + 1..groups.len() {
            let (a, b) = (&groups[i].1, &groups[j].1);
            let r = if paired {
                stats::paired_t_test(a, b)
            } else {
                stats::t_test(a, b)
            };
            if let Some((t, df, p)) = r {
                out.push(TestResult {
                    name: format!("{name}: {} vs {}", groups[i].0, groups[j].0),
                    kind: if paired { "paired-t" } else { "t" },
                    groups: vec![groups[i].0.clone(), groups[j].0.clone()],
                    means: vec![mean(a), mean(b)],
                    statistic: t,
                    df: vec![df],
                    p,
                    p_holm: None,
                });
            }
        }
    }
    let adj = stats::holm(&out.iter().map(|r| r.p).collect::<Vec<_>>());
    for (r, a) in out.iter_mut().zip(adj) {
        r.p_holm = Some(a);
    }
    out
}

/// What the paper found, checked against this data.
#[derive(Debug, Clone, Serialize)]
pub struct Finding {
    pub claim: String,
    pub holds: bool,
    pub numbers: String,
}

#[derive(Serialize)]
struct StatsFile<'a> {
    participants: usize,
    variants: Vec<String>,
    tests: &'a [TestResult],
    findings: &'a [Finding],
    online_success_by_trial: &'a BTreeMap<String, Vec<f64>>,
    hstep: &'a BTreeMap<String, Vec<f64>>,
}

fn fmt_p(p: f64) -> String {
    if p < 1e-4 {
        format!("{p:.1e}")
    } else {
        format!("{p:.4}")
    }
}

/// A group mean: two decimals, or three significant digits when that would show 0.00 (the
/// ergodic metric is of order 1e-3).
fn fmt_mean(m: f64) -> String {
    if m != 0.0 && m.abs() < 0.05 {
        format!("{m:.2e}")
    } else {
        format!("{m:.2}")
    }
}

fn test_line(r: &TestResult) -> String {
    let stat = if r.kind == "anova" {
        format!("F({:.0}, {:.0}) = {:.2}", r.df[0], r.df[1], r.statistic)
    } else {
        format!("t({:.0}) = {:.2}", r.df[0], r.statistic)
    };
    let holm = r
        .p_holm
        .map(|p| format!(", Holm p = {} {}", fmt_p(p), stats::stars(p)))
        .unwrap_or_default();
    let means = r
        .groups
        .iter()
        .zip(&r.means)
        .map(|(g, m)| format!("{g} {}", fmt_mean(*m)))
        .collect::<Vec<_>>()
        .join(", ");
    format!(
        "| {} | {stat}, p = {}{holm} | {means} |",
        r.name,
        fmt_p(r.p)
    )
}

/// `mbsc report --in DIR --out DIR2`.
pub fn run(input: &Path, out: &Path) -> Result<(), String> {
    if out.exists() {
        return Err(format!(
            "{} already exists; a report is never written over an older one",
            out.display()
        ));
    }
    let people = read_study(input)?;
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let variants: Vec<String> = VARIANTS
        .iter()
        .filter(|v| people.iter().any(|p| p.sessions.contains_key(**v)))
        .map(|v| v.to_string())
        .collect();
    if variants.is_empty() {
        return Err(format!(
            "{}: no participant has a `nonlinear/` or `linear/` session",
            input.display()
        ));
    }
    let mut tests: Vec<TestResult> = Vec::new();
    let mut findings: Vec<Finding> = Vec::new();
    let mut md = String::new();
    let erg = ErgodicMetric::new(Ergodic::default());
    let bounds = (Ergodic::default().lo, Ergodic::default().hi);
    let mut online_curves = BTreeMap::new();
    let mut improvement: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    let _ = writeln!(
        md,
        "# Study report\n\n{} participants from `{}`; variants: {}.\n",
        people.len(),
        input.display(),
        variants.join(", ")
    );
    for v in &variants {
        let sessions: Vec<(&Participant, &Vec<Trial>)> = people
            .iter()
            .filter_map(|p| p.sessions.get(v).map(|s| (p, s)))
            .collect();
        let _ = writeln!(md, "## Variant: {v}\n");
        // Success per participant and condition.
        let success: Vec<(String, Vec<f64>)> = OFFLINE
            .iter()
            .map(|c| {
                (
                    c.to_string(),
                    sessions
                        .iter()
                        .map(|(_, s)| {
                            s.iter()
                                .filter(|t| {
                                    t.condition == *c && t.phase.starts_with("block") && t.success()
                                })
                                .count() as f64
                        })
                        .collect(),
                )
            })
            .collect();
        let _ = writeln!(
            md,
            "### Success (successful trials of 10, per participant)\n\n| condition | mean | min | max |\n| --- | --- | --- | --- |"
        );
        for (c, s) in &success {
            let (lo, hi) = s
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                    (a.min(x), b.max(x))
                });
            let _ = writeln!(md, "| {c} | {:.2} | {lo} | {hi} |", mean(s));
        }
        let online: Vec<f64> = sessions
            .iter()
            .map(|(_, s)| {
                s.iter()
                    .filter(|t| t.phase == "online" && t.success())
                    .count() as f64
            })
            .collect();
        let _ = writeln!(md, "| online (of 15) | {:.2} | | |\n", mean(&online));
        let an = anova_result(&format!("{v}: success by condition"), &success);
        let mut brackets = Vec::new();
        let mut pairs = Vec::new();
        let _ = writeln!(md, "| test | result | means |\n| --- | --- | --- |");
        if let Some(a) = an.clone() {
            let _ = writeln!(md, "{}", test_line(&a));
            if a.p < 0.05 {
                pairs = pairwise(&format!("{v}: success"), &success, false);
                for r in &pairs {
                    let _ = writeln!(md, "{}", test_line(r));
                    let (i, j) = (
                        OFFLINE.iter().position(|c| *c == r.groups[0]).unwrap_or(0),
                        OFFLINE.iter().position(|c| *c == r.groups[1]).unwrap_or(0),
                    );
                    if let Some(p) = r.p_holm.filter(|p| *p < 0.05) {
                        brackets.push((i, j, stats::stars(p).to_string()));
                    }
                }
            }
            tests.push(a);
            tests.extend(pairs.iter().cloned());
        }
        let _ = writeln!(md);
        // The paper's findings on success.
        if v == "nonlinear" || variants.len() == 1 {
            let uo = &success[0].1;
            for (c, s) in success.iter().skip(1) {
                let p = pairs
                    .iter()
                    .find(|r| r.groups == ["user-only", c.as_str()])
                    .and_then(|r| r.p_holm);
                let holds = p.is_some_and(|p| p < 0.01) && mean(s) > mean(uo);
                findings.push(Finding {
                    claim: format!("{c} beats User Only on success with p < 0.01 ({v})"),
                    holds,
                    numbers: format!(
                        "means {:.2} vs {:.2}; ANOVA p = {}; Holm p = {}",
                        mean(s),
                        mean(uo),
                        an.as_ref().map_or("n/a".into(), |a| fmt_p(a.p)),
                        p.map_or("not tested (ANOVA not significant)".into(), fmt_p)
                    ),
                });
            }
            let among: Vec<&TestResult> = pairs
                .iter()
                .filter(|r| r.groups.iter().all(|g| g != "user-only"))
                .collect();
            let none_sig = among.iter().all(|r| r.p_holm.is_none_or(|p| p >= 0.05));
            findings.push(Finding {
                claim: format!(
                    "no significant difference among Individual, General and Expert ({v})"
                ),
                holds: none_sig,
                numbers: if among.is_empty() {
                    "pairwise tests not run (ANOVA not significant)".into()
                } else {
                    among
                        .iter()
                        .map(|r| format!("{}: Holm p {}", r.name, fmt_p(r.p_holm.unwrap_or(1.0))))
                        .collect::<Vec<_>>()
                        .join("; ")
                },
            });
        }
        let fig = format!("success-{v}.png");
        plots::box_plot(
            &out.join(&fig),
            &format!("Success per participant ({v})"),
            "successful trials of 10",
            &success,
            &brackets,
        )?;
        let _ = writeln!(md, "![success]({fig})\n");
        // Trajectories.
        let mut panels = Vec::new();
        for ok in [true, false] {
            for c in OFFLINE.iter().chain(std::iter::once(&"online")) {
                let trajs: Vec<Vec<[f64; 2]>> = sessions
                    .iter()
                    .flat_map(|(_, s)| {
                        s.iter()
                            .filter(|t| t.condition == *c && t.success() == ok)
                            .map(Trial::xy)
                    })
                    .collect();
                panels.push((
                    format!("{c}, {}", if ok { "success" } else { "failure" }),
                    trajs,
                ));
            }
        }
        let fig = format!("trajectories-{v}.png");
        plots::trajectories(
            &out.join(&fig),
            &format!("Trajectories ({v}; goal-relative x, y in m)"),
            &panels,
            5,
            bounds,
        )?;
        let _ = writeln!(md, "### Trajectories\n\n![trajectories]({fig})\n");
        // Ergodicity.
        let ergo: Vec<(String, Vec<f64>)> = OFFLINE
            .iter()
            .chain(std::iter::once(&"online"))
            .map(|c| {
                (
                    c.to_string(),
                    sessions
                        .iter()
                        .flat_map(|(_, s)| {
                            s.iter()
                                .filter(|t| t.condition == *c && !t.x.is_empty())
                                .map(|t| erg.metric(&t.xy()))
                        })
                        .collect(),
                )
            })
            .collect();
        let _ = writeln!(
            md,
            "### Ergodicity with respect to a Gaussian at the goal\n\nDomain x in [-10, 10] m, y in [-6, 7.33] m (the world, goal-relative); 10 x 10 cosine coefficients; Gaussian sigma 1 m (the goal circle's radius). Lower is closer to the goal distribution.\n\n| test | result | means |\n| --- | --- | --- |"
        );
        if let Some(a) = anova_result(&format!("{v}: ergodic metric by condition"), &ergo) {
            let _ = writeln!(md, "{}\n", test_line(&a));
            tests.push(a);
        }
        let fig = format!("ergodicity-{v}.png");
        plots::box_plot(
            &out.join(&fig),
            &format!("Ergodic metric per trajectory ({v})"),
            "metric",
            &ergo,
            &[],
        )?;
        let _ = writeln!(md, "![ergodicity]({fig})\n");
        // Agreement per thruster by model source.
        let mut agree_groups = Vec::new();
        let _ = writeln!(
            md,
            "### MDA agreement per thruster by model source\n\nShare of a participant's ticks in that condition whose input MDA admitted.\n\n| test | result | means |\n| --- | --- | --- |"
        );
        for (k, thruster) in ["main", "side"].iter().enumerate() {
            let g: Vec<(String, Vec<f64>)> = SHARED
                .iter()
                .map(|c| {
                    let vals = sessions
                        .iter()
                        .filter_map(|(_, s)| {
                            let (adm, n) = s
                                .iter()
                                .filter(|t| t.condition == *c)
                                .fold((0u64, 0usize), |(a, n), t| {
                                    (a + t.admitted[k], n + t.x.len())
                                });
                            (n > 0).then(|| adm as f64 / n as f64)
                        })
                        .collect();
                    (format!("{c} {thruster}"), vals)
                })
                .collect();
            if let Some(a) = anova_result(&format!("{v}: {thruster} agreement by model source"), &g)
            {
                let _ = writeln!(md, "{}", test_line(&a));
                tests.push(a);
            }
            agree_groups.extend(g);
        }
        let fig = format!("agreement-{v}.png");
        plots::box_plot(
            &out.join(&fig),
            &format!("MDA agreement ({v})"),
            "share of ticks admitted",
            &agree_groups,
            &[],
        )?;
        let _ = writeln!(md, "\n![agreement]({fig})\n");
        // Success by trial number.
        let mut curves = Vec::new();
        for c in OFFLINE.iter().chain(std::iter::once(&"online")) {
            let per: Vec<Vec<bool>> = sessions
                .iter()
                .map(|(_, s)| {
                    s.iter()
                        .filter(|t| t.condition == *c)
                        .map(Trial::success)
                        .collect()
                })
                .collect();
            let n = per.iter().map(Vec::len).max().unwrap_or(0);
            let curve: Vec<(f64, f64)> = (0..n)
                .map(|k| {
                    let vals: Vec<f64> = per
                        .iter()
                        .filter_map(|p| p.get(k).map(|&b| f64::from(u8::from(b))))
                        .collect();
                    ((k + 1) as f64, mean(&vals))
                })
                .collect();
            if *c == "online" {
                online_curves.insert(v.clone(), curve.iter().map(|p| p.1).collect::<Vec<f64>>());
            }
            curves.push((c.to_string(), curve));
        }
        let fig = format!("learning-{v}.png");
        plots::lines(
            &out.join(&fig),
            &format!("Success by trial number ({v})"),
            "trial within the condition",
            "share of participants succeeding",
            &curves,
        )?;
        let _ = writeln!(md, "### Success by trial number\n\n![learning]({fig})\n");
        // Online: first and last ten against User Only and the offline conditions.
        let uo_rate: Vec<f64> = success[0].1.iter().map(|s| s / 10.0).collect();
        let offline_rate: Vec<f64> = (0..sessions.len())
            .map(|i| (success[1].1[i] + success[2].1[i] + success[3].1[i]) / 30.0)
            .collect();
        let first: Vec<f64> = sessions
            .iter()
            .map(|(_, s)| {
                mean(
                    &s.iter()
                        .filter(|t| t.phase == "online")
                        .take(10)
                        .map(|t| f64::from(u8::from(t.success())))
                        .collect::<Vec<_>>(),
                )
            })
            .collect();
        let last: Vec<f64> = sessions
            .iter()
            .map(|(_, s)| {
                let o: Vec<f64> = s
                    .iter()
                    .filter(|t| t.phase == "online")
                    .map(|t| f64::from(u8::from(t.success())))
                    .collect();
                mean(&o[o.len().saturating_sub(10)..])
            })
            .collect();
        let _ = writeln!(
            md,
            "Online, share of successes: first ten trials {:.2}, last ten {:.2}; User Only {:.2}; offline Koopman conditions {:.2}.\n\n| test | result | means |\n| --- | --- | --- |",
            mean(&first),
            mean(&last),
            mean(&uo_rate),
            mean(&offline_rate)
        );
        for (name, a, b) in [
            ("online first ten vs user-only", &first, &uo_rate),
            ("online first ten vs offline", &first, &offline_rate),
            ("online last ten vs user-only", &last, &uo_rate),
            ("online last ten vs offline", &last, &offline_rate),
        ] {
            if let Some((t, df, p)) = stats::paired_t_test(a, b) {
                let r = TestResult {
                    name: format!("{v}: {name}"),
                    kind: "paired-t",
                    groups: name.split(" vs ").map(String::from).collect(),
                    means: vec![mean(a), mean(b)],
                    statistic: t,
                    df: vec![df],
                    p,
                    p_holm: None,
                };
                let _ = writeln!(md, "{}", test_line(&r));
                tests.push(r);
            }
        }
        let _ = writeln!(md);
        if v == "nonlinear" || variants.len() == 1 {
            let curve = &online_curves[v];
            let early = mean(&curve[..curve.len().min(3)]);
            let target = mean(&offline_rate);
            // First trial from which a 3-trial window reaches the offline level.
            let reach = (0..curve.len().saturating_sub(2))
                .find(|&k| mean(&curve[k..k + 3]) >= target)
                .map(|k| k + 2);
            findings.push(Finding {
                claim: format!("Online starts near User Only ({v})"),
                holds: (early - mean(&uo_rate)).abs() <= 0.15,
                numbers: format!(
                    "Online trials 1-3: {early:.2}; User Only: {:.2}",
                    mean(&uo_rate)
                ),
            });
            findings.push(Finding {
                claim: format!(
                    "Online reaches the offline conditions by about its seventh trial ({v})"
                ),
                holds: reach.is_some_and(|k| (5..=9).contains(&(k + 1))),
                numbers: match reach {
                    Some(k) => format!(
                        "offline level {target:.2}; the 3-trial mean first reaches it at trial {}",
                        k + 1
                    ),
                    None => format!(
                        "offline level {target:.2}; the 3-trial mean never reaches it in {} trials",
                        curve.len()
                    ),
                },
            });
        }
        improvement.insert(
            v.clone(),
            (0..sessions.len())
                .map(|i| {
                    (success[1].1[i] + success[2].1[i] + success[3].1[i]) / 3.0 - success[0].1[i]
                })
                .collect(),
        );
    }
    // H-step error: each participant's models from its data-collection trials, tested on its
    // User Only block trials.
    let mut hstep: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    for basis in [Basis::Nonlinear, Basis::Linear] {
        let mut sums = vec![Vec::new(); HORIZON];
        for p in &people {
            let train: Vec<Trajectory> = p
                .intro
                .iter()
                .filter(|t| t.phase == "data")
                .map(Trial::trajectory)
                .collect();
            let test: Vec<Trajectory> = p
                .sessions
                .values()
                .next()
                .map(|s| {
                    s.iter()
                        .filter(|t| t.condition == "user-only")
                        .map(Trial::trajectory)
                        .collect()
                })
                .unwrap_or_default();
            if train.is_empty() || test.is_empty() {
                continue;
            }
            let m = fit_trajectories(basis, &train, 0.3);
            let e = horizon_errors(&m, &test, HORIZON, 0.3);
            for (k, r) in e.iter().enumerate() {
                if r.mean.is_finite() {
                    sums[k].push(r.mean);
                }
            }
        }
        hstep.insert(
            basis.as_str().to_string(),
            sums.iter().map(|v| mean(v)).collect(),
        );
    }
    let _ = writeln!(
        md,
        "## H-step prediction error, linear against nonlinear\n\nEach participant's models are fitted on its 10 data-collection trials and tested on its User Only block trials.\n\n| h | nonlinear (m) | linear (m) |\n| --- | --- | --- |"
    );
    for h in [1, 5, 10, 20, 30] {
        let _ = writeln!(
            md,
            "| {h} | {:.2e} | {:.2e} |",
            hstep["nonlinear"][h - 1],
            hstep["linear"][h - 1]
        );
    }
    let series: Vec<(String, Vec<(f64, f64)>)> = hstep
        .iter()
        .map(|(k, v)| {
            (
                k.clone(),
                v.iter()
                    .enumerate()
                    .map(|(i, e)| ((i + 1) as f64, *e))
                    .collect(),
            )
        })
        .collect();
    plots::lines(
        &out.join("hstep.png"),
        "H-step (x, y) prediction error",
        "h (ticks of 1/50 s)",
        "mean error (m)",
        &series,
    )?;
    let _ = writeln!(md, "\n![hstep](hstep.png)\n");
    // Linear against nonlinear MbSC.
    if let (Some(nl), Some(li)) = (improvement.get("nonlinear"), improvement.get("linear")) {
        let _ = writeln!(
            md,
            "## Nonlinear against linear MbSC\n\nImprovement of the mean offline Koopman success over User Only, per participant (successes of 10).\n\n| test | result | means |\n| --- | --- | --- |"
        );
        if let Some((t, df, p)) = stats::paired_t_test(nl, li) {
            let r = TestResult {
                name: "nonlinear vs linear: improvement over User Only".into(),
                kind: "paired-t",
                groups: vec!["nonlinear".into(), "linear".into()],
                means: vec![mean(nl), mean(li)],
                statistic: t,
                df: vec![df],
                p,
                p_holm: None,
            };
            let _ = writeln!(md, "{}\n", test_line(&r));
            findings.push(Finding {
                claim: "nonlinear MbSC helps more than linear MbSC".into(),
                holds: mean(nl) > mean(li),
                numbers: format!(
                    "mean improvement {:.2} vs {:.2} successes of 10; paired t p = {}",
                    mean(nl),
                    mean(li),
                    fmt_p(p)
                ),
            });
            tests.push(r);
        }
        let groups: Vec<(String, Vec<f64>)> = vec![
            ("nonlinear".into(), nl.clone()),
            ("linear".into(), li.clone()),
        ];
        plots::box_plot(
            &out.join("variants.png"),
            "Improvement over User Only",
            "successes of 10",
            &groups,
            &[],
        )?;
        let _ = writeln!(md, "![variants](variants.png)\n");
    }
    // Findings first in the file.
    let mut head = String::from(
        "## What the paper found, and whether this data shows it\n\n| finding | here | numbers |\n| --- | --- | --- |\n",
    );
    for f in &findings {
        let _ = writeln!(
            head,
            "| {} | {} | {} |",
            f.claim,
            if f.holds { "yes" } else { "**no**" },
            f.numbers
        );
    }
    let body = md.replacen("\n\n", &format!("\n\n{head}\n"), 1);
    crate::bookkeeping::log::write_new_file(&out.join("report.md"), &body)?;
    let sf = StatsFile {
        participants: people.len(),
        variants: variants.clone(),
        tests: &tests,
        findings: &findings,
        online_success_by_trial: &online_curves,
        hstep: &hstep,
    };
    crate::bookkeeping::log::write_new_file(
        &out.join("stats.json"),
        &serde_json::to_string_pretty(&sf).map_err(|e| e.to_string())?,
    )?;
    crate::cli::say(&format!(
        "wrote {} (report.md, stats.json, {} figures)\n",
        out.display(),
        std::fs::read_dir(out).map_or(0, |d| d
            .filter(|e| e
                .as_ref()
                .is_ok_and(|e| e.path().extension().is_some_and(|x| x == "png")))
            .count())
    ));
    Ok(())
}
