//! The offline conditions' models: which model file each of Individual, General and Expert uses.
use crate::error::{Error, Result};

use super::Condition;
use crate::autonomy::planner::Planner;
use crate::config::Basis;
use crate::config::Named;
use crate::config::SceneConfig;
use crate::config::Variant;
use crate::learning::model_file::{LearnedModel, ModelSource};
use bevy::prelude::Component;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Where a working folder's own shipped models live: `assets/models/general.ron` and
/// `expert.ron` there win over the copies built into the binary.
pub const MODELS_DIR: &str = "assets/models";

/// The shipped models as they were when this binary was built, so that it stands alone (an
/// installed or copied binary, an empty working folder).
const BUILT_IN: [(Condition, &str); 2] = [
    (
        Condition::General,
        include_str!("../../assets/models/general.ron"),
    ),
    (
        Condition::Expert,
        include_str!("../../assets/models/expert.ron"),
    ),
];

/// A shipped model: the working folder's file if there is one, else the built-in copy.
pub struct ShippedModel {
    pub model: LearnedModel,
    /// Where it was read, for people: a path, or "built-in assets/models/expert.ron".
    pub shown: String,
    pub source: ModelSource,
}

/// A model in the library: where it came from, for people and for records.
#[derive(Debug, Clone, PartialEq)]
struct Entry {
    model: LearnedModel,
    origin: String,
    source: Option<ModelSource>,
}

/// Models by condition, each with where it came from.
#[derive(Component, Debug, Clone, Default, PartialEq)]
pub struct ModelLibrary {
    models: BTreeMap<Condition, Entry>,
}

impl ModelLibrary {
    /// A model learned in this run (no file behind it yet).
    pub fn insert(&mut self, condition: Condition, model: LearnedModel, origin: impl Into<String>) {
        let origin = origin.into();
        self.models.insert(
            condition,
            Entry {
                model,
                origin,
                source: None,
            },
        );
    }

    /// A model read from a file, named by its content.
    pub fn insert_file(
        &mut self,
        condition: Condition,
        model: LearnedModel,
        origin: impl Into<String>,
        source: ModelSource,
    ) {
        self.models.insert(
            condition,
            Entry {
                model,
                origin: origin.into(),
                source: Some(source),
            },
        );
    }

    pub fn get(&self, condition: Condition) -> Option<&LearnedModel> {
        self.models.get(&condition).map(|e| &e.model)
    }

    pub fn origin(&self, condition: Condition) -> Option<&str> {
        self.models.get(&condition).map(|e| e.origin.as_str())
    }

    /// The content name of `condition`'s model, when it was read from a file.
    pub fn source(&self, condition: Condition) -> Option<&ModelSource> {
        self.models.get(&condition).and_then(|e| e.source.as_ref())
    }

    /// Loads `path` for `condition`, refusing a file that is corrupt or learned at another tick.
    pub fn load(&mut self, condition: Condition, path: &Path, scene: &SceneConfig) -> Result<()> {
        let (m, source) = LearnedModel::load_with_source(path)?;
        m.check_tick(scene.physics.dt, &path.display().to_string())?;
        self.insert_file(condition, m, path.display().to_string(), source);
        Ok(())
    }

    /// The working folder's own copy of `condition`'s shipped model
    /// (`assets/models/general.ron`, `expert.ron`), whether or not it exists.
    pub fn shipped_path(condition: Condition) -> Option<PathBuf> {
        matches!(condition, Condition::General | Condition::Expert)
            .then(|| Path::new(MODELS_DIR).join(format!("{}.ron", condition.as_str())))
    }

    /// `condition`'s shipped model: the working folder's `assets/models/` file if it exists,
    /// else the copy built into the binary. `None` for a condition that ships none.
    pub fn shipped_model(
        condition: Condition,
        scene: &SceneConfig,
    ) -> Option<Result<ShippedModel>> {
        let path = Self::shipped_path(condition)?;
        let read = || -> Result<ShippedModel> {
            let (model, source, shown) = if path.exists() {
                let (m, s) = LearnedModel::load_with_source(&path)?;
                (m, s, path.display().to_string())
            } else {
                let (_, text) =
                    BUILT_IN
                        .iter()
                        .find(|(c, _)| *c == condition)
                        .ok_or_else(|| {
                            Error::config(format!("no built-in model for {}", condition.as_str()))
                        })?;
                let shown = format!("built-in {}", path.display());
                let m = LearnedModel::from_ron_str(text, &shown)?;
                (m, ModelSource::of(&path, text.as_bytes()), shown)
            };
            model.check_tick(scene.physics.dt, &shown)?;
            Ok(ShippedModel {
                model,
                shown,
                source,
            })
        };
        Some(read())
    }

    /// The shipped models.
    pub fn shipped(scene: &SceneConfig) -> Result<Self> {
        Self::default().with_shipped(scene)
    }

    /// Adds the shipped model of every condition that has none yet.
    pub fn with_shipped(mut self, scene: &SceneConfig) -> Result<Self> {
        for c in [Condition::Expert, Condition::General] {
            if self.get(c).is_some() {
                continue;
            }
            if let Some(s) = Self::shipped_model(c, scene) {
                let s = s?;
                self.insert_file(c, s.model, s.shown, s.source);
            }
        }
        Ok(self)
    }

    /// A planner for `condition` under `variant`. The linear variant takes a linear model, or
    /// the linear hand-over model a nonlinear file carries.
    pub(crate) fn planner_for(
        &self,
        condition: Condition,
        variant: Variant,
        scene: &SceneConfig,
    ) -> Result<Planner> {
        let Some(Entry {
            model: m, origin, ..
        }) = self.models.get(&condition)
        else {
            return Err(Error::config(format!(
                "{} needs a model and none is loaded",
                condition.label()
            )));
        };
        m.check_tick(scene.physics.dt, origin)?;
        let (model, handover) = match (variant, m.model.basis) {
            (Variant::Nonlinear, Basis::Nonlinear) => (&m.model, m.handover.as_ref()),
            (Variant::Linear, Basis::Linear) => (&m.model, None),
            (Variant::Linear, Basis::Nonlinear) => match &m.handover {
                Some(h) => (h, None),
                None => {
                    return Err(Error::config(format!(
                        "{origin}: the linear variant needs a linear model; this nonlinear file has none"
                    )));
                }
            },
            (Variant::Nonlinear, Basis::Linear) => {
                return Err(Error::config(format!(
                    "{origin}: the nonlinear variant needs a nonlinear model; this file is linear"
                )));
            }
        };
        Ok(super::planner_on(scene, variant, model, handover))
    }
}
