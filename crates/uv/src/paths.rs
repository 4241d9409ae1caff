//! Shortest paths on the edge graph of a chart (Dijkstra, deterministic tie-breaking by
//! vertex id), used to place cuts and to split charts.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use crate::geom::{dist3, V3};

/// Undirected weighted vertex graph in compressed rows.
pub(crate) struct Graph {
    start: Vec<usize>,
    adj: Vec<(u32, f64)>,
}

#[derive(PartialEq)]
struct Item(f64, u32);
impl Eq for Item {}
impl Ord for Item {
    fn cmp(&self, o: &Self) -> Ordering {
        // Min-heap on distance, then on vertex id.
        o.0.total_cmp(&self.0).then_with(|| o.1.cmp(&self.1))
    }
}
impl PartialOrd for Item {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

impl Graph {
    /// Graph of the given undirected edges, weighted by 3D length.
    pub(crate) fn new(nv: usize, edges: &[(u32, u32)], positions: &[V3]) -> Self {
        let mut deg = vec![0usize; nv + 1];
        for &(a, b) in edges {
            deg[a as usize] += 1;
            deg[b as usize] += 1;
        }
        let mut start = vec![0usize; nv + 1];
        for v in 0..nv {
            start[v + 1] = start[v] + deg[v];
        }
        let mut fill = start.clone();
        let mut adj = vec![(0u32, 0.0f64); start[nv]];
        for &(a, b) in edges {
            let w = dist3(positions[a as usize], positions[b as usize]);
            adj[fill[a as usize]] = (b, w);
            fill[a as usize] += 1;
            adj[fill[b as usize]] = (a, w);
            fill[b as usize] += 1;
        }
        for v in 0..nv {
            adj[start[v]..start[v + 1]].sort_unstable_by_key(|x| x.0);
        }
        Self { start, adj }
    }

    /// Multi-source Dijkstra. Stops when a vertex with `is_target` is settled and returns it;
    /// `dist` and `pred` hold the tree. With no target (`None` returned), runs to completion.
    pub(crate) fn dijkstra(
        &self,
        sources: &[u32],
        is_target: &dyn Fn(u32) -> bool,
        dist: &mut Vec<f64>,
        pred: &mut Vec<u32>,
    ) -> Option<u32> {
        let mut search = Search::reusing(std::mem::take(dist), std::mem::take(pred), self.start.len() - 1);
        for &s in sources {
            search.add_source(s);
        }
        let found = self.resume(&mut search, is_target);
        (*dist, *pred) = (search.dist, search.pred);
        found
    }

    /// Goes on with `search` until a vertex with `is_target` is settled (returned), or to
    /// completion (`None`).
    pub(crate) fn resume(&self, search: &mut Search, is_target: &dyn Fn(u32) -> bool) -> Option<u32> {
        let Search { dist, pred, heap } = search;
        while let Some(Item(d, v)) = heap.pop() {
            if d > dist[v as usize] {
                continue;
            }
            if is_target(v) {
                // Put back, unrelaxed: the search stands as it was before this pop, so that a
                // resume relaxes it (a target that is a source already is pushed by nothing else).
                heap.push(Item(d, v));
                return Some(v);
            }
            for &(w, l) in &self.adj[self.start[v as usize]..self.start[v as usize + 1]] {
                let nd = d + l;
                if nd < dist[w as usize] {
                    dist[w as usize] = nd;
                    pred[w as usize] = v;
                    heap.push(Item(nd, w));
                } else if nd == dist[w as usize] && pred[w as usize] != u32::MAX {
                    // A tie goes to the predecessor first in (distance, vertex) order, which is
                    // the one a search from scratch keeps: a resumed search can reach a vertex
                    // settled in an earlier round by a path of the same length from a new
                    // source that comes first. (From scratch, vertices are relaxed in that order
                    // and this never changes a predecessor.)
                    let p = pred[w as usize];
                    if Item(d, v) > Item(dist[p as usize], p) {
                        pred[w as usize] = v;
                    }
                }
            }
        }
        None
    }
}

/// A multi-source Dijkstra that takes more sources as it goes: a source only lowers
/// distances, so the search resumes from where it stopped, the new sources at 0 (the vertices
/// they bring nearer are settled again), instead of starting over.
pub(crate) struct Search {
    pub dist: Vec<f64>,
    pub pred: Vec<u32>,
    heap: BinaryHeap<Item>,
}

impl Search {
    /// A search on `nv` vertices with no source yet.
    pub(crate) fn new(nv: usize) -> Self {
        Search::reusing(Vec::new(), Vec::new(), nv)
    }

    /// [`Search::new`] in the given buffers (their contents are dropped, their room kept).
    fn reusing(mut dist: Vec<f64>, mut pred: Vec<u32>, nv: usize) -> Self {
        dist.clear();
        dist.resize(nv, f64::INFINITY);
        pred.clear();
        pred.resize(nv, u32::MAX);
        Search { dist, pred, heap: BinaryHeap::new() }
    }

    /// Makes `v` a source (a vertex that is one already is left as it is).
    pub(crate) fn add_source(&mut self, v: u32) {
        let i = v as usize;
        if self.dist[i] == 0.0 && self.pred[i] == u32::MAX {
            return;
        }
        self.dist[i] = 0.0;
        self.pred[i] = u32::MAX;
        self.heap.push(Item(0.0, v));
    }
}

/// Follows `pred` from `v` back to a source; returns the path's edges.
pub(crate) fn path_edges(pred: &[u32], mut v: u32) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    while pred[v as usize] != u32::MAX {
        let p = pred[v as usize];
        out.push((p, v));
        v = p;
    }
    out
}

/// The settled vertex farthest from the sources (lowest id among ties), if any is finite.
pub(crate) fn farthest(dist: &[f64]) -> Option<u32> {
    let mut best: Option<(f64, u32)> = None;
    for (v, &d) in dist.iter().enumerate() {
        if d.is_finite() && best.is_none_or(|(bd, _)| d > bd) {
            best = Some((d, v as u32));
        }
    }
    best.map(|b| b.1)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Seams grown target by target from `sources`: the search resumed with each path's
    /// vertices as sources finds the same targets, at the same distance (to the bit) and by
    /// the same paths, as a search started over from all the sources each time.
    fn resumed_is_started_over(graph: &Graph, nv: usize, sources: &[u32], targets: &[u32]) -> Result<(), String> {
        let mut sources = sources.to_vec();
        let mut search = Search::new(nv);
        for &s in &sources {
            search.add_source(s);
        }
        let mut left = targets.to_vec();
        let (mut dist, mut pred) = (Vec::new(), Vec::new());
        while !left.is_empty() {
            let fresh = graph.dijkstra(&sources, &|v| left.contains(&v), &mut dist, &mut pred);
            let resumed = graph.resume(&mut search, &|v| left.contains(&v));
            if fresh != resumed {
                return Err(format!("target {resumed:?}, from scratch {fresh:?}"));
            }
            let t = fresh.ok_or("a target out of reach")?;
            // (Only the target's: a search stopped at its target has reached different vertices
            // beyond it.)
            if dist[t as usize].to_bits() != search.dist[t as usize].to_bits() {
                return Err(format!("the distance to {t} differs"));
            }
            let path = path_edges(&pred, t);
            if path != path_edges(&search.pred, t) {
                return Err(format!("paths to {t} differ: {path:?}, resumed {:?}", path_edges(&search.pred, t)));
            }
            left.retain(|&v| v != t);
            for (a, b) in path {
                sources.extend([a, b]);
                search.add_source(a);
                search.add_source(b);
            }
            sources.sort_unstable();
            sources.dedup();
        }
        Ok(())
    }

    /// An `n` × `n` grid with diagonals, its rows bent by `jitter` (0: every length 1 or √2,
    /// and many paths of exactly the same length).
    fn grid(n: u32, jitter: f64) -> Graph {
        let id = |i: u32, j: u32| i * n + j;
        let positions: Vec<V3> = (0..n * n)
            .map(|v| {
                let (i, j) = (f64::from(v / n), f64::from(v % n));
                [i + jitter * (j * 0.7).sin(), j + jitter * (i * 1.3).cos(), jitter * (i * j * 0.05).sin()]
            })
            .collect();
        let mut edges = Vec::new();
        for i in 0..n {
            for j in 0..n {
                if i + 1 < n {
                    edges.push((id(i, j), id(i + 1, j)));
                }
                if j + 1 < n {
                    edges.push((id(i, j), id(i, j + 1)));
                }
                if i + 1 < n && j + 1 < n {
                    edges.push((id(i, j), id(i + 1, j + 1)));
                }
            }
        }
        Graph::new((n * n) as usize, &edges, &positions)
    }

    #[test]
    fn a_resumed_search_is_the_search_started_over() -> Result<(), String> {
        let n = 24u32;
        let id = |i: u32, j: u32| i * n + j;
        let row0: Vec<u32> = (0..n).map(|j| id(0, j)).collect();
        // The last target is a source already.
        let targets = [id(12, 12), id(5, 17), id(18, 6), id(9, 9), id(20, 20), id(0, 3)];
        for jitter in [0.3, 0.0] {
            resumed_is_started_over(&grid(n, jitter), (n * n) as usize, &row0, &targets)?;
        }
        // Two paths of length 3 to w = 5 in the second round: from the new source q = 0 (it
        // comes first) and by p = 1, settled in the first round (a resumed search that keeps
        // p's path as it was differs from one started over).
        let positions: Vec<V3> =
            vec![[2.0, 2.0, 0.0], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0; 3], [0.0, 1.0, 0.0], [2.0, 1.0, 0.0]];
        let small = Graph::new(6, &[(3, 4), (4, 2), (3, 1), (1, 5), (2, 0), (0, 5)], &positions);
        resumed_is_started_over(&small, 6, &[3], &[2, 5])?;
        // A target that is a source: the search goes on from it.
        resumed_is_started_over(&small, 6, &[3], &[3, 5])
    }
}
