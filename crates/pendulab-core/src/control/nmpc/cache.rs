//! What a controller's settings fix, computed once per process for every controller
//! built with them: an analysis builds thousands, one per starting state.

#[allow(unused_imports)]
use crate::prelude::*;
#[cfg(feature = "std")]
use std::sync::Mutex;

/// A small map from a settings key to what they fix, remembering the last computed.
#[cfg(feature = "std")]
pub(super) struct SettingsCache<V> {
    entries: Mutex<Vec<(String, V)>>,
    len: usize,
}

/// Without `std` (a board builds one controller) nothing is remembered.
#[cfg(not(feature = "std"))]
pub(super) struct SettingsCache<V>(core::marker::PhantomData<fn() -> V>);

#[cfg(not(feature = "std"))]
impl<V> SettingsCache<V> {
    /// A cache that remembers nothing.
    pub(super) const fn new(_len: usize) -> Self {
        Self(core::marker::PhantomData)
    }

    /// `compute()`.
    pub(super) fn get_or_compute(&self, _key: String, compute: impl FnOnce() -> V) -> V {
        compute()
    }
}

#[cfg(feature = "std")]
impl<V: Clone> SettingsCache<V> {
    /// A cache remembering the last `len` settings.
    pub(super) const fn new(len: usize) -> Self {
        Self {
            entries: Mutex::new(Vec::new()),
            len,
        }
    }

    /// The value remembered for `key`, else `compute()` (remembered). The lock is not
    /// held while computing, so two threads may both compute a new key once.
    pub(super) fn get_or_compute(&self, key: String, compute: impl FnOnce() -> V) -> V {
        if let Some(v) = self.get(&key) {
            return v;
        }
        let v = compute();
        let mut entries = self.entries.lock().unwrap_or_else(|e| e.into_inner());
        entries.retain(|(k, _)| *k != key);
        entries.insert(0, (key, v.clone()));
        entries.truncate(self.len);
        v
    }

    fn get(&self, key: &str) -> Option<V> {
        let entries = self.entries.lock().unwrap_or_else(|e| e.into_inner());
        entries
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.clone())
    }
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::SettingsCache;

    #[test]
    fn computes_once_per_key_and_forgets_the_oldest() {
        let cache = SettingsCache::<u32>::new(2);
        let calls = std::cell::Cell::new(0);
        let get = |key: &str, v: u32| {
            cache.get_or_compute(key.to_string(), || {
                calls.set(calls.get() + 1);
                v
            })
        };
        assert_eq!(get("a", 1), 1);
        assert_eq!(get("a", 99), 1, "remembered, not recomputed");
        assert_eq!(get("b", 2), 2);
        assert_eq!(get("c", 3), 3);
        // "a" was the first computed of three with room for two.
        assert_eq!(get("a", 4), 4);
        assert_eq!(calls.get(), 4);
    }
}
