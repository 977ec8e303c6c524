//! Each of the paper's findings by type: the findings table, the verdicts, `is_fitted`, and the
//! summaries of `mbsc power` and `mbsc calibrate` match findings by their [`FindingId`], never
//! by the words of their claim. The claim's text is the id's display, and its form in files
//! (`stats.json`, power's replicates): written from the id, read back into it (a claim this
//! version does not know is an error that names it).

use crate::config::{Condition, Variant};
use std::fmt;
use strum::VariantArray;

/// The Results subsections the findings come from.
pub(crate) const EFFICACY: &str = "Efficacy";
pub(crate) const GENERAL: &str = "Generalizability";
pub(crate) const ONLINE: &str = "Online learning";
pub(crate) const VARIANTS: &str = "Linear and nonlinear MbSC";
pub(crate) const HSTEP: &str = "H-step error";

/// Which trajectories an ergodicity test takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, strum::VariantArray)]
pub(crate) enum Trajectories {
    All,
    Unsuccessful,
    Successful,
}

impl Trajectories {
    pub(crate) fn label(self) -> &'static str {
        match self {
            Trajectories::All => "all trajectories",
            Trajectories::Unsuccessful => "unsuccessful trials",
            Trajectories::Successful => "successful trials",
        }
    }
}

/// A thruster, of the agreement tests.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, strum::VariantArray)]
pub(crate) enum Thruster {
    Main,
    Side,
}

impl Thruster {
    pub(crate) fn label(self) -> &'static str {
        match self {
            Thruster::Main => "main",
            Thruster::Side => "side",
        }
    }
}

/// One claim of the paper's Results section.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) enum Claim {
    /// Success: the condition has an effect.
    SuccessEffect,
    /// Success: a Koopman condition beats User Only.
    SuccessBeatsUserOnly(Condition),
    SuccessNoOtherPair,
    ErgodicEffect(Trajectories),
    /// Ergodicity: a Koopman condition is more ergodic than User Only.
    ErgodicBeatsUserOnly(Trajectories, Condition),
    ErgodicNoOtherPair(Trajectories),
    /// Agreement with the autonomy: no effect of the model source.
    AgreementNoEffect(Thruster),
    /// Online's first ten trials: the condition has an effect.
    FirstTenEffect,
    FirstTenOfflineBeatOnline,
    FirstTenOfflineBeatUserOnly,
    FirstTenUserOnlyAndOnlineSame,
    LastTenEffect,
    LastTenSharedBeatUserOnly,
    LastTenNoOtherPair,
    /// Online reaches the offline conditions' success by about its seventh trial.
    OnlineReachesOffline,
    /// Linear MbSC does not beat User Only significantly.
    LinearNoSignificantGain,
    /// Nonlinear MbSC beats User Only significantly.
    NonlinearSignificantGain,
    /// Both models' one-step error is of the order of 1e-3 m.
    OneStepError,
    /// The nonlinear model predicts slightly better as the horizon grows.
    NonlinearBetterLonger,
}

/// The Koopman conditions of the pairwise claims.
const SOURCES: [Condition; 3] = [Condition::Individual, Condition::General, Condition::Expert];

impl Claim {
    /// Every claim, in the order of the findings table.
    pub(crate) fn all() -> Vec<Claim> {
        let mut v = vec![Claim::SuccessEffect];
        v.extend(SOURCES.map(Claim::SuccessBeatsUserOnly));
        v.push(Claim::SuccessNoOtherPair);
        for &t in Trajectories::VARIANTS {
            v.push(Claim::ErgodicEffect(t));
            v.extend(SOURCES.map(|c| Claim::ErgodicBeatsUserOnly(t, c)));
            v.push(Claim::ErgodicNoOtherPair(t));
        }
        v.extend(
            Thruster::VARIANTS
                .iter()
                .map(|&t| Claim::AgreementNoEffect(t)),
        );
        v.extend([
            Claim::FirstTenEffect,
            Claim::FirstTenOfflineBeatOnline,
            Claim::FirstTenOfflineBeatUserOnly,
            Claim::FirstTenUserOnlyAndOnlineSame,
            Claim::LastTenEffect,
            Claim::LastTenSharedBeatUserOnly,
            Claim::LastTenNoOtherPair,
            Claim::OnlineReachesOffline,
            Claim::LinearNoSignificantGain,
            Claim::NonlinearSignificantGain,
            Claim::OneStepError,
            Claim::NonlinearBetterLonger,
        ]);
        v
    }

    /// Whether the claim is about one variant's study (its id names the variant).
    pub(crate) fn per_variant(self) -> bool {
        !matches!(
            self,
            Claim::LinearNoSignificantGain
                | Claim::NonlinearSignificantGain
                | Claim::OneStepError
                | Claim::NonlinearBetterLonger
        )
    }

    /// The Results subsection it comes from.
    pub(crate) fn section(self) -> &'static str {
        use Claim::*;
        match self {
            SuccessEffect
            | SuccessBeatsUserOnly(_)
            | SuccessNoOtherPair
            | ErgodicEffect(_)
            | ErgodicBeatsUserOnly(..)
            | ErgodicNoOtherPair(_) => EFFICACY,
            AgreementNoEffect(_) => GENERAL,
            FirstTenEffect
            | FirstTenOfflineBeatOnline
            | FirstTenOfflineBeatUserOnly
            | FirstTenUserOnlyAndOnlineSame
            | LastTenEffect
            | LastTenSharedBeatUserOnly
            | LastTenNoOtherPair
            | OnlineReachesOffline => ONLINE,
            LinearNoSignificantGain | NonlinearSignificantGain => VARIANTS,
            OneStepError | NonlinearBetterLonger => HSTEP,
        }
    }

    /// The test family it belongs to, as power's figures group the curves ("Success",
    /// "Ergodicity, all trajectories", ...; a claim of no family: its section).
    pub(crate) fn family(self) -> String {
        use Claim::*;
        match self {
            SuccessEffect | SuccessBeatsUserOnly(_) | SuccessNoOtherPair => "Success".into(),
            ErgodicEffect(t) | ErgodicBeatsUserOnly(t, _) | ErgodicNoOtherPair(t) => {
                format!("Ergodicity, {}", t.label())
            }
            AgreementNoEffect(t) => format!("Agreement, {} thruster", t.label()),
            FirstTenEffect => "Online's first ten trials (a block's worth)".into(),
            FirstTenOfflineBeatOnline
            | FirstTenOfflineBeatUserOnly
            | FirstTenUserOnlyAndOnlineSame => "First ten".into(),
            LastTenEffect => "Online's last ten trials".into(),
            LastTenSharedBeatUserOnly | LastTenNoOtherPair => "Last ten".into(),
            LinearNoSignificantGain => "Linear MbSC".into(),
            NonlinearSignificantGain => "Nonlinear MbSC".into(),
            OnlineReachesOffline | OneStepError | NonlinearBetterLonger => self.section().into(),
        }
    }

    /// The claim's words, without the variant.
    fn words(self) -> String {
        use Claim::*;
        let f = self.family();
        match self {
            SuccessEffect | ErgodicEffect(_) => format!("{f}: the condition has an effect"),
            FirstTenEffect | LastTenEffect => format!("{f}: the condition has an effect"),
            SuccessBeatsUserOnly(c) => format!("{f}: {c} beats User Only"),
            ErgodicBeatsUserOnly(_, c) => format!("{f}: {c} more ergodic than User Only"),
            SuccessNoOtherPair | ErgodicNoOtherPair(_) | LastTenNoOtherPair => {
                format!("{f}: no other pair differs")
            }
            AgreementNoEffect(_) => format!("{f}: no effect of the model source"),
            FirstTenOfflineBeatOnline => {
                format!("{f}: every offline Koopman condition beats Online")
            }
            FirstTenOfflineBeatUserOnly => {
                format!("{f}: every offline Koopman condition beats User Only")
            }
            FirstTenUserOnlyAndOnlineSame => format!("{f}: User Only and Online do not differ"),
            LastTenSharedBeatUserOnly => {
                format!("{f}: every shared condition, Online included, beats User Only")
            }
            OnlineReachesOffline => {
                "Online reaches the offline conditions' success by about its seventh trial".into()
            }
            LinearNoSignificantGain => {
                format!("{f}: shared control does not beat User Only significantly")
            }
            NonlinearSignificantGain => {
                format!("{f}: shared control beats User Only significantly")
            }
            OneStepError => "Both models' one-step error is of the order of 1e-3 m".into(),
            NonlinearBetterLonger => {
                "The nonlinear model predicts slightly better as the horizon grows".into()
            }
        }
    }

    /// Whether the calibrated population was fitted to this claim: the success effect's rows
    /// (the calibration's eta squared sets its size) and "Nonlinear MbSC beats User Only".
    pub(crate) fn is_fitted(self) -> bool {
        matches!(
            self,
            Claim::SuccessEffect
                | Claim::SuccessBeatsUserOnly(_)
                | Claim::SuccessNoOtherPair
                | Claim::NonlinearSignificantGain
        )
    }
}

/// A finding of the table: a claim, of one variant's study where it is per variant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) struct FindingId {
    pub(crate) claim: Claim,
    pub(crate) variant: Option<Variant>,
}

impl FindingId {
    /// Claim `claim` of `variant`'s study.
    pub(crate) fn of(claim: Claim, variant: Variant) -> Self {
        debug_assert!(claim.per_variant(), "{claim:?} is not per variant");
        Self {
            claim,
            variant: Some(variant),
        }
    }

    /// A claim across both studies.
    pub(crate) fn across(claim: Claim) -> Self {
        debug_assert!(!claim.per_variant(), "{claim:?} is per variant");
        Self {
            claim,
            variant: None,
        }
    }

    /// Every finding this version knows.
    pub(crate) fn all() -> Vec<FindingId> {
        let mut v = Vec::new();
        for c in Claim::all() {
            if c.per_variant() {
                v.extend(Variant::VARIANTS.iter().map(|&x| FindingId::of(c, x)));
            } else {
                v.push(FindingId::across(c));
            }
        }
        v
    }

    pub(crate) fn section(self) -> &'static str {
        self.claim.section()
    }

    pub(crate) fn is_fitted(self) -> bool {
        self.claim.is_fitted()
    }

    /// The finding whose claim reads `text`.
    pub(crate) fn parse(text: &str) -> Option<FindingId> {
        FindingId::all().into_iter().find(|f| f.to_string() == text)
    }
}

impl fmt::Display for FindingId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.variant {
            Some(v) => write!(f, "{} ({v})", self.claim.words()),
            None => f.write_str(&self.claim.words()),
        }
    }
}

impl serde::Serialize for FindingId {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> serde::Deserialize<'de> for FindingId {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let text = String::deserialize(d)?;
        FindingId::parse(&text).ok_or_else(|| {
            serde::de::Error::custom(format!(
                "`{text}` is not a finding of this version's findings table (a file from another version of mbsc?)"
            ))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_finding_reads_as_itself_and_no_two_read_alike() {
        let all = FindingId::all();
        let mut texts: Vec<String> = all.iter().map(|f| f.to_string()).collect();
        for f in &all {
            assert_eq!(FindingId::parse(&f.to_string()), Some(*f), "{f}");
            let json = serde_json::to_string(f).unwrap();
            assert_eq!(serde_json::from_str::<FindingId>(&json).unwrap(), *f);
        }
        texts.sort();
        texts.dedup();
        assert_eq!(texts.len(), all.len());
        let e = serde_json::from_str::<FindingId>("\"Success: reworded\"").unwrap_err();
        assert!(e.to_string().contains("Success: reworded"), "{e}");
    }

    #[test]
    fn the_fitted_findings_are_the_success_effects() {
        let fitted: Vec<String> = FindingId::all()
            .into_iter()
            .filter(|f| f.is_fitted() && f.variant != Some(Variant::Linear))
            .map(|f| f.to_string())
            .collect();
        assert_eq!(
            fitted,
            [
                "Success: the condition has an effect (nonlinear)",
                "Success: individual beats User Only (nonlinear)",
                "Success: general beats User Only (nonlinear)",
                "Success: expert beats User Only (nonlinear)",
                "Success: no other pair differs (nonlinear)",
                "Nonlinear MbSC: shared control beats User Only significantly",
            ]
        );
    }
}
