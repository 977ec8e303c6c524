//! `participant.ron`: the one record of a participant, beside its `intro/` and session
//! folders. Two writers fill it, each with its own fields: the study runner (a simulated
//! participant: its drawn `params` and `general_sources`) and the game's recording (a person:
//! the ID, the input mapping and devices, each model's origin). The completeness check, the
//! report, the game's resume and the refusal of people's folders read it through
//! [`ParticipantRecord::read`]; a field a writer does not fill is left out of its file, so
//! records written before this type (the shipped study's, the game's) read as they are.
use crate::error::{Error, Result};

use crate::config::allocation::AllocationRule;
use crate::config::population::ParticipantParams;
use crate::config::{Condition, InputConfig, ProtocolConfig};
use crate::learning::model_file::ModelSource;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A model as a person's record names it: where it was read, and its content.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct ModelUsed {
    /// The file it was read from, "built-in ...", or "none".
    pub(crate) from: String,
    pub(crate) file: Option<ModelSource>,
}

/// The Expert model, as each writer names it: a simulated participant's record by its content
/// (paths differ by machine), a person's also by where the game read it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub(crate) enum ExpertUsed {
    Content(ModelSource),
    Read(ModelUsed),
}

/// `participant.ron`. Fields in file order; `None` fields are a writer's that the other does
/// not fill, and are not written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct ParticipantRecord {
    /// A person's ID.
    #[serde(default, skip_serializing_if = "Option::is_none", with = "bare")]
    pub(crate) participant: Option<String>,
    /// The participant's index: its Latin-square row.
    #[serde(default)]
    pub(crate) index: usize,
    /// Who flew a person's session (the ID, or the scripted pilot standing in).
    #[serde(default, skip_serializing_if = "Option::is_none", with = "bare")]
    pub(crate) pilot: Option<String>,
    /// A simulated participant's drawn parameters: present exactly when the participant is
    /// simulated ([`ParticipantRecord::kind`]).
    #[serde(default, skip_serializing_if = "Option::is_none", with = "bare")]
    pub(crate) params: Option<ParticipantParams>,
    #[serde(default)]
    pub(crate) block_order: Vec<Condition>,
    /// Training trials the protocol counted (the completeness check needs them).
    pub(crate) training_trials: u32,
    /// A simulated participant's General model's sources (participant indices).
    #[serde(default, skip_serializing_if = "Option::is_none", with = "bare")]
    pub(crate) general_sources: Option<Vec<usize>>,
    /// A person's session's tick rate.
    #[serde(default, skip_serializing_if = "Option::is_none", with = "bare")]
    pub(crate) ticks_per_second: Option<f64>,
    /// The input mapping a person flew the introduction with (SPEC 4: dominant hand, side
    /// inversion, dead zone); `trials.csv` records it trial by trial.
    #[serde(default, skip_serializing_if = "Option::is_none", with = "bare")]
    pub(crate) input: Option<InputConfig>,
    /// What gave a person's introduction its input (`gamepad`, `keyboard`, ...), each once.
    #[serde(default, skip_serializing_if = "Option::is_none", with = "bare")]
    pub(crate) input_devices: Option<Vec<String>>,
    /// Where a person's offline models came from; the Individual model is the one fitted
    /// from this introduction.
    #[serde(default, skip_serializing_if = "Option::is_none", with = "bare")]
    pub(crate) individual_model: Option<ModelUsed>,
    #[serde(default, skip_serializing_if = "Option::is_none", with = "bare")]
    pub(crate) general_model: Option<ModelUsed>,
    #[serde(default, skip_serializing_if = "Option::is_none", with = "bare")]
    pub(crate) expert_model: Option<ExpertUsed>,
    /// SPEC 7's allocation rule of the sessions (`per-axis` by default, and in records older
    /// than the field).
    #[serde(default, with = "crate::config::log_name")]
    pub(crate) mda_rule: AllocationRule,
    /// The protocol's numbers: what a whole participant folder holds.
    pub(crate) protocol: ProtocolConfig,
    /// The Online learner's choices, when they are not the authors' (`online` of the scene;
    /// absent: the authors' learner).
    #[serde(default, skip_serializing_if = "Option::is_none", with = "bare")]
    pub(crate) online: Option<crate::config::OnlineConfig>,
    /// A person who took part through the study's web page: the row the server assigned,
    /// their consent, the device check's measures, the platform's IDs (absent in the lab).
    #[serde(default, skip_serializing_if = "Option::is_none", with = "bare")]
    pub(crate) web: Option<super::web_record::WebRecord>,
}

/// Who a participant folder holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ParticipantKind {
    /// A person, recorded by the game.
    Person,
    /// A simulated participant of `mbsc study`.
    Simulated,
}

impl ParticipantRecord {
    /// `dir/participant.ron`, or why it cannot be read.
    pub(crate) fn read(dir: &Path) -> Result<Self> {
        let file = super::ParticipantFolder::at(dir).record();
        let text = std::fs::read_to_string(&file).map_err(Error::io("read", &file))?;
        Self::parse(&text).map_err(|e| e.context(file.display()))
    }

    pub(crate) fn parse(text: &str) -> Result<Self> {
        ron::Options::default()
            .from_str(text)
            .map_err(|e| Error::refused(e.to_string()))
    }

    /// The record as the file holds it (pretty RON, no struct names).
    pub(crate) fn to_ron_string(&self) -> Result<String> {
        ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::default().struct_names(false))
            .map_err(Error::stopped)
    }

    /// Writes `dir/participant.ron`, which must not exist yet.
    pub(crate) fn write(&self, dir: &Path) -> Result<()> {
        crate::bookkeeping::files::write_new_file(
            &super::ParticipantFolder::at(dir).record(),
            &self.to_ron_string()?,
        )
    }

    pub(crate) fn kind(&self) -> ParticipantKind {
        if self.params.is_some() {
            ParticipantKind::Simulated
        } else {
            ParticipantKind::Person
        }
    }
}

/// Whether participant folder `dir` holds a person or a simulated participant: a simulated
/// participant's record names its parameters, and its folder is `participant-NN` beside a
/// `study.ron`; anything else is a person's.
pub(crate) fn participant_kind(dir: &Path) -> ParticipantKind {
    let by_record =
        ParticipantRecord::read(dir).is_ok_and(|r| r.kind() == ParticipantKind::Simulated);
    let by_name = dir
        .file_name()
        .and_then(|n| n.to_str())
        .and_then(|n| n.strip_prefix("participant-"))
        .is_some_and(|n| n.parse::<usize>().is_ok())
        && dir.parent().is_some_and(|r| r.join("study.ron").is_file());
    if by_record || by_name {
        ParticipantKind::Simulated
    } else {
        ParticipantKind::Person
    }
}

/// An optional field written bare (`params: Operator(...)`, not `Some(...)`), as the records
/// have always been written; absent when `None` (with `skip_serializing_if`).
mod bare {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub(crate) fn serialize<T: Serialize, S: Serializer>(
        v: &Option<T>,
        s: S,
    ) -> Result<S::Ok, S::Error> {
        match v {
            Some(t) => t.serialize(s),
            None => s.serialize_none(),
        }
    }

    pub(crate) fn deserialize<'de, T: Deserialize<'de>, D: Deserializer<'de>>(
        d: D,
    ) -> Result<Option<T>, D::Error> {
        T::deserialize(d).map(Some)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A simulated participant's record as `mbsc study` wrote it before this type (the layout
    /// of the shipped study).
    const STUDY_RECORD: &str = r#"(
    index: 1,
    params: Operator((
        lead: 0.3,
        remnant: 0.1,
    )),
    block_order: [
        Individual,
        UserOnly,
        General,
        Expert,
    ],
    training_trials: 7,
    general_sources: [
        2,
        3,
        0,
    ],
    expert_model: (
        file: "expert.ron",
        blake3: "1821d239",
    ),
    mda_rule: "per-axis",
    protocol: (
        data_collection_trials: 10,
    ),
)"#;

    /// A person's record as the game wrote it before this type.
    const GAME_RECORD: &str = r#"(
    participant: "N01",
    index: 1,
    pilot: "N01",
    block_order: [
        Individual,
        UserOnly,
        General,
        Expert,
    ],
    training_trials: 13,
    ticks_per_second: 50.0,
    input: (
        dominant_hand: Right,
        invert_side_axis: true,
        dead_zone: 0.05,
    ),
    input_devices: [
        "script",
    ],
    individual_model: (
        from: "model-sources/N01/models/individual.ron",
        file: Some((
            file: "individual-20261220-101010.ron",
            blake3: "2e47f654",
        )),
    ),
    general_model: (
        from: "built-in assets/models/general.ron",
        file: None,
    ),
    expert_model: (
        from: "built-in assets/models/expert.ron",
        file: Some((
            file: "expert.ron",
            blake3: "1821d239",
        )),
    ),
    mda_rule: "inner-product",
    protocol: (
        training_successes_in_a_row: 3,
        training_minutes: 1.0,
        data_collection_trials: 10,
        conditions: [
            UserOnly,
            Individual,
            General,
            Expert,
        ],
        trials_per_condition: 10,
        online_trials: 15,
        general_novices: 3,
    ),
)"#;

    #[test]
    fn old_records_of_both_writers_read_and_say_who_they_hold() {
        let s = ParticipantRecord::parse(STUDY_RECORD).unwrap();
        assert_eq!(s.kind(), ParticipantKind::Simulated);
        assert_eq!((s.index, s.training_trials), (1, 7));
        assert_eq!(s.general_sources.as_deref(), Some(&[2, 3, 0][..]));
        assert_eq!(s.protocol.data_collection_trials, 10);
        assert!(
            matches!(s.expert_model, Some(ExpertUsed::Content(ref m)) if m.blake3 == "1821d239")
        );
        let g = ParticipantRecord::parse(GAME_RECORD).unwrap();
        assert_eq!(g.kind(), ParticipantKind::Person);
        assert_eq!(g.participant.as_deref(), Some("N01"));
        assert_eq!(g.mda_rule, AllocationRule::InnerProduct);
        assert_eq!(
            g.input_devices.as_deref(),
            Some(&["script".to_string()][..])
        );
        assert!(
            matches!(g.expert_model, Some(ExpertUsed::Read(ref m)) if m.from.contains("expert"))
        );
        assert_eq!(g.individual_model.unwrap().file.unwrap().blake3, "2e47f654");
        // A record older than `mda_rule`, `input` and the models reads too.
        let oldest = "(index: 0, block_order: [], training_trials: 2, protocol: ())";
        let o = ParticipantRecord::parse(oldest).unwrap();
        assert_eq!(
            (o.mda_rule, o.kind()),
            (AllocationRule::PerAxis, ParticipantKind::Person)
        );
    }

    #[test]
    fn a_record_is_written_as_its_writer_always_wrote_it() {
        // Written again, the game's record is the same text (no `Some(...)`, no absent field).
        let g = ParticipantRecord::parse(GAME_RECORD).unwrap();
        assert_eq!(
            g.to_ron_string().unwrap(),
            ParticipantRecord::parse(GAME_RECORD)
                .unwrap()
                .to_ron_string()
                .unwrap()
        );
        let text = g.to_ron_string().unwrap();
        assert!(
            text.starts_with("(\n    participant: \"N01\",\n    index: 1,\n    pilot: \"N01\",\n"),
            "{text}"
        );
        assert!(
            !text.contains("params") && !text.contains("general_sources"),
            "{text}"
        );
        let s = ParticipantRecord::parse(STUDY_RECORD)
            .unwrap()
            .to_ron_string()
            .unwrap();
        assert!(
            s.starts_with("(\n    index: 1,\n    params: Operator((\n"),
            "{s}"
        );
        assert!(
            s.contains("    expert_model: (\n        file: \"expert.ron\",\n"),
            "{s}"
        );
        assert!(!s.contains("participant:") && !s.contains("Some("), "{s}");
    }
}
