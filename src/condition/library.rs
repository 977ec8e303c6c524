//! The offline conditions' models: which model file each of Individual, General and Expert uses.

use super::Condition;
use crate::autonomy::planner::{Planner, Variant};
use crate::config::SceneConfig;
use crate::learning::basis::Basis;
use crate::learning::model_file::LearnedModel;
use bevy::prelude::Resource;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Where the shipped models live, relative to the working directory (or, when the working
/// directory has none, to the source tree the program was built from).
pub const MODELS_DIR: &str = "assets/models";

/// The shipped models' folder (see [`crate::asset_path`]).
pub fn models_dir() -> PathBuf {
    crate::asset_path(MODELS_DIR)
}

/// Models by condition, each with where it came from.
#[derive(Resource, Debug, Clone, Default, PartialEq)]
pub struct ModelLibrary {
    models: BTreeMap<Condition, (LearnedModel, String)>,
}

impl ModelLibrary {
    pub fn insert(&mut self, condition: Condition, model: LearnedModel, origin: impl Into<String>) {
        self.models.insert(condition, (model, origin.into()));
    }

    pub fn get(&self, condition: Condition) -> Option<&LearnedModel> {
        self.models.get(&condition).map(|(m, _)| m)
    }

    pub fn origin(&self, condition: Condition) -> Option<&str> {
        self.models.get(&condition).map(|(_, o)| o.as_str())
    }

    /// Loads `path` for `condition`, refusing a file that is corrupt or learned at another tick.
    pub fn load(
        &mut self,
        condition: Condition,
        path: &Path,
        scene: &SceneConfig,
    ) -> Result<(), String> {
        let m = LearnedModel::load_for_tick(path, scene.physics.dt)?;
        self.insert(condition, m, path.display().to_string());
        Ok(())
    }

    /// The shipped model file of `condition` (`assets/models/general.ron`, `expert.ron`).
    pub fn shipped_path(condition: Condition) -> Option<PathBuf> {
        matches!(condition, Condition::General | Condition::Expert)
            .then(|| models_dir().join(format!("{}.ron", condition.as_str())))
    }

    /// The shipped models, those whose files exist.
    pub fn shipped(scene: &SceneConfig) -> Result<Self, String> {
        Self::default().with_shipped(scene)
    }

    /// Adds the shipped model of every condition that has none yet (and whose file exists).
    pub fn with_shipped(mut self, scene: &SceneConfig) -> Result<Self, String> {
        for c in [Condition::Expert, Condition::General] {
            if let Some(p) = Self::shipped_path(c).filter(|p| p.exists() && self.get(c).is_none()) {
                self.load(c, &p, scene)?;
            }
        }
        Ok(self)
    }

    /// A planner for `condition` under `variant`. The linear variant takes a linear model, or
    /// the linear hand-over model a nonlinear file carries.
    pub fn planner_for(
        &self,
        condition: Condition,
        variant: Variant,
        scene: &SceneConfig,
    ) -> Result<Planner, String> {
        let Some((m, origin)) = self.models.get(&condition) else {
            return Err(format!(
                "{} needs a model and none is loaded",
                condition.label()
            ));
        };
        m.check_tick(scene.physics.dt, origin)?;
        let (model, handover) = match (variant, m.model.basis) {
            (Variant::Nonlinear, Basis::Nonlinear) => (&m.model, m.handover.as_ref()),
            (Variant::Linear, Basis::Linear) => (&m.model, None),
            (Variant::Linear, Basis::Nonlinear) => match &m.handover {
                Some(h) => (h, None),
                None => {
                    return Err(format!(
                        "{origin}: the linear variant needs a linear model; this nonlinear file has none"
                    ));
                }
            },
            (Variant::Nonlinear, Basis::Linear) => {
                return Err(format!(
                    "{origin}: the nonlinear variant needs a nonlinear model; this file is linear"
                ));
            }
        };
        Ok(super::planner_on(scene, variant, model, handover))
    }
}
