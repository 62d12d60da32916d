//! Slowing down password guessing: after a few failed logins for a name, that name is locked
//! for a while, the lock doubling with each further failure (up to a cap). A good login ends
//! it. Keyed by name, not by address: the observatory LAN may put everyone behind one, and
//! what is being guessed is an account's password.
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
/// Names remembered at most; beyond, the oldest entry is forgotten (guessing many random names
/// must not grow memory without bound).
const MAX_NAMES: usize = 10_000;

#[derive(Debug, Clone, Copy)]
struct Failures {
    count: u32,
    last: Instant,
    locked_until: Option<Instant>,
}

/// The failed-login record of every name.
#[derive(Debug, Default)]
pub struct LoginThrottle {
    names: Mutex<HashMap<String, Failures>>,
}

impl LoginThrottle {
    /// `Err(wait)` while `name` is locked: the time left.
    pub fn check(&self, name: &str, now: Instant) -> Result<(), Duration> {
        let names = self.names.lock().unwrap_or_else(|e| e.into_inner());
        match names.get(name).and_then(|f| f.locked_until) {
            Some(until) if until > now => Err(until - now),
            _ => Ok(()),
        }
    }

    /// Records a failed login; returns the lock it starts, if any.
    pub fn failed(&self, name: &str, now: Instant) -> Option<Duration> {
        let mut names = self.names.lock().unwrap_or_else(|e| e.into_inner());
        if names.len() >= MAX_NAMES
            && !names.contains_key(name)
            && let Some(oldest) = names
                .iter()
                .min_by_key(|(_, f)| f.last)
                .map(|(n, _)| n.clone())
        {
            names.remove(&oldest);
        }
        let entry = names.entry(name.to_string()).or_insert(Failures {
            count: 0,
            last: now,
            locked_until: None,
        });
        // A lock that ran out and a quiet hour after it: start counting afresh.
        if now.duration_since(entry.last) > MAX_LOCK * 4 {
            entry.count = 0;
        }
        entry.count += 1;
        entry.last = now;
        let lock = lock_after(entry.count);
        entry.locked_until = lock.map(|lock| now + lock);
        lock
    }

    /// A good login: the name's failures are forgotten.
    pub fn succeeded(&self, name: &str) {
        let mut names = self.names.lock().unwrap_or_else(|e| e.into_inner());
        names.remove(name);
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
            assert_eq!(throttle.failed("anna", t0), None);
            assert_eq!(throttle.check("anna", t0), Ok(()));
        }
        assert_eq!(throttle.failed("anna", t0), Some(Duration::from_secs(30)));
        assert_eq!(
            throttle.check("anna", t0 + Duration::from_secs(10)),
            Err(Duration::from_secs(20))
        );
        assert_eq!(throttle.check("anna", t0 + Duration::from_secs(30)), Ok(()));
        // Other names are not affected.
        assert_eq!(throttle.check("bruno", t0), Ok(()));
        let t1 = t0 + Duration::from_secs(31);
        assert_eq!(throttle.failed("anna", t1), Some(Duration::from_secs(60)));
        assert_eq!(throttle.failed("anna", t1), Some(Duration::from_secs(120)));
        for _ in 0..10 {
            throttle.failed("anna", t1);
        }
        assert_eq!(throttle.failed("anna", t1), Some(MAX_LOCK));
    }

    #[test]
    fn a_good_login_forgets_the_failures() {
        let throttle = LoginThrottle::default();
        let t0 = Instant::now();
        for _ in 0..FREE_ATTEMPTS {
            throttle.failed("anna", t0);
        }
        throttle.succeeded("anna");
        assert_eq!(throttle.failed("anna", t0), None);
    }

    #[test]
    fn failures_long_ago_start_the_count_afresh() {
        let throttle = LoginThrottle::default();
        let t0 = Instant::now();
        for _ in 0..FREE_ATTEMPTS + 3 {
            throttle.failed("anna", t0);
        }
        let much_later = t0 + MAX_LOCK * 5;
        assert_eq!(throttle.check("anna", much_later), Ok(()));
        assert_eq!(throttle.failed("anna", much_later), None);
    }
}
