//! Koopman model files (RON): what `mbsc fit` writes and the conditions load.
use crate::error::{Error, Result};

use super::data::Trajectory;
use super::koopman::{Koopman, fit_trajectories};
use crate::config::Basis;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The file format this build reads and writes.
pub const MODEL_FORMAT_VERSION: u32 = 1;

/// A model file named by what it holds: records (`study.ron`, `power.ron`, `participant.ron`)
/// carry this, not the path, so a study resumes or shards from any checkout or machine that
/// holds the same file.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ModelSource {
    /// The file's name (its folder is information only, printed, never recorded).
    pub file: String,
    /// BLAKE3 of the file's bytes, in hex.
    pub blake3: String,
}

impl ModelSource {
    pub fn of(path: &Path, bytes: &[u8]) -> Self {
        Self {
            file: path.file_name().map_or_else(
                || path.display().to_string(),
                |n| n.to_string_lossy().into_owned(),
            ),
            blake3: crate::config::content_hash(bytes),
        }
    }
}

impl std::fmt::Display for ModelSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} (blake3 {})", self.file, self.blake3)
    }
}

impl ModelSource {
    /// Refuses a run whose expert model is not the one the record at `record` (a `study.ron`,
    /// `power.ron` or `calibrate.ron` already there) names, with both files and hashes.
    /// Nothing to check when there is no record yet, or it names no model.
    pub fn check_recorded(&self, record: &Path, shown: &str) -> Result<()> {
        #[derive(Deserialize)]
        struct Recorded {
            expert_model: ModelSource,
        }
        let Ok(text) = std::fs::read_to_string(record) else {
            return Ok(());
        };
        let Ok(old) = ron::from_str::<Recorded>(&text) else {
            return Ok(());
        };
        if old.expert_model == *self {
            return Ok(());
        }
        Err(Error::config(format!(
            "{} holds runs flown with the expert model {}; this run's is {shown}, {self}. Recorded data is never overwritten: resume with the same model file, or choose a new --out",
            record.parent().unwrap_or(record).display(),
            old.expert_model
        )))
    }
}

/// A learned model: the main model, and for a nonlinear model the linear one fitted on the same
/// data for the near-goal LQR hand-over (SPEC 6).
#[derive(Debug, Clone, PartialEq)]
pub struct LearnedModel {
    pub model: Koopman,
    pub handover: Option<Koopman>,
    /// Seconds per tick of the data (one physics step, 1/50 s).
    pub tick_seconds: f64,
    /// Where the data came from.
    pub source: Vec<String>,
}

/// The file's layout. Matrices are lists of rows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelFile {
    format_version: u32,
    basis: Basis,
    /// The tick the model was learned at, in seconds (one 1/50 s physics step per tick).
    tick_seconds: f64,
    samples: u64,
    source: Vec<String>,
    k: Vec<Vec<f64>>,
    g: Vec<Vec<f64>>,
    a: Vec<Vec<f64>>,
    #[serde(default)]
    handover: Option<HandoverFile>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct HandoverFile {
    samples: u64,
    k: Vec<Vec<f64>>,
    g: Vec<Vec<f64>>,
    a: Vec<Vec<f64>>,
}

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| m.row(i).iter().copied().collect())
        .collect()
}

fn matrix(name: &str, rows: &[Vec<f64>], n: usize) -> Result<DMatrix<f64>> {
    if rows.len() != n {
        return Err(Error::config(format!(
            "`{name}` has {} rows, the basis needs {n}",
            rows.len()
        )));
    }
    for (i, r) in rows.iter().enumerate() {
        if r.len() != n {
            return Err(Error::config(format!(
                "`{name}` row {i} has {} entries, the basis needs {n}",
                r.len()
            )));
        }
        if let Some(j) = r.iter().position(|v| !v.is_finite()) {
            return Err(Error::config(format!(
                "`{name}` entry ({i}, {j}) is not finite"
            )));
        }
    }
    Ok(DMatrix::from_fn(n, n, |i, j| rows[i][j]))
}

impl LearnedModel {
    pub fn new(
        model: Koopman,
        handover: Option<Koopman>,
        tick_seconds: f64,
        source: Vec<String>,
    ) -> Self {
        Self {
            model,
            handover,
            tick_seconds,
            source,
        }
    }

    /// Fits a `basis` model on `data` (skipping reset jumps); a nonlinear model carries the
    /// linear model of the same data for the near-goal hand-over.
    pub fn fit(
        basis: Basis,
        data: &[Trajectory],
        reset_jump: f64,
        tick_seconds: f64,
        source: Vec<String>,
    ) -> Self {
        let model = fit_trajectories(basis, data, reset_jump);
        let handover =
            (basis == Basis::Nonlinear).then(|| fit_trajectories(Basis::Linear, data, reset_jump));
        Self::new(model, handover, tick_seconds, source)
    }

    pub fn to_ron_string(&self) -> String {
        let f = ModelFile {
            format_version: MODEL_FORMAT_VERSION,
            basis: self.model.basis,
            tick_seconds: self.tick_seconds,
            samples: self.model.samples,
            source: self.source.clone(),
            k: rows(&self.model.k),
            g: rows(&self.model.g),
            a: rows(&self.model.a),
            handover: self.handover.as_ref().map(|h| HandoverFile {
                samples: h.samples,
                k: rows(&h.k),
                g: rows(&h.g),
                a: rows(&h.a),
            }),
        };
        ron::ser::to_string_pretty(&f, ron::ser::PrettyConfig::default().struct_names(false))
            .expect("a model always serialises")
    }

    /// Parses and checks a model: version, shapes for the basis, finite entries.
    pub fn from_ron_str(text: &str, origin: &str) -> Result<Self> {
        let f: ModelFile = ron::Options::default()
            .from_str(text)
            .map_err(|e| Error::parse(origin, format!("not a model file: {e}")))?;
        let err = |e: Error| e.context(origin);
        if f.format_version != MODEL_FORMAT_VERSION {
            return Err(err(Error::config(format!(
                "format_version {} is not the supported {MODEL_FORMAT_VERSION}",
                f.format_version
            ))));
        }
        if !(f.tick_seconds.is_finite() && f.tick_seconds > 0.0) {
            return Err(err(Error::config(format!(
                "`tick_seconds` must be > 0 (got {})",
                f.tick_seconds
            ))));
        }
        let n = f.basis.len();
        let mut model = Koopman::new(f.basis);
        model.k = matrix("k", &f.k, n).map_err(err)?;
        model.g = matrix("g", &f.g, n).map_err(err)?;
        model.a = matrix("a", &f.a, n).map_err(err)?;
        model.samples = f.samples;
        let handover = match f.handover {
            None => None,
            Some(h) => {
                let n = Basis::Linear.len();
                let mut m = Koopman::new(Basis::Linear);
                m.k = matrix("handover.k", &h.k, n).map_err(err)?;
                m.g = matrix("handover.g", &h.g, n).map_err(err)?;
                m.a = matrix("handover.a", &h.a, n).map_err(err)?;
                m.samples = h.samples;
                Some(m)
            }
        };
        Ok(Self {
            model,
            handover,
            tick_seconds: f.tick_seconds,
            source: f.source,
        })
    }

    pub fn load(path: &Path) -> Result<Self> {
        Ok(Self::load_with_source(path)?.0)
    }

    /// [`Self::load`], with the file's [`ModelSource`].
    pub fn load_with_source(path: &Path) -> Result<(Self, ModelSource)> {
        let text = std::fs::read_to_string(path).map_err(Error::io("read model", path))?;
        let m = Self::from_ron_str(&text, &path.display().to_string())?;
        Ok((m, ModelSource::of(path, text.as_bytes())))
    }

    /// [`Self::load`], refusing a model learned at another tick length than `dt`.
    pub fn load_for_tick(path: &Path, dt: f64) -> Result<Self> {
        let m = Self::load(path)?;
        m.check_tick(dt, &path.display().to_string())?;
        Ok(m)
    }

    /// Refuses a model learned at another tick length than the scene's physics step.
    pub fn check_tick(&self, dt: f64, origin: &str) -> Result<()> {
        if (self.tick_seconds - dt).abs() > 1e-9 {
            return Err(Error::config(format!(
                "{origin}: the model was learned at {} s per tick, the scene steps {dt} s per tick",
                self.tick_seconds
            )));
        }
        Ok(())
    }

    /// Refuses a model of another basis than the variant needs.
    pub fn check_basis(&self, basis: Basis, origin: &str) -> Result<()> {
        if self.model.basis != basis {
            return Err(Error::config(format!(
                "{origin}: a {} model, but the variant needs a {basis} one",
                self.model.basis
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> LearnedModel {
        let mut m = Koopman::new(Basis::Linear);
        let psi = Basis::Linear.psi(&[1.0, 2.0, 0.1, 0.0, -1.0, 0.0], &[0.5, -0.5]);
        m.accumulate(&psi, &psi);
        m.fit();
        LearnedModel::new(m.clone(), None, 0.02, vec!["mem".into()])
    }

    #[test]
    fn round_trips() {
        let m = sample();
        let back = LearnedModel::from_ron_str(&m.to_ron_string(), "mem").unwrap();
        assert_eq!(back, m);
    }

    fn file_of(m: &LearnedModel) -> ModelFile {
        ron::from_str(&m.to_ron_string()).unwrap()
    }

    fn text_of(f: &ModelFile) -> String {
        ron::ser::to_string(f).unwrap()
    }

    #[test]
    fn corrupt_or_mismatched_files_are_refused() {
        let m = sample();
        // Not RON at all, or an unknown field.
        assert!(
            LearnedModel::from_ron_str("{{{", "m.ron")
                .unwrap_err()
                .to_string()
                .contains("not a model file")
        );
        let extra = m
            .to_ron_string()
            .replacen("samples:", "colour: 3, samples:", 1);
        assert!(
            LearnedModel::from_ron_str(&extra, "m.ron")
                .unwrap_err()
                .to_string()
                .contains("colour")
        );
        // A nonlinear basis needs 25 x 25 matrices.
        let mut f = file_of(&m);
        f.basis = Basis::Nonlinear;
        let e = LearnedModel::from_ron_str(&text_of(&f), "m.ron").unwrap_err();
        assert!(
            e.to_string().contains("`k` has 9 rows, the basis needs 25"),
            "{e}"
        );
        // A short row.
        let mut f = file_of(&m);
        f.g[3].pop();
        let e = LearnedModel::from_ron_str(&text_of(&f), "m.ron").unwrap_err();
        assert!(e.to_string().contains("`g` row 3 has 8 entries"), "{e}");
        // A non-finite entry.
        let mut f = file_of(&m);
        f.a[2][5] = f64::NAN;
        let e = LearnedModel::from_ron_str(&text_of(&f), "m.ron").unwrap_err();
        assert!(
            e.to_string().contains("`a` entry (2, 5) is not finite"),
            "{e}"
        );
        // A wrong version.
        let mut f = file_of(&m);
        f.format_version = 7;
        assert!(
            LearnedModel::from_ron_str(&text_of(&f), "m.ron")
                .unwrap_err()
                .to_string()
                .contains("format_version 7")
        );
        // A tick mismatch and a basis mismatch.
        assert!(
            m.check_tick(0.1, "m.ron")
                .unwrap_err()
                .to_string()
                .contains("0.02 s per tick")
        );
        assert!(m.check_basis(Basis::Nonlinear, "m.ron").is_err());
    }
}
