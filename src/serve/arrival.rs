//! A participant's way into an online study and out of it, as the server decides it: the
//! answer to the information sheet (a decline records nothing but itself), the device check's
//! refusal, the start (consent and device checked, a place under `max_participants`, the least
//! used Latin-square row, given in arrival order), the experimenter marking a participant
//! returned (which frees the row), and the end (the completion link, once the server holds the
//! whole session).

use super::contact::{Contact, Standing, least_used_row};
use super::refusal::Refusal;
use super::store::{Store, new_token, now_secs};
use super::study::Ending;
use crate::config::Variant;
use crate::experiment::participant_folder::check_participant_id;
use crate::experiment::web_record::{Consent, DeviceReport, PlatformIds};
use crate::session::recording::{self, RemotePlan};
use serde::{Deserialize, Serialize};

/// What a page sends as it starts the protocol (`POST /api/start`'s body).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PageStart {
    /// The hash of the information sheet the participant agreed to.
    #[serde(default)]
    pub consent_hash: Option<String>,
    /// What the device check measured.
    #[serde(default)]
    pub device: Option<DeviceReport>,
    #[serde(default)]
    pub platform: PlatformIds,
}

/// How a participant stands, for a page that opens (`GET /api/study`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Arrival {
    /// Not started: the device check, then consent, then the start.
    New,
    /// Started on this page before (a reload): straight on.
    Started,
    /// Cannot start: the refusal says why.
    Closed,
}

impl Store {
    /// `id`'s record, checked (a bad ID is refused).
    fn known(&self, id: &str) -> Result<Option<Contact>, Refusal> {
        check_participant_id(id)?;
        Ok(self.contact(id))
    }

    /// How a page opening for `id` (with its `token`, if it has one) goes on: the
    /// refusal of a participant who cannot take part, or of a new one when the study is full.
    pub fn arrival(&self, id: &str, token: Option<&str>) -> Result<Arrival, Refusal> {
        match self.known(id)? {
            Some(c) if !c.token.is_empty() => {
                self.standing_allows(id, &c)?;
                if token == Some(c.token.as_str()) {
                    Ok(Arrival::Started)
                } else {
                    Err(another_page(id))
                }
            }
            Some(c) if c.standing == Standing::Declined => Err(declined(id)),
            Some(c) if c.holds_place() => Ok(Arrival::New),
            _ => {
                self.place_left()?;
                Ok(Arrival::New)
            }
        }
    }

    /// Refused with the study's full link once `max_participants` hold a place.
    fn place_left(&self) -> Result<usize, Refusal> {
        let taken: Vec<usize> = self
            .contacts()
            .values()
            .filter(|c| c.holds_place())
            .filter_map(|c| c.row)
            .collect();
        if taken.len() >= self.rules.max_participants as usize {
            return Err(Refusal::new(
                403,
                format!(
                    "the study is full: all {} places are taken",
                    self.rules.max_participants
                ),
            )
            .ending(Ending::StudyFull));
        }
        Ok(least_used_row(self.rules.rows, taken))
    }

    fn standing_allows(&self, id: &str, c: &Contact) -> Result<(), Refusal> {
        match &c.standing {
            Standing::Taking => Ok(()),
            Standing::Declined => Err(declined(id)),
            other => Err(Refusal::new(
                403,
                format!(
                    "participant {id} has {}: nothing more is recorded",
                    other.label()
                ),
            )),
        }
    }

    /// A page starts for `id`: with no token, a first start checks the consent and the device,
    /// takes a place and the least used row, and gets a new token; with one, it must be the
    /// participant's. Returns the token and the participant's plan (with the row).
    pub fn start(
        &self,
        id: &str,
        variant: Variant,
        token: Option<&str>,
        page: &PageStart,
    ) -> Result<(String, RemotePlan), Refusal> {
        let known = self.known(id)?;
        page.platform.check()?;
        let lock = self.lock(id);
        let mut ledger = lock.lock().unwrap_or_else(|p| p.into_inner());
        self.load_ledger(id, &mut ledger)?;
        let now = now_secs();
        let contact = match (known, token) {
            (Some(c), Some(t)) if !c.token.is_empty() && c.token == t => {
                self.standing_allows(id, &c)?;
                Contact {
                    last_contact: now,
                    variant,
                    ..c
                }
            }
            (Some(c), _) if !c.token.is_empty() => {
                self.standing_allows(id, &c)?;
                return Err(another_page(id));
            }
            (Some(c), _) if c.standing == Standing::Declined => return Err(declined(id)),
            (prior, _) => self.first_start(id, variant, page, prior, now)?,
        };
        self.write_contact(id, &contact)?;
        let mut plan = recording::remote_plan(&self.sessions, id, variant, &self.scene.protocol);
        plan.web = contact.web_record();
        Ok((contact.token, plan))
    }

    /// The first start of `id`: consent and device checked, then a place and a row, one
    /// arrival at a time (the contact is written before the next arrival is counted).
    fn first_start(
        &self,
        id: &str,
        variant: Variant,
        page: &PageStart,
        prior: Option<Contact>,
        now: u64,
    ) -> Result<Contact, Refusal> {
        let consent = match (&self.rules.consent_hash, &page.consent_hash) {
            (None, _) => None,
            (Some(h), Some(given)) if h == given => Some(Consent {
                agreed: true,
                at: now,
                text_hash: h.clone(),
            }),
            (Some(_), Some(_)) => {
                return Err(Refusal::new(
                    409,
                    "the information sheet changed since the page showed it: reload the page",
                ));
            }
            (Some(_), None) => {
                return Err(Refusal::new(
                    403,
                    "this study asks for consent first: the page shows the information sheet",
                ));
            }
        };
        match &page.device {
            Some(d) => {
                let short = self.rules.device.shortfalls(d);
                if !short.is_empty() {
                    return Err(
                        Refusal::new(422, short.join("; ")).ending(Ending::IncompatibleDevice)
                    );
                }
            }
            None if self.rules.test_options => {}
            None => {
                return Err(Refusal::new(
                    400,
                    "the page's device check is missing (`device` in the start's body)",
                ));
            }
        }
        let _one_at_a_time = self.arrivals.lock().unwrap_or_else(|p| p.into_inner());
        // One whose token the experimenter cleared (to go on from another browser) keeps their
        // place and row.
        let kept = prior
            .as_ref()
            .filter(|c| c.standing == Standing::Taking)
            .and_then(|c| c.row);
        let row = match kept {
            Some(r) => r,
            None => self.place_left()?,
        };
        let mut c = prior.unwrap_or_else(|| Contact::first(variant, now));
        c.token = new_token();
        c.last_contact = now;
        c.variant = variant;
        c.standing = Standing::Taking;
        c.row = Some(row);
        c.consent = consent;
        c.device = page.device.clone();
        c.platform = page.platform.clone();
        // Written under the arrivals' lock: the next arrival counts this one.
        self.write_contact(id, &c)?;
        Ok(c)
    }

    /// `id` did not agree to the information sheet of hash `text_hash`: that answer is all the
    /// server records.
    pub fn decline(&self, id: &str, variant: Variant, text_hash: &str) -> Result<(), Refusal> {
        let known = self.known(id)?;
        let Some(h) = &self.rules.consent_hash else {
            return Err(Refusal::new(409, "this study asks for no consent"));
        };
        if h != text_hash {
            return Err(Refusal::new(
                409,
                "the information sheet changed since the page showed it: reload the page",
            ));
        }
        if known.as_ref().is_some_and(|c| !c.token.is_empty()) {
            return Err(Refusal::new(
                409,
                format!(
                    "participant {id} agreed and has started; the experimenter can mark them returned"
                ),
            ));
        }
        let now = now_secs();
        let mut c = known.unwrap_or_else(|| Contact::first(variant, now));
        c.last_contact = now;
        c.standing = Standing::Declined;
        c.consent = Some(Consent {
            agreed: false,
            at: now,
            text_hash: text_hash.to_string(),
        });
        self.write_contact(id, &c)
    }

    /// The page's device check refused `id`'s browser: why, and what it measured. A later
    /// visit (a larger window, another computer) may try again.
    pub fn device_refused(
        &self,
        id: &str,
        variant: Variant,
        device: &DeviceReport,
    ) -> Result<String, Refusal> {
        let known = self.known(id)?;
        if known.as_ref().is_some_and(|c| !c.token.is_empty()) {
            return Err(Refusal::new(
                409,
                format!("participant {id} has started already"),
            ));
        }
        let why = match self.rules.device.shortfalls(device) {
            w if w.is_empty() => {
                return Err(Refusal::new(
                    422,
                    "the device meets the study's limits: nothing to refuse",
                ));
            }
            w => w.join("; "),
        };
        let now = now_secs();
        let mut c = known.unwrap_or_else(|| Contact::first(variant, now));
        c.last_contact = now;
        c.standing = Standing::Refused { why: why.clone() };
        c.device = Some(device.clone());
        self.write_contact(id, &c)?;
        Ok(why)
    }

    /// The experimenter marks `id` returned: their row and place are free, their page's
    /// uploads refused; what they recorded stays.
    pub fn mark_returned(&self, id: &str) -> Result<(), Refusal> {
        let Some(mut c) = self.known(id)? else {
            return Err(Refusal::new(404, format!("no participant {id}")));
        };
        if !c.holds_place() {
            return Err(Refusal::new(
                409,
                format!("participant {id} holds no place ({})", c.standing.label()),
            ));
        }
        // Under the participant's lock: an upload in flight finishes first.
        let lock = self.lock(id);
        let _held = lock.lock().unwrap_or_else(|p| p.into_inner());
        let _one_at_a_time = self.arrivals.lock().unwrap_or_else(|p| p.into_inner());
        c.standing = Standing::Returned { at: now_secs() };
        self.write_contact(id, &c)
    }

    /// The end of `id`'s protocol: `Ok` once the server holds the whole session of their
    /// variant (the completion link is given only then); otherwise what is missing.
    pub fn finish(&self, id: &str, token: &str) -> Result<(), Refusal> {
        let c = match self.known(id)? {
            Some(c) if !c.token.is_empty() && c.token == token => c,
            _ => {
                return Err(Refusal::new(
                    403,
                    format!("this page's token is not participant {id}'s"),
                ));
            }
        };
        self.standing_allows(id, &c)?;
        let dir = crate::experiment::ParticipantFolder::of(&self.sessions, id);
        let problems = crate::study::completeness::participant_problems(dir.dir(), &[c.variant]);
        if problems.is_empty() {
            Ok(())
        } else {
            Err(Refusal::new(
                409,
                format!(
                    "participant {id}'s session is not whole yet: {}",
                    problems.join("; ")
                ),
            ))
        }
    }
}

fn another_page(id: &str) -> Refusal {
    Refusal::new(
        403,
        format!(
            "participant {id} is already taking part from another page; the page that began keeps going (the experimenter can see who on the status page)"
        ),
    )
}

fn declined(id: &str) -> Refusal {
    Refusal::new(
        403,
        format!("participant {id} did not agree to take part: nothing is recorded"),
    )
    .ending(Ending::NoConsent)
}
