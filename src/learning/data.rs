//! Flight data in SPEC section 10's trajectory CSV: `trial,step,x,y,theta,xdot,ydot,thetadot,u1,u2`
//! (more columns may follow), one row per tick.
use crate::error::{Error, Result};

use crate::config::Basis;
use crate::config::learning::NS;
use std::path::Path;

/// The first columns every trajectory file must have, in this order.
pub const TRAJECTORY_COLUMNS: [&str; 10] = [
    "trial", "step", "x", "y", "theta", "xdot", "ydot", "thetadot", "u1", "u2",
];

/// SPEC 10's columns of one row (a file may have more; they are not read here).
#[derive(Debug, serde::Deserialize)]
struct TrajectoryRow {
    trial: i64,
    x: f64,
    y: f64,
    theta: f64,
    xdot: f64,
    ydot: f64,
    thetadot: f64,
    u1: f64,
    u2: f64,
}

/// A row that did not parse: its line and the column.
fn row_error(origin: &str, line: usize, header: &csv::StringRecord, e: &csv::Error) -> String {
    if let csv::ErrorKind::Deserialize { err, .. } = e.kind()
        && let Some(field) = err.field()
    {
        let name = header.get(field as usize).unwrap_or("?");
        return if name == "trial" {
            format!("{origin}: line {line}: `trial` is not an integer")
        } else {
            format!(
                "{origin}: line {line}: column `{name}` is not a number: {}",
                err.kind()
            )
        };
    }
    format!("{origin}: line {line}: {e}")
}

/// One trial's states and human inputs, tick by tick.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    pub trial: i64,
    pub x: Vec<[f64; NS]>,
    pub u: Vec<[f64; 2]>,
}

impl Trajectory {
    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
}

/// Reads a trajectory CSV; rows of one trial must be consecutive. Errors name the file and row.
pub fn read_trajectories(path: &Path) -> Result<Vec<Trajectory>> {
    let file = std::fs::File::open(path).map_err(Error::io("read", path))?;
    read_trajectories_from(file, &path.display().to_string())
}

/// As [`read_trajectories`], from any reader; `origin` names it in messages.
pub fn read_trajectories_from(reader: impl std::io::Read, origin: &str) -> Result<Vec<Trajectory>> {
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_reader(reader);
    let header = rdr.headers().map_err(|e| Error::parse(origin, e))?.clone();
    let got: Vec<&str> = header.iter().take(TRAJECTORY_COLUMNS.len()).collect();
    if got != TRAJECTORY_COLUMNS {
        return Err(Error::config(format!(
            "{origin}: the header must start with `{}` (SPEC section 10), found `{}`",
            TRAJECTORY_COLUMNS.join(","),
            header.iter().collect::<Vec<_>>().join(",")
        )));
    }
    let mut out: Vec<Trajectory> = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for (row, rec) in rdr.deserialize::<TrajectoryRow>().enumerate() {
        let line = row + 2;
        let r = rec.map_err(|e| Error::refused(row_error(origin, line, &header, &e)))?;
        let (trial, x, u) = (
            r.trial,
            [r.x, r.y, r.theta, r.xdot, r.ydot, r.thetadot],
            [r.u1, r.u2],
        );
        if let Some(i) = x.iter().chain(&u).position(|v| !v.is_finite()) {
            return Err(Error::config(format!(
                "{origin}: line {line}: column `{}` is not finite",
                TRAJECTORY_COLUMNS[2 + i]
            )));
        }
        match out.last_mut() {
            Some(t) if t.trial == trial => {
                t.x.push(x);
                t.u.push(u);
            }
            _ => {
                if !seen.insert(trial) {
                    return Err(Error::config(format!(
                        "{origin}: line {line}: rows of trial {trial} are not consecutive"
                    )));
                }
                out.push(Trajectory {
                    trial,
                    x: vec![x],
                    u: vec![u],
                });
            }
        }
    }
    if out.is_empty() {
        return Err(Error::config(format!("{origin}: no data rows")));
    }
    Ok(out)
}

/// SPEC 5's reset filter: a transition whose `|dx1| + |dx2| >= jump` metres is a reset.
pub fn is_reset(x: &[f64; NS], next: &[f64; NS], jump: f64) -> bool {
    (next[0] - x[0]).abs() + (next[1] - x[1]).abs() >= jump
}

/// Calls `f(psi_t, psi_{t+1})` for every transition inside each trajectory, skipping resets.
/// Returns the number of transitions used.
pub fn for_each_transition(
    basis: Basis,
    data: &[Trajectory],
    jump: f64,
    mut f: impl FnMut(&[f64], &[f64]),
) -> usize {
    let n = basis.len();
    let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
    let mut used = 0;
    for tr in data {
        for t in 0..tr.len().saturating_sub(1) {
            if is_reset(&tr.x[t], &tr.x[t + 1], jump) {
                continue;
            }
            basis.eval(&tr.x[t], &tr.u[t], &mut a);
            basis.eval(&tr.x[t + 1], &tr.u[t + 1], &mut b);
            f(&a, &b);
            used += 1;
        }
    }
    used
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_trials_and_refuses_bad_rows() {
        let text = "trial,step,x,y,theta,xdot,ydot,thetadot,u1,u2,extra\n0,0,1,2,0,0,0,0,0.5,0,a\n0,1,1,2.01,0,0,0,0,0.5,0,b\n1,0,5,5,0,0,0,0,0,0,c\n";
        let t = read_trajectories_from(text.as_bytes(), "mem").unwrap();
        assert_eq!(t.len(), 2);
        assert_eq!(t[0].len(), 2);
        assert_eq!(t[1].x[0][0], 5.0);
        let err = read_trajectories_from("a,b\n1,2\n".as_bytes(), "mem").unwrap_err();
        assert!(err.to_string().contains("header"), "{err}");
        let err = read_trajectories_from(
            "trial,step,x,y,theta,xdot,ydot,thetadot,u1,u2\n0,0,1,zz,0,0,0,0,0,0\n".as_bytes(),
            "mem",
        )
        .unwrap_err();
        assert!(
            err.to_string().contains("line 2") && err.to_string().contains("`y`"),
            "{err}"
        );
        let text = "trial,step,x,y,theta,xdot,ydot,thetadot,u1,u2\n0,0,1,2,0,0,0,0,0,0\n1,0,1,2,0,0,0,0,0,0\n0,1,1,2,0,0,0,0,0,0\n";
        assert!(
            read_trajectories_from(text.as_bytes(), "mem")
                .unwrap_err()
                .to_string()
                .contains("consecutive")
        );
    }

    #[test]
    fn reset_jumps_are_skipped() {
        let tr = Trajectory {
            trial: 0,
            x: vec![
                [0.0; 6],
                [0.1, 0.1, 0.0, 0.0, 0.0, 0.0],
                [5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            ],
            u: vec![[0.0; 2]; 3],
        };
        assert_eq!(for_each_transition(Basis::Linear, &[tr], 0.3, |_, _| {}), 1);
    }
}
