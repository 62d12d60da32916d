//! Slowing down password guessing: after a few failed logins for a name, that name is locked
//! for a while, the lock doubling with each further failure (up to a cap). A good login ends
//! it. Keyed by name, not by address: the observatory LAN may put everyone behind one, and
//! what is being guessed is an account's password. Names compare ignoring ASCII case, as the
//! user table does.
//!
//! An attempt counts as a failure from the moment it begins ([`LoginThrottle::begin`]) until a
//! good password clears it ([`LoginThrottle::succeeded`]): checking the password takes a
//! while, and a burst of parallel guesses must not all slip past the check before the first
//! of them is counted.
//!
//! Time is passed in (`now`), so the rules are tested without waiting.

use std::collections::HashMap;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Failures allowed before the first lock: room for typing mistakes.
pub const FREE_ATTEMPTS: u32 = 5;
/// The first lock; each further failure doubles it.
pub const FIRST_LOCK: Duration = Duration::from_secs(30);
/// The longest lock: an operator locked out by someone else's guessing waits at most this.
pub const MAX_LOCK: Duration = Duration::from_secs(15 * 60);
/// After this long without a failure a name starts counting afresh.
const FORGET_AFTER: Duration = Duration::from_secs(60 * 60);
/// Names remembered at most, so that guessing many made-up names cannot grow memory without
/// bound. When full, names whose lock has run out are forgotten first; a locked name never is
/// (flooding must not unlock an account), so a table full of locks refuses every login until
/// one runs out.
pub const MAX_NAMES: usize = 10_000;

#[derive(Debug, Clone, Copy)]
struct Failures {
    count: u32,
    last: Instant,
    locked_until: Option<Instant>,
}

impl Failures {
    fn locked_at(&self, now: Instant) -> Option<Duration> {
        self.locked_until
            .filter(|&until| until > now)
            .map(|until| until - now)
    }
}

/// Why an attempt may not even check its password now.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refusal {
    /// This name is locked for the time left.
    Locked(Duration),
    /// Every remembered name is locked (a flood of guesses): wait this long.
    Saturated(Duration),
}

/// The failed-login record of every name.
#[derive(Debug, Default)]
pub struct LoginThrottle {
    names: Mutex<HashMap<String, Failures>>,
}

impl LoginThrottle {
    /// Begins an attempt for `name`: refused while the name is locked; otherwise counted as a
    /// failure until [`Self::succeeded`], and returns the lock this failure starts, if any.
    pub fn begin(&self, name: &str, now: Instant) -> Result<Option<Duration>, Refusal> {
        let key = name.to_ascii_lowercase();
        let mut names = self.names.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(wait) = names.get(&key).and_then(|f| f.locked_at(now)) {
            return Err(Refusal::Locked(wait));
        }
        if names.len() >= MAX_NAMES && !names.contains_key(&key) {
            make_room(&mut names, now)?;
        }
        let entry = names.entry(key).or_insert(Failures {
            count: 0,
            last: now,
            locked_until: None,
        });
        if now.duration_since(entry.last) > FORGET_AFTER {
            entry.count = 0;
        }
        entry.count = entry.count.saturating_add(1);
        entry.last = now;
        let lock = lock_after(entry.count);
        entry.locked_until = lock.map(|lock| now + lock);
        Ok(lock)
    }

    /// A good password: the name's failures, this attempt's included, are forgotten.
    pub fn succeeded(&self, name: &str) {
        let mut names = self.names.lock().unwrap_or_else(|e| e.into_inner());
        names.remove(&name.to_ascii_lowercase());
    }

    #[cfg(test)]
    fn remembered(&self) -> usize {
        self.names.lock().map(|n| n.len()).unwrap_or(0)
    }
}

/// Forgets the unlocked name failing longest ago; refuses when every name is locked.
fn make_room(names: &mut HashMap<String, Failures>, now: Instant) -> Result<(), Refusal> {
    let unlocked = names
        .iter()
        .filter(|(_, f)| f.locked_at(now).is_none())
        .min_by_key(|(_, f)| f.last)
        .map(|(name, _)| name.clone());
    match unlocked {
        Some(name) => {
            names.remove(&name);
            Ok(())
        }
        None => {
            let soonest = names
                .values()
                .filter_map(|f| f.locked_at(now))
                .min()
                .unwrap_or(FIRST_LOCK);
            Err(Refusal::Saturated(soonest))
        }
    }
}

/// The lock after the `count`-th consecutive failure.
fn lock_after(count: u32) -> Option<Duration> {
    let over = count.checked_sub(FREE_ATTEMPTS)?;
    if over == 0 {
        return None;
    }
    let doublings = (over - 1).min(16);
    Some((FIRST_LOCK * 2u32.pow(doublings)).min(MAX_LOCK))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn five_mistakes_are_free_then_locks_double_up_to_the_cap() {
        let throttle = LoginThrottle::default();
        let t0 = Instant::now();
        for _ in 0..FREE_ATTEMPTS {
            assert_eq!(throttle.begin("anna", t0), Ok(None));
        }
        assert_eq!(
            throttle.begin("anna", t0),
            Ok(Some(Duration::from_secs(30)))
        );
        assert_eq!(
            throttle.begin("anna", t0 + Duration::from_secs(10)),
            Err(Refusal::Locked(Duration::from_secs(20)))
        );
        // Other names are not affected.
        assert_eq!(throttle.begin("bruno", t0), Ok(None));
        let t1 = t0 + Duration::from_secs(30);
        assert_eq!(
            throttle.begin("anna", t1),
            Ok(Some(Duration::from_secs(60)))
        );
        let t2 = t1 + Duration::from_secs(60);
        assert_eq!(
            throttle.begin("anna", t2),
            Ok(Some(Duration::from_secs(120)))
        );
        let mut t = t2;
        for _ in 0..10 {
            t += MAX_LOCK;
            throttle.begin("anna", t).expect("the lock ran out");
        }
        assert_eq!(throttle.begin("anna", t + MAX_LOCK), Ok(Some(MAX_LOCK)));
    }

    #[test]
    fn names_compare_ignoring_case() {
        let throttle = LoginThrottle::default();
        let t0 = Instant::now();
        for name in ["admin", "Admin", "ADMIN", "aDmin", "admiN"] {
            assert_eq!(throttle.begin(name, t0), Ok(None));
        }
        assert!(throttle.begin("AdMiN", t0).expect("sixth").is_some());
        assert!(matches!(
            throttle.begin("admin", t0),
            Err(Refusal::Locked(_))
        ));
    }

    #[test]
    fn a_burst_of_parallel_attempts_is_counted_before_any_password_is_checked() {
        // Every attempt begins before any of them finishes: the sixth already meets a lock.
        let throttle = LoginThrottle::default();
        let t0 = Instant::now();
        let outcomes: Vec<_> = (0..20).map(|_| throttle.begin("anna", t0)).collect();
        assert!(outcomes[..5].iter().all(|o| *o == Ok(None)));
        assert_eq!(outcomes[5], Ok(Some(FIRST_LOCK)));
        assert!(
            outcomes[6..]
                .iter()
                .all(|o| matches!(o, Err(Refusal::Locked(_))))
        );
    }

    #[test]
    fn a_good_login_forgets_the_failures() {
        let throttle = LoginThrottle::default();
        let t0 = Instant::now();
        for _ in 0..FREE_ATTEMPTS {
            throttle.begin("anna", t0).expect("free");
        }
        throttle.succeeded("Anna");
        assert_eq!(throttle.begin("anna", t0), Ok(None));
    }

    #[test]
    fn failures_long_ago_start_the_count_afresh() {
        let throttle = LoginThrottle::default();
        let t0 = Instant::now();
        for _ in 0..FREE_ATTEMPTS + 3 {
            let _ = throttle.begin("anna", t0);
        }
        let much_later = t0 + FORGET_AFTER * 2;
        assert_eq!(throttle.begin("anna", much_later), Ok(None));
    }

    #[test]
    fn a_flood_of_names_neither_grows_memory_nor_unlocks_a_locked_name() {
        let throttle = LoginThrottle::default();
        let t0 = Instant::now();
        for _ in 0..=FREE_ATTEMPTS {
            let _ = throttle.begin("admin", t0);
        }
        for i in 0..MAX_NAMES + 500 {
            let _ = throttle.begin(&format!("made-up-{i}"), t0);
        }
        assert_eq!(throttle.remembered(), MAX_NAMES);
        assert!(matches!(
            throttle.begin("admin", t0 + Duration::from_secs(1)),
            Err(Refusal::Locked(_))
        ));

        // A table full of locked names refuses newcomers until a lock runs out.
        let full = LoginThrottle::default();
        for i in 0..MAX_NAMES {
            for _ in 0..=FREE_ATTEMPTS {
                let _ = full.begin(&format!("n{i}"), t0);
            }
        }
        assert_eq!(full.begin("anna", t0), Err(Refusal::Saturated(FIRST_LOCK)));
        assert_eq!(full.begin("anna", t0 + FIRST_LOCK), Ok(None));
    }
}
