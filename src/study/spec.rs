//! What a study is: the settings every study of a command shares ([`StudySetup`]), and one
//! study built whole from them ([`StudySpec`]): its size, seed and run folder. `mbsc study`
//! builds one from its arguments; `mbsc compare` one for its participants; `mbsc power` and
//! `mbsc calibrate` one per replicate, each into its own work folder.
use crate::error::Result;

use super::batch::{Batching, DEFAULT_BATCH, Packing};
use crate::condition::library::ModelLibrary;
use crate::config::{Condition, SceneConfig, Variant};
use crate::experiment::RunTarget;
use crate::learning::model_file::{LearnedModel, ModelSource};

/// A study trial has no time limit, as the authors' code ran it (`shared/PEOPLE.md`); this
/// safety cap (2 minutes of simulated time, 10 minutes of the participant's) ends a trial as
/// `timeout` unless the scene sets its own limit, so a simulated pilot that hovers just outside
/// the goal cannot stall a study. The report counts the trials that reach it.
pub const STUDY_TIMEOUT_TICKS: u32 = 6000;

/// The Expert model of a study: the model, where it was read (for people; never recorded:
/// paths differ by machine), and its content, as the records name it.
#[derive(Debug, Clone)]
pub struct ExpertModel {
    pub model: LearnedModel,
    pub origin: String,
    pub source: ModelSource,
}

/// The settings every study of one command shares: the scene (its protocol checked), the
/// variants, the Expert model, the threads, the landers flown per App and whether to draw
/// progress.
#[derive(Debug, Clone)]
pub struct StudySetup {
    scene: SceneConfig,
    pub variants: Vec<Variant>,
    pub expert: ExpertModel,
    pub threads: usize,
    /// Sessions flown at once in one App, each a lander of its own ([`super::batch`]); no byte
    /// of the output depends on it.
    pub batch: usize,
    pub packing: Packing,
    pub progress: bool,
}

impl StudySetup {
    /// The setup, or why the scene's protocol cannot be run.
    pub fn new(
        scene: SceneConfig,
        variants: Vec<Variant>,
        expert: ExpertModel,
        threads: usize,
        progress: bool,
    ) -> Result<Self> {
        scene.protocol.validate()?;
        Ok(Self {
            scene,
            variants,
            expert,
            threads: threads.max(1),
            batch: DEFAULT_BATCH,
            packing: Packing::default(),
            progress,
        })
    }

    /// How this setup's sessions are packed into Apps and threads.
    pub fn batching(&self) -> Batching {
        Batching {
            batch: self.batch.max(1),
            threads: self.threads,
            packing: self.packing,
        }
    }

    /// The scene as given (its population draws the participants, its protocol runs them).
    pub fn scene(&self) -> &SceneConfig {
        &self.scene
    }

    /// The same setup with another population of participants (a calibration's candidate).
    pub fn with_population(&self, population: crate::config::PopulationConfig) -> Self {
        let mut s = self.clone();
        s.scene.population = population;
        s
    }

    /// The same setup without a progress bar of its own (a replicate inside a larger run,
    /// which draws its own).
    pub fn quiet(&self) -> Self {
        Self {
            progress: false,
            ..self.clone()
        }
    }

    /// A model library holding the Expert model (by its file and content hash).
    pub fn expert_library(&self) -> ModelLibrary {
        let mut lib = ModelLibrary::default();
        lib.insert_file(
            Condition::Expert,
            self.expert.model.clone(),
            self.expert.origin.clone(),
            self.expert.source.clone(),
        );
        lib
    }

    /// The scene a study's trials fly: the given one, with [`STUDY_TIMEOUT_TICKS`] as the cap
    /// unless it sets its own.
    pub fn trial_scene(&self) -> SceneConfig {
        let mut s = self.scene.clone();
        if s.trial.timeout_ticks.is_none() {
            s.trial.timeout_ticks = Some(STUDY_TIMEOUT_TICKS);
        }
        s
    }

    /// The Expert model's source and origin, as a run folder's claim checks them.
    pub fn expert_check(&self) -> (&ModelSource, &str) {
        (&self.expert.source, &self.expert.origin)
    }
}

/// One study, whole: the setup, how many participants, the seed, and where it goes.
#[derive(Debug, Clone)]
pub struct StudySpec {
    pub setup: StudySetup,
    pub participants: usize,
    pub seed: u64,
    pub target: RunTarget,
}

impl StudySpec {
    pub fn new(setup: StudySetup, participants: usize, seed: u64, target: RunTarget) -> Self {
        Self {
            setup,
            participants,
            seed,
            target,
        }
    }

    pub fn scene(&self) -> &SceneConfig {
        self.setup.scene()
    }

    pub fn protocol(&self) -> &crate::config::ProtocolConfig {
        &self.setup.scene().protocol
    }
}
