//! `mbsc report`: reads a study folder (simulated, or people's sessions in the same layout) and
//! writes `report.md`, `stats.json` and the figures of SPEC section 9. The findings table at the
//! top is the paper's Results section test by test ([`findings`]); the sections below hold
//! every test ([`sections`]).
use crate::error::{Error, Result};

mod contents;
pub(crate) mod family;
pub(crate) mod finding_id;
mod findings;
mod models;
mod read;
pub(crate) mod sections;
mod verdicts;

pub(crate) use finding_id::FindingId;
pub(crate) use findings::OnlineCurve;
pub(crate) use read::RuleUsed;
pub(crate) use read::SOURCES;
pub(crate) use read::{Participant, Trial, participant_dirs, read_study};
pub(crate) use verdicts::Finding;

use crate::analysis::stats::TestResult;
use crate::config::online::SampleInput;
use crate::config::{Basis, Named, Variant};
use read::VariantData;
use sections::VariantResults;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;
use strum::VariantArray;

#[derive(Serialize)]
struct StatsFile<'a> {
    participants: usize,
    variants: Vec<String>,
    /// The MDA rules of the trials flown under an autonomy.
    mda_rules: &'a [RuleUsed],
    tests: &'a [TestResult],
    findings: &'a [Finding],
    online_success_by_trial: &'a BTreeMap<String, Vec<f64>>,
    /// The Online learners of the Online trials (`unrecorded`: logs older than the column).
    online_learners: Vec<&'static str>,
    /// What the Online learner learned, by trial within Online, per variant.
    online_samples: BTreeMap<String, &'a [sections::OnlineByTrial]>,
    hstep: &'a BTreeMap<Basis, Vec<f64>>,
}

/// What the report says about the MDA rule its data was flown with (SPEC 7: a report made
/// with the paper's printed rule says so).
fn rule_line(rules: &[RuleUsed]) -> String {
    use crate::config::AllocationRule::{InnerProduct, PerAxis};
    match rules {
        [] => "MDA rule: none (no trial under an autonomy).".into(),
        [RuleUsed(Some(PerAxis))] => "MDA rule: per-axis (the authors' code; SPEC 7's default).".into(),
        [RuleUsed(Some(InnerProduct))] => "**MDA rule: inner-product, the paper's printed Algorithm 1, not the default per-axis rule of the authors' code.** With it a disagreeing side input also blocks the main engine.".into(),
        rs => {
            let names: Vec<&str> = rs.iter().map(|r| r.name()).collect();
            format!("**MDA rules: {} (the trials were not all flown with one rule).**", names.join(", "))
        }
    }
}

/// What the report says about the Online learner its Online trials were flown with (a report
/// made with a learner other than the authors' says so, as for the MDA rule).
fn learner_line(learners: &[Option<SampleInput>]) -> String {
    match learners {
        [] => String::new(),
        [None] => {
            " Online learner: not recorded (logs older than the `online_learner` column).".into()
        }
        [Some(l)] => match l.notice() {
            None => format!(" Online learner: {l} (the authors')."),
            Some(n) => format!(" **Online learner: {l}: {n}.**"),
        },
        ls => {
            let names: Vec<&str> = ls
                .iter()
                .map(|l| l.map_or("unrecorded", |l| l.into()))
                .collect();
            format!(
                " **Online learners: {} (the Online trials were not all flown with one learner).**",
                names.join(", ")
            )
        }
    }
}

/// Where our degrees of freedom differ from the paper's, from the tests this data gave.
fn df_note(main: Option<&VariantResults>, simulated: bool) -> String {
    // Said only of a simulated study: a lab's data may well have gaps.
    let missing_note = if simulated {
        " A simulated study has no missing values."
    } else {
        ""
    };
    let df = |f: &family::Family| {
        f.anova.as_ref().map_or("not computed".to_string(), |a| {
            format!("F({:.0}, {:.0})", a.df[0], a.df[1])
        })
    };
    let Some(r) = main else {
        return String::new();
    };
    format!(
        "Degrees of freedom: the tests are the paper's (one-way ANOVA, Student's two-sample t-tests post hoc, Holm-Bonferroni within each ANOVA's family), and with complete data a one-way ANOVA has N - k degrees of freedom within groups. Here: success {}, ergodicity {} (every block trajectory), agreement {}, Online {}. The paper's are one smaller for success F(3, 59), agreement F(2, 44) and Online F(4, 74), as if one participant's value were missing in each (16 x 4 = 64 values give 60), and its ergodicity F(3, 640) counts 644 trajectories where 16 participants x 4 conditions x 10 trials are 640; the paper does not say why.{}\n\n",
        df(&r.success),
        df(&r.ergodic[0]),
        df(&r.agreement[0]),
        df(&r.online_first),
        missing_note,
    )
}

/// The participants whole enough to report, and a completeness table (empty when every
/// participant is whole). An incomplete study is refused unless `allow_incomplete`.
pub(crate) fn whole_participants(
    input: &Path,
    allow_incomplete: bool,
) -> Result<(Vec<std::path::PathBuf>, String)> {
    // A study killed before its first participant's folder is incomplete too (its study.ron
    // names the participants), not a folder of something else.
    let dirs = match participant_dirs(input) {
        Err(_) if read::expected_participants(input).is_some_and(|n| n > 0) => Vec::new(),
        dirs => dirs?,
    };
    refuse_mixed(input, &dirs)?;
    let variants = read::expected_variants(input, &dirs);
    let mut whole = Vec::new();
    let mut missing = Vec::new();
    // Participants the study's parameters name but whose folder is gone.
    for q in 0..read::expected_participants(input).unwrap_or(0) {
        let name = format!("participant-{q:02}");
        if !input.join(&name).is_dir() {
            missing.push((name, vec!["no folder".to_string()]));
        }
    }
    for d in &dirs {
        let problems = crate::study::completeness::participant_problems(d, &variants);
        if problems.is_empty() {
            whole.push(d.clone());
        } else {
            missing.push((
                d.file_name()
                    .unwrap_or_default()
                    .to_string_lossy()
                    .to_string(),
                problems,
            ));
        }
    }
    if missing.is_empty() {
        return Ok((whole, String::new()));
    }
    let list: Vec<String> = missing
        .iter()
        .map(|(n, p)| format!("{n}: {}", p.join("; ")))
        .collect();
    if !allow_incomplete {
        // A simulated study (its study.ron) is finished by `mbsc study --resume`; people's
        // sessions only in the game, never with simulated participants.
        let finish = if input.join("study.ron").exists() {
            format!(
                "finish it with `mbsc study --resume --out {}`",
                input.display()
            )
        } else {
            "finish each participant in the game (mbsc play: the main menu, the participant's ID, Run protocol; an interrupted introduction or session is offered for a restart, which flies it again from its first trial and keeps what was recorded aside)".to_string()
        };
        return Err(Error::config(format!(
            "the study in {} is incomplete, so it is not reported ({finish}, or report the whole participants with --allow-incomplete):\n  {}",
            input.display(),
            list.join("\n  ")
        )));
    }
    if whole.is_empty() {
        return Err(Error::config(format!(
            "no participant in {} is whole:\n  {}",
            input.display(),
            list.join("\n  ")
        )));
    }
    let mut table = format!(
        "## Completeness\n\n**Incomplete study**: {} of {} participants are whole and reported; these are left out:\n\n| participant | what is missing |\n| --- | --- |\n",
        whole.len(),
        dirs.len()
    );
    for (n, p) in &missing {
        table += &format!("| {n} | {} |\n", p.join("; "));
    }
    Ok((whole, table + "\n"))
}

/// One analysis holds people or simulated participants, never both: a folder that mixes them
/// is refused, naming which is which.
fn refuse_mixed(input: &Path, dirs: &[std::path::PathBuf]) -> Result<()> {
    use crate::experiment::{ParticipantKind, participant_record::participant_kind};
    let name = |d: &std::path::PathBuf| {
        d.file_name()
            .unwrap_or_default()
            .to_string_lossy()
            .to_string()
    };
    let (people, simulated): (Vec<_>, Vec<_>) = dirs
        .iter()
        .partition(|d| participant_kind(d) == ParticipantKind::Person);
    if people.is_empty() || simulated.is_empty() {
        return Ok(());
    }
    let list =
        |ds: &[&std::path::PathBuf]| ds.iter().map(|d| name(d)).collect::<Vec<_>>().join(", ");
    Err(Error::config(format!(
        "{} mixes people's sessions ({}) with simulated participants ({}); a report analyses one or the other, never both: move the simulated participants (and study.ron) to a folder of their own and report each folder alone",
        input.display(),
        list(&people),
        list(&simulated)
    )))
}

/// Trials of a shared condition flown with no autonomy at all (`steps.csv`'s `ua1` empty on
/// every tick): the game's protocol recorded such trials before 2026-12-21, when a condition
/// switched while a notice was on screen was never installed (CHANGELOG). They stay counted
/// as the protocol counted them; the report says so.
fn without_autonomy_section(people: &[read::Participant]) -> String {
    use crate::config::Condition;
    let rows: Vec<String> = people
        .iter()
        .flat_map(|p| {
            p.sessions.iter().flat_map(move |(v, trials)| {
                trials
                    .iter()
                    .filter(|t| {
                        t.condition != Condition::UserOnly
                            && !t.x.is_empty()
                            && t.autonomy_ticks == 0
                    })
                    .map(move |t| {
                        format!(
                            "| {} | {v} | {} | {} | {} |\n",
                            p.name,
                            t.index,
                            t.condition,
                            t.x.len()
                        )
                    })
            })
        })
        .collect();
    if rows.is_empty() {
        return String::new();
    }
    format!(
        "## Trials flown without their autonomy\n\n**{} trials of a shared condition have no autonomy control on any tick (`steps.csv`'s `ua1` is empty): the pilot flew them alone, as under User Only.** The game recorded its protocol this way before 2026-12-21 whenever the condition changed while a notice was on screen (CHANGELOG). They are counted as the protocol counted them.\n\n| participant | variant | trial | condition | ticks |\n| --- | --- | --- | --- | --- |\n{}\n",
        rows.len(),
        rows.concat()
    )
}

/// The trials left out of the analysis (restarted attempts, trials recovered after a crash)
/// and what reading the folders noted: a section only when there are some.
fn left_out_section(people: &[read::Participant]) -> String {
    let rows: Vec<String> = people
        .iter()
        .flat_map(|p| {
            p.left_out.iter().map(move |(run, t)| {
                format!(
                    "| {} | {run} | {} | {} | {} | {} | {} |\n",
                    p.name,
                    t.index,
                    t.phase
                        .map_or_else(|| "free".to_string(), crate::state::Phase::label),
                    t.condition,
                    t.x.len(),
                    t.aborted_by.map_or("aborted", |c| c.label())
                )
            })
        })
        .collect();
    let notes: Vec<&String> = people.iter().flat_map(|p| &p.notes).collect();
    if rows.is_empty() && notes.is_empty() {
        return String::new();
    }
    let mut md = format!(
        "## Trials left out of the analysis\n\n{} in the logs but in no count, table or figure: a restarted trial was flown again, and a trial cut short by a crash was never counted by the protocol.\n\n",
        if rows.len() == 1 {
            "1 attempt is".to_string()
        } else {
            format!("{} attempts are", rows.len())
        }
    );
    if !rows.is_empty() {
        md += "| participant | run | trial | phase | condition | ticks | why |\n| --- | --- | --- | --- | --- | --- | --- |\n";
        md += &rows.concat();
        md += "\n";
    }
    for n in notes {
        md += &format!("- note: {n}\n");
    }
    md + "\n"
}

/// The variants' names, as the report and `stats.json` write them.
fn names(variants: &[Variant]) -> Vec<String> {
    variants.iter().map(|v| v.as_str().to_string()).collect()
}

/// What the report computes from the participants' trials.
pub(crate) struct Analysis {
    /// Per variant, in the report's order.
    pub(crate) results: Vec<VariantResults>,
    /// The H-step errors per basis.
    pub(crate) hs: BTreeMap<Basis, Vec<f64>>,
    /// The H-step and variant sections' markdown.
    pub(crate) tail: String,
    pub(crate) tests: Vec<TestResult>,
    /// The findings table's rows.
    pub(crate) rows: Vec<Finding>,
}

/// Every analysis of the report on `people` for `variants`; figures go to `figures` when given
/// (`mbsc power` computes thousands of these and draws none).
pub(crate) fn analyse(
    people: &[read::Participant],
    variants: &[Variant],
    figures: Option<&Path>,
) -> Result<Analysis> {
    let mut results: Vec<VariantResults> = Vec::new();
    for &v in variants {
        let with: Vec<&Participant> = people
            .iter()
            .filter(|p| p.sessions.contains_key(&v))
            .collect();
        let data = VariantData {
            variant: v,
            sessions: with.iter().map(|p| p.sessions[&v].as_slice()).collect(),
            names: with.iter().map(|p| p.name.as_str()).collect(),
        };
        results.push(sections::variant(&data, figures)?);
    }
    let of = |v: Variant| results.iter().find(|r| r.variant == v);
    // The paper's analyses I and II are of the nonlinear study; a study of one variant is read
    // as that one.
    let main = of(Variant::Nonlinear).or(results.first());
    let (hs, hstep_md) = models::hstep(people, figures)?;
    let mut tests: Vec<TestResult> = results.iter().flat_map(VariantResults::tests).collect();
    let mut tail = hstep_md;
    if let (Some(nl), Some(li)) = (of(Variant::Nonlinear), of(Variant::Linear)) {
        let (t, md) = models::variants(&nl.improvement, &li.improvement, figures)?;
        tests.extend(t);
        tail += &md;
    }
    let rows = findings::findings(main, of(Variant::Nonlinear), of(Variant::Linear), &hs);
    Ok(Analysis {
        results,
        hs,
        tail,
        tests,
        rows,
    })
}

/// Whether `input` is a simulated study of the operator population (the scene in its
/// `study.ron`), whose success rows are fitted by `mbsc calibrate` rather than predicted.
fn fitted_population(input: &Path) -> bool {
    #[derive(serde::Deserialize)]
    struct StudyHead {
        scene: crate::config::SceneConfig,
    }
    std::fs::read_to_string(input.join("study.ron"))
        .ok()
        .and_then(|t| ron::from_str::<StudyHead>(&t).ok())
        .is_some_and(|h| {
            matches!(
                h.scene.population,
                crate::config::PopulationConfig::Operators(_)
            )
        })
}

/// `mbsc report --in DIR --out DIR2 [--allow-incomplete]`.
pub(crate) fn run(input: &Path, out: &Path, allow_incomplete: bool) -> Result<()> {
    if out.exists() {
        return Err(Error::config(format!(
            "{} already exists; a report is never written over an older one",
            out.display()
        )));
    }
    let (dirs, completeness) = whole_participants(input, allow_incomplete)?;
    let people = read_study(&dirs)?;
    let variants: Vec<Variant> = Variant::VARIANTS
        .iter()
        .copied()
        .filter(|v| people.iter().any(|p| p.sessions.contains_key(v)))
        .collect();
    if variants.is_empty() {
        return Err(Error::config(format!(
            "{}: no participant has a `nonlinear/` or `linear/` session",
            input.display()
        )));
    }
    std::fs::create_dir_all(out).map_err(Error::io("create", out))?;
    let Analysis {
        results,
        hs,
        tail,
        tests,
        rows,
    } = analyse(&people, &variants, Some(out))?;
    let main = results
        .iter()
        .find(|r| r.variant == Variant::Nonlinear)
        .or(results.first());
    let rules = read::rules_used(&people);
    let learners = read::learners_used(&people);
    let mut md = format!(
        "# Study report\n\n{} from `{}`; variants: {}.\n\n{}\n\n## The paper's findings, test by test\n\nEach row is a test of the paper's Results section: the paper's statistic, ours from the same test on this data, and whether the claim holds here (at alpha = 0.05 in the paper's direction; a pairwise claim only after a significant ANOVA, Holm-adjusted). Lower ergodic metric = more ergodic.\n\n{}\n{}",
        if people.len() == 1 {
            "1 participant".to_string()
        } else {
            format!("{} participants", people.len())
        },
        input.display(),
        names(&variants).join(", "),
        completeness
            + &left_out_section(&people)
            + &without_autonomy_section(&people)
            + &rule_line(&rules)
            + &learner_line(&learners),
        verdicts::table(&rows, fitted_population(input)),
        df_note(main, input.join("study.ron").exists()),
    );
    for r in &results {
        md += &r.markdown;
    }
    md += &tail;
    let online: BTreeMap<String, Vec<f64>> = results
        .iter()
        .map(|r| (r.variant.to_string(), r.online_curve.clone()))
        .collect();
    crate::bookkeeping::files::write_new_file(&out.join("report.md"), &md)?;
    let sf = StatsFile {
        participants: people.len(),
        variants: names(&variants),
        mda_rules: &rules,
        tests: &tests,
        findings: &rows,
        online_success_by_trial: &online,
        online_learners: learners
            .iter()
            .map(|l| l.map_or("unrecorded", |l| l.into()))
            .collect(),
        online_samples: results
            .iter()
            .map(|r| (r.variant.to_string(), r.online_samples.as_slice()))
            .collect(),
        hstep: &hs,
    };
    crate::bookkeeping::files::write_new_file(
        &out.join("stats.json"),
        &serde_json::to_string_pretty(&sf).map_err(Error::stopped)?,
    )?;
    let figures = std::fs::read_dir(out).map_or(0, |d| {
        d.filter(|e| {
            e.as_ref()
                .is_ok_and(|e| e.path().extension().is_some_and(|x| x == "png"))
        })
        .count()
    });
    let left_out: usize = people.iter().map(|p| p.left_out.len()).sum();
    if left_out > 0 {
        crate::terminal::say(&format!(
            "note: {left_out} attempt(s) (restarted, or recovered after a crash) in no count or table; report.md lists them\n"
        ));
    }
    crate::terminal::say(&format!(
        "wrote {} (report.md, stats.json, {figures} figures)\n{}",
        out.display(),
        if rules.contains(&RuleUsed(Some(crate::config::AllocationRule::InnerProduct))) {
            "note: the data was flown with the inner-product MDA rule (the paper's printed Algorithm 1, not the default)\n"
        } else {
            ""
        }
    ));
    Ok(())
}
