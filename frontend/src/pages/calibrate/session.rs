//! The calibration session this page shows: all of it is server state. The page finds the
//! active session (`GET /api/calibrations`, newest first), follows it on the live stream
//! (`{"type": "calibration", …}` in [`LiveFeed::calibration`]) and fetches it again whenever
//! the stream (re)opens, so a closed browser or a network hiccup loses nothing.
//!
//! A live message carries only the newest entries of the history (`events_total` says how
//! many there are); the page keeps the whole history by joining them to what it already has,
//! and fetches the session again when it has a gap.

use leptos::prelude::*;
use leptos::task::spawn_local;
use taratura_shared::api::{
    BusyView, CalibrationAction, CalibrationStatus, CalibrationSummary, CalibrationView,
};
use taratura_shared::procedure::StepId;

use crate::api::{get_json, post_json};
use crate::live::{FeedState, LiveFeed};

/// What the wizard's components read, as memos so that each re-renders only when its part
/// changes (a progress update every 250 ms must not rebuild the plots).
#[derive(Clone, Copy)]
pub struct Session {
    /// The session shown, if any.
    pub view: Memo<Option<CalibrationView>>,
    pub step: Memo<Option<StepId>>,
    pub busy: Memo<Option<BusyView>>,
    pub active: Memo<bool>,
    /// Why the session could not be loaded, in words.
    pub load_error: RwSignal<Option<String>>,
    /// A finished session the operator put away: the start form shows instead.
    pub dismissed: RwSignal<Option<i64>>,
    /// The first look at the server has answered (no flash of the start form on reload).
    pub loaded: RwSignal<bool>,
    /// An action request is on its way (its buttons are disabled until it answers).
    pub sending: RwSignal<bool>,
    /// The newest view with its whole history.
    full: RwSignal<Option<CalibrationView>>,
    /// A fetch of the whole session is under way (one at a time).
    fetching: RwSignal<bool>,
}

/// How a received view relates to the one shown.
enum Merge {
    /// Newer, with its whole history (joined to the known one where needed).
    Complete(CalibrationView),
    /// Newer, but the history has a gap: show it and fetch the session.
    Gap(CalibrationView),
    /// Older than what is shown (a late answer): ignored.
    Stale,
}

/// The number of history entries `view` says there are.
fn total(view: &CalibrationView) -> usize {
    view.events_total.max(view.events.len())
}

fn merge(current: Option<&CalibrationView>, mut view: CalibrationView) -> Merge {
    let missing = total(&view) - view.events.len();
    let current = match current {
        Some(c) if c.id == view.id => c,
        Some(c) if view.id < c.id => return Merge::Stale,
        _ => {
            return if missing == 0 {
                Merge::Complete(view)
            } else {
                Merge::Gap(view)
            };
        }
    };
    if total(&view) < total(current) {
        return Merge::Stale;
    }
    if missing == 0 {
        return Merge::Complete(view);
    }
    // The history only grows: the first `missing` entries are the ones already known.
    if current.events.len() == total(current) && current.events.len() >= missing {
        let mut events = current.events[..missing].to_vec();
        events.append(&mut view.events);
        view.events = events;
        Merge::Complete(view)
    } else {
        Merge::Gap(view)
    }
}

impl Session {
    /// Creates the session state for the Calibrate page and puts it in context.
    pub fn provide() -> Session {
        let feed = LiveFeed::use_context();
        let dismissed = RwSignal::new(None::<i64>);
        let full = RwSignal::new(None::<CalibrationView>);
        let view = Memo::new(move |_| full.get().filter(|v| dismissed.get() != Some(v.id)));
        let session = Session {
            view,
            step: Memo::new(move |_| view.with(|v| v.as_ref().map(|v| v.step.id))),
            busy: Memo::new(move |_| view.with(|v| v.as_ref().and_then(|v| v.busy.clone()))),
            active: Memo::new(move |_| {
                view.with(|v| {
                    v.as_ref()
                        .is_some_and(|v| v.status == CalibrationStatus::Active)
                })
            }),
            load_error: RwSignal::new(None),
            dismissed,
            loaded: RwSignal::new(false),
            sending: RwSignal::new(false),
            full,
            fetching: RwSignal::new(false),
        };
        provide_context(session);
        // Every view the live stream brings.
        Effect::new(move |_| {
            if let Some(view) = feed.calibration.get() {
                session.accept(view);
            }
        });
        // Whenever the stream (re)opens, messages may have been missed: look again.
        Effect::new(move |previous: Option<bool>| {
            let open = feed.state.get() == FeedState::Open;
            if open && previous != Some(true) {
                session.reload();
            }
            open
        });
        session.reload();
        session
    }

    pub fn use_context() -> Session {
        expect_context::<Session>()
    }

    /// Fetches the active session, if any, and shows it unless the stream already brought a
    /// newer view of it.
    pub fn reload(self) {
        spawn_local(async move {
            match find_active().await {
                Ok(Some(fetched)) => {
                    self.load_error.set(None);
                    self.accept(fetched);
                }
                Ok(None) => self.load_error.set(None),
                Err(message) => self.load_error.set(Some(message)),
            }
            self.loaded.set(true);
        });
    }

    /// Shows `view` unless what is shown is newer; fetches the whole session when the
    /// history it joins has a gap.
    pub fn accept(self, view: CalibrationView) {
        let id = view.id;
        match self
            .full
            .with_untracked(|current| merge(current.as_ref(), view))
        {
            Merge::Complete(view) => self.full.set(Some(view)),
            Merge::Gap(view) => {
                self.full.set(Some(view));
                self.fetch(id);
            }
            Merge::Stale => {}
        }
    }

    /// Fetches session `id` in full.
    fn fetch(self, id: i64) {
        if self.fetching.get_untracked() {
            return;
        }
        self.fetching.set(true);
        spawn_local(async move {
            match get_json::<CalibrationView>(&format!("/api/calibrations/{id}")).await {
                Ok(view) => self.accept(view),
                Err(message) => self.load_error.set(Some(message)),
            }
            self.fetching.set(false);
        });
    }

    /// Sends `action` to the shown session; the answer's view is shown, and an error comes
    /// back in words (the server's `{"error": …}`).
    pub async fn act(self, action: CalibrationAction) -> Result<(), String> {
        let Some(id) = self.view.with_untracked(|v| v.as_ref().map(|v| v.id)) else {
            return Err(crate::i18n::t("calibrate.error.no_session"));
        };
        let view: CalibrationView =
            post_json(&format!("/api/calibrations/{id}/actions"), &action).await?;
        self.accept(view);
        Ok(())
    }
}

/// The newest active session, in full.
async fn find_active() -> Result<Option<CalibrationView>, String> {
    let list: Vec<CalibrationSummary> = get_json("/api/calibrations?limit=20").await?;
    let Some(active) = list
        .into_iter()
        .find(|s| s.status == CalibrationStatus::Active)
    else {
        return Ok(None);
    };
    get_json(&format!("/api/calibrations/{}", active.id))
        .await
        .map(Some)
}
