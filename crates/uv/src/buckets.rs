//! Items laid out by key in one array (a counting sort): what a vector per key would hold,
//! without an allocation per key. A vector per key was an allocation per row of every
//! rasterisation and per cell of every segment grid (see `raster_pack.rs`, `segments.rs`).

/// Items grouped by key: key k's are `items[start[k]..start[k + 1]]`, in the order given.
pub(crate) struct Buckets<T> {
    /// Where each key's items start, and one past the last key's end.
    pub start: Vec<usize>,
    /// The items, key after key.
    pub items: Vec<T>,
}

impl<T: Copy + Default> Buckets<T> {
    /// Lays out `pairs` (key, item) for keys below `n`, each key's in the order given. `keys`
    /// yields the keys of `pairs` (any order: it is only counted), and is read to its end
    /// before `pairs` is read: a first pass, so that an item costly to make (a crossing's
    /// abscissa) is made once, and one that may sum on the side (the Laplacian's diagonal).
    #[inline]
    pub(crate) fn new(n: usize, keys: impl Iterator<Item = usize>, pairs: impl Iterator<Item = (usize, T)>) -> Self {
        let mut start = vec![0usize; n + 1];
        for k in keys {
            start[k + 1] += 1;
        }
        for k in 0..n {
            start[k + 1] += start[k];
        }
        let mut next = start[..n].to_vec();
        let mut items = vec![T::default(); start[n]];
        for (k, v) in pairs {
            items[next[k]] = v;
            next[k] += 1;
        }
        debug_assert!(next.iter().zip(&start[1..]).all(|(a, b)| a == b), "keys and pairs disagree");
        Buckets { start, items }
    }
}

impl<T> Buckets<T> {
    /// Key `k`'s items, to sort or change.
    pub(crate) fn get_mut(&mut self, k: usize) -> &mut [T] {
        &mut self.items[self.start[k]..self.start[k + 1]]
    }

    /// Each key's items, key after key.
    pub(crate) fn iter(&self) -> impl Iterator<Item = &[T]> {
        self.start.windows(2).map(|w| &self.items[w[0]..w[1]])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The buckets hold what a vector per key filled in order would, empty keys included.
    #[test]
    fn buckets_are_a_vector_per_key() {
        let pairs = [(3usize, 'a'), (0, 'b'), (3, 'c'), (1, 'd'), (3, 'e'), (0, 'f')];
        let b = Buckets::new(5, pairs.iter().map(|p| p.0), pairs.iter().copied());
        let mut per_key: Vec<Vec<char>> = vec![Vec::new(); 5];
        for &(k, v) in &pairs {
            per_key[k].push(v);
        }
        assert_eq!(b.iter().map(<[char]>::to_vec).collect::<Vec<_>>(), per_key);
        assert_eq!(b.start, [0, 2, 3, 3, 6, 6]);
    }
}
