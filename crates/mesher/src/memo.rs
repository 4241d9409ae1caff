//! A value computed once per key while one face is meshed: surface samples that refinement, the
//! collapses, the unfolding and the final measure would otherwise take again for the same
//! triangle or the same side (no vertex is removed from a face's triangulation, so spade's
//! vertex handles are stable and a handle pair or triple names the same points for the whole
//! of the face's meshing).

use rustc_hash::FxHashMap;
use std::cell::RefCell;
use std::hash::Hash;

/// Values by key, computed on first use. Shared by the closures of one face's meshing (hence
/// the `RefCell`); the borrow is not held while a value is computed.
pub(crate) struct Memo<K, V> {
    values: RefCell<FxHashMap<K, V>>,
}

impl<K: Hash + Eq, V: Copy> Memo<K, V> {
    pub fn new() -> Self {
        Memo { values: RefCell::new(FxHashMap::default()) }
    }

    /// The value of `key`, from `compute` the first time. An error is passed on and not kept.
    pub fn get_or<E>(&self, key: K, compute: impl FnOnce() -> Result<V, E>) -> Result<V, E> {
        if let Some(&v) = self.values.borrow().get(&key) {
            return Ok(v);
        }
        let v = compute()?;
        self.values.borrow_mut().insert(key, v);
        Ok(v)
    }

    /// [`Memo::get_or`] for a computation that cannot fail.
    pub fn get(&self, key: K, compute: impl FnOnce() -> V) -> V {
        match self.get_or::<std::convert::Infallible>(key, || Ok(compute())) {
            Ok(v) => v,
            Err(never) => match never {},
        }
    }
}

/// A side's key, the same whichever way round the side is walked.
pub(crate) fn side_key(a: usize, b: usize) -> (usize, usize) {
    if a < b {
        (a, b)
    } else {
        (b, a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn computes_once_and_does_not_keep_errors() -> Result<(), Box<dyn std::error::Error>> {
        let memo: Memo<(usize, usize), f64> = Memo::new();
        let calls = std::cell::Cell::new(0);
        let f = || {
            calls.set(calls.get() + 1);
            Ok::<f64, ()>(2.5)
        };
        assert_eq!(memo.get_or(side_key(3, 1), f), Ok(2.5));
        assert_eq!(memo.get_or(side_key(1, 3), f), Ok(2.5));
        assert_eq!(calls.get(), 1);
        assert_eq!(memo.get_or((5, 6), || Err::<f64, &str>("no")), Err("no"));
        assert_eq!(memo.get((5, 6), || 1.0), 1.0);
        Ok(())
    }
}
