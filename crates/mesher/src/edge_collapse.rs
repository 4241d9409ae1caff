//! Edge collapses on a face's triangulation, shared by the needles' removal (`needles`) and the
//! unfolding (`unfold`): which triangles lie around each vertex, which are still alive, and a
//! collapse that keeps the mesh a manifold.

/// The triangles around each vertex of a triangulation being simplified by edge collapses, and
/// which triangles are still alive (a collapse kills the two on its edge).
pub(crate) struct Stars {
    of_vertex: rustc_hash::FxHashMap<usize, Vec<usize>>,
    /// Per triangle of the list given to `new`: not yet removed by a collapse.
    pub alive: Vec<bool>,
}

impl Stars {
    pub(crate) fn new(tris: &[[usize; 3]]) -> Self {
        let mut of_vertex: rustc_hash::FxHashMap<usize, Vec<usize>> = rustc_hash::FxHashMap::default();
        for (t, tri) in tris.iter().enumerate() {
            for &v in tri {
                of_vertex.entry(v).or_default().push(t);
            }
        }
        Stars { of_vertex, alive: vec![true; tris.len()] }
    }

    /// The live triangles around `v`.
    pub(crate) fn around(&self, v: usize) -> Vec<usize> {
        self.of_vertex.get(&v).map_or_else(Vec::new, |l| l.iter().copied().filter(|&s| self.alive[s]).collect())
    }

    /// Moves vertex `v` onto `w` (an edge of the mesh) when the mesh stays a manifold (the link
    /// condition) and `accept` takes the triangles that keep their area, as they would become.
    /// Returns whether it did.
    pub(crate) fn collapse(
        &mut self,
        tris: &mut [[usize; 3]],
        v: usize,
        w: usize,
        accept: &dyn Fn(&[[usize; 3]]) -> bool,
    ) -> bool {
        let around_v = self.around(v);
        let around_w = self.around(w);
        if !around_v.iter().any(|&s| tris[s].contains(&w)) {
            return false;
        }
        // Link condition: the vertices adjacent to both ends are exactly the apexes of the
        // triangles on the edge.
        let neighbours = |tt: &[usize], x: usize| -> Vec<usize> {
            let mut n: Vec<usize> = tt.iter().flat_map(|&s| tris[s]).filter(|&y| y != x).collect();
            n.sort_unstable();
            n.dedup();
            n
        };
        let (nv, nw) = (neighbours(&around_v, v), neighbours(&around_w, w));
        let mut common: Vec<usize> = nv.iter().copied().filter(|x| nw.contains(x) && *x != v && *x != w).collect();
        common.sort_unstable();
        let mut apexes: Vec<usize> = around_v
            .iter()
            .filter(|&&s| tris[s].contains(&w))
            .flat_map(|&s| tris[s])
            .filter(|&y| y != v && y != w)
            .collect();
        apexes.sort_unstable();
        apexes.dedup();
        if common != apexes {
            return false;
        }
        let changed: Vec<[usize; 3]> = around_v
            .iter()
            .filter(|&&s| !tris[s].contains(&w))
            .map(|&s| tris[s].map(|x| if x == v { w } else { x }))
            .collect();
        if !accept(&changed) {
            return false;
        }
        for &s in &around_v {
            if tris[s].contains(&w) {
                self.alive[s] = false;
            } else {
                for x in tris[s].iter_mut() {
                    if *x == v {
                        *x = w;
                    }
                }
                self.of_vertex.entry(w).or_default().push(s);
            }
        }
        self.of_vertex.insert(v, Vec::new());
        true
    }

    /// Drops the triangles collapses removed (or whatever is kept per triangle, in their order).
    pub(crate) fn retain_alive<T>(&self, tris: &mut Vec<T>) {
        let mut i = 0;
        tris.retain(|_| {
            i += 1;
            self.alive[i - 1]
        });
    }
}
