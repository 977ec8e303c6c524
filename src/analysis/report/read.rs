//! Reading a study folder: `participant-*/{intro, nonlinear, linear}/{trials.csv, steps.csv}`.

use crate::learning::data::Trajectory;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The variants a participant folder may hold, in the report's order.
pub const VARIANTS: [&str; 2] = ["nonlinear", "linear"];

/// One recorded trial: its row of `trials.csv` and its rows of `steps.csv`.
#[derive(Debug, Clone, Default)]
pub struct Trial {
    pub index: u32,
    pub condition: String,
    pub phase: String,
    pub outcome: String,
    /// The MDA rule the trial was flown under (empty in logs older than the column).
    pub mda_rule: String,
    pub x: Vec<[f64; 6]>,
    pub u: Vec<[f64; 2]>,
    pub admitted: [u64; 2],
}

impl Trial {
    pub fn success(&self) -> bool {
        self.outcome == "success"
    }

    /// The trial as learning data.
    pub fn trajectory(&self) -> Trajectory {
        Trajectory {
            trial: i64::from(self.index),
            x: self.x.clone(),
            u: self.u.clone(),
        }
    }

    /// The goal-relative (x, y) path.
    pub fn xy(&self) -> Vec<[f64; 2]> {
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

/// Reads `trials.csv` of a run folder: one [`Trial`] per row, without steps.
fn read_trials(dir: &Path) -> Result<BTreeMap<u32, Trial>, String> {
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
    let tr = h.iter().position(|c| c == "mda_rule");
    let mut trials = BTreeMap::new();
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
                mda_rule: tr.map_or_else(String::new, |i| rec[i].to_string()),
                ..Trial::default()
            },
        );
    }
    Ok(trials)
}

/// Reads a run folder's `trials.csv` and `steps.csv`.
pub fn read_run(dir: &Path) -> Result<Vec<Trial>, String> {
    let mut trials = read_trials(dir)?;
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

/// The MDA rules the study's trials under an autonomy were flown with, each once, sorted.
pub fn rules_used(people: &[Participant]) -> Vec<String> {
    let mut rules: Vec<String> = people
        .iter()
        .flat_map(|p| p.sessions.values().flatten())
        .filter(|t| t.condition != "user-only")
        .map(|t| {
            if t.mda_rule.is_empty() {
                "unrecorded".to_string()
            } else {
                t.mda_rule.clone()
            }
        })
        .collect();
    rules.sort();
    rules.dedup();
    rules
}
