//! Intrinsic geometry of a chart (mollified edge lengths, corner angles, cotan weights) and
//! the Dirichlet cotan Laplacian `L_II`, factorised once with faer's sparse Cholesky
//! (supernodal/simplicial LLᵀ with AMD ordering) and reused for every solve of the chart.

use faer::linalg::solvers::Solve;
use faer::sparse::SparseColMat;
use faer::{Mat, Side};
use rustc_hash::FxHashMap;

use crate::buckets::Buckets;
use crate::error::UvError;
use crate::geom::{dist3, V3};

/// Relative margin of the triangle inequality after mollification (BFF v1.6 uses 1e-6 of
/// the mean edge length).
const MOLLIFY_MARGIN: f64 = 1e-6;

/// No twin: a boundary half-edge, one of an edge of more than two triangles, or one of two
/// triangles of opposite orientation (see [`Intrinsic::delaunay`]).
const NONE: u32 = u32::MAX;

/// Intrinsic data per triangle. Slot `k` is the edge from corner `k` to corner `k + 1`,
/// opposite corner `k + 2`.
#[derive(Clone)]
pub(crate) struct Intrinsic {
    /// Mollified edge lengths per slot.
    pub lengths: Vec<[f64; 3]>,
    /// ½·cot of the angle opposite each slot's edge. (The corner angles are not kept: only the
    /// angle sums need them, and their arctangents were a tenth of the unwrapping's time when
    /// every triangulation computed them.)
    pub weights: Vec<[f64; 3]>,
}

impl Intrinsic {
    pub(crate) fn new(positions: &[V3], tris: &[[u32; 3]]) -> Self {
        let mut lengths: Vec<[f64; 3]> = tris
            .iter()
            .map(|t| [0, 1, 2].map(|k| dist3(positions[t[k] as usize], positions[t[(k + 1) % 3] as usize])))
            .collect();
        let mean = lengths.iter().flatten().sum::<f64>() / (3 * tris.len().max(1)) as f64;
        let delta = MOLLIFY_MARGIN * mean.max(f64::MIN_POSITIVE);
        let mut eps = 0.0f64;
        for l in &lengths {
            for k in 0..3 {
                eps = eps.max(delta - (l[k] + l[(k + 1) % 3] - l[(k + 2) % 3]));
            }
        }
        if eps > 0.0 {
            for l in &mut lengths {
                for x in l.iter_mut() {
                    *x += eps;
                }
            }
        }
        Self::from_lengths(lengths)
    }

    /// Cotan weights of triangles with the given edge lengths per slot.
    fn from_lengths(lengths: Vec<[f64; 3]>) -> Self {
        let weights = lengths
            .iter()
            .map(|l| {
                let (area4, cosn) = corner_terms(l);
                // Slot (k+1)'s edge is opposite corner k.
                let mut w = [0.0; 3];
                for k in 0..3 {
                    w[(k + 1) % 3] = 0.5 * cosn[k] / area4;
                }
                w
            })
            .collect();
        Self { lengths, weights }
    }

    /// The intrinsic Delaunay triangulation of the same vertices and metric: interior edges
    /// whose opposite angles sum above π (negative cotan weight) are flipped, with the new
    /// edge's length from the unfolded pair, until none is left (or a flip would duplicate
    /// an edge). Boundary edges, vertex angle sums and the flat metric are unchanged, and the
    /// cotan Laplacian becomes an M-matrix: slivers and needles of a CAD mesh no longer
    /// amplify small curvature errors in the harmonic extension. Returns the triangles.
    pub(crate) fn delaunay(&self, tris: &[[u32; 3]]) -> (Vec<[u32; 3]>, Self) {
        let mut tris = tris.to_vec();
        let mut lengths = self.lengths.clone();
        let key = |a: u32, b: u32| (u64::from(a.min(b)) << 32) | u64::from(a.max(b));
        // Half-edge 3t + k is slot k of triangle t; `twin` pairs the two half-edges of an
        // interior edge (NONE on the boundary, on an edge of more than two triangles, and
        // between two triangles of opposite orientation: none of those is flipped). `edges`
        // holds every undirected edge, for the test that a flip does not duplicate one.
        let nh = 3 * tris.len();
        let mut twin = vec![NONE; nh];
        let mut edges: FxHashMap<u64, (u32, u8)> = FxHashMap::default();
        edges.reserve(nh);
        for (t, tri) in tris.iter().enumerate() {
            for k in 0..3 {
                let h = (3 * t + k) as u32;
                let e = edges.entry(key(tri[k], tri[(k + 1) % 3])).or_insert((h, 0));
                e.1 = e.1.saturating_add(1);
                if e.1 == 2 {
                    twin[e.0 as usize] = h;
                    twin[h as usize] = e.0;
                } else if e.1 == 3 {
                    let first = e.0 as usize;
                    let second = twin[first] as usize;
                    twin[first] = NONE;
                    twin[second] = NONE;
                }
            }
        }
        // The start vertex of a half-edge, and the next half-edge of its triangle.
        let vertex = |tris: &[[u32; 3]], h: u32| tris[h as usize / 3][h as usize % 3];
        let next = |h: u32| 3 * (h / 3) + (h % 3 + 1) % 3;
        for h in 0..nh as u32 {
            let o = twin[h as usize];
            if o != NONE && vertex(&tris, o) != vertex(&tris, next(h)) {
                twin[h as usize] = NONE;
                twin[o as usize] = NONE;
            }
        }
        let mut queued = vec![false; nh];
        let mut stack: Vec<u32> = Vec::with_capacity(nh / 2);
        for h in 0..nh as u32 {
            if twin[h as usize] != NONE && h < twin[h as usize] {
                stack.push(h);
                queued[h as usize] = true;
            }
        }
        let cot_opposite = |l: &[f64; 3], k: usize| {
            // Cotangent of the angle opposite slot k's edge.
            let (opp, e1, e2) = (l[k], l[(k + 1) % 3], l[(k + 2) % 3]);
            let s = 0.5 * (opp + e1 + e2);
            let area = (s * (s - opp) * (s - e1) * (s - e2)).max(0.0).sqrt();
            (e1 * e1 + e2 * e2 - opp * opp) / (4.0 * area).max(f64::MIN_POSITIVE)
        };
        let mut budget = 50 * tris.len() + 100;
        while let Some(h) = stack.pop() {
            queued[h as usize] = false;
            if budget == 0 {
                break;
            }
            let h2 = twin[h as usize];
            if h2 == NONE {
                continue;
            }
            let (t1, k1, t2, k2) = (h as usize / 3, h as usize % 3, h2 as usize / 3, h2 as usize % 3);
            let (l1, l2) = (lengths[t1], lengths[t2]);
            if cot_opposite(&l1, k1) + cot_opposite(&l2, k2) >= -1e-12 {
                continue;
            }
            // t1 = (a, b, c), t2 = (b, a, d) with slot k1 = a→b, k2 = b→a.
            let (a, b, c) = (tris[t1][k1], tris[t1][(k1 + 1) % 3], tris[t1][(k1 + 2) % 3]);
            let d = tris[t2][(k2 + 2) % 3];
            if c == d || edges.contains_key(&key(c, d)) {
                continue;
            }
            let lab = l1[k1];
            let (lbc, lca) = (l1[(k1 + 1) % 3], l1[(k1 + 2) % 3]);
            let (lad, ldb) = (l2[(k2 + 1) % 3], l2[(k2 + 2) % 3]);
            // Unfold: a = (0,0), b = (lab,0), c above, d below.
            let cx = (lca * lca + lab * lab - lbc * lbc) / (2.0 * lab);
            let cy = (lca * lca - cx * cx).max(0.0).sqrt();
            let dx = (lad * lad + lab * lab - ldb * ldb) / (2.0 * lab);
            let dy = -(lad * lad - dx * dx).max(0.0).sqrt();
            let lcd = ((cx - dx).powi(2) + (cy - dy).powi(2)).sqrt();
            if !(lcd.is_finite() && lcd > 0.0) {
                continue;
            }
            budget -= 1;
            // The outer half-edges' twins: b→c and c→a of t1, a→d and d→b of t2.
            let slot = |t: usize, k: usize| twin[3 * t + k % 3];
            let (o_bc, o_ca, o_ad, o_db) = (slot(t1, k1 + 1), slot(t1, k1 + 2), slot(t2, k2 + 1), slot(t2, k2 + 2));
            // New t1 = (c, a, d): slots c→a, a→d, d→c; new t2 = (d, b, c): d→b, b→c, c→d.
            tris[t1] = [c, a, d];
            lengths[t1] = [lca, lad, lcd];
            tris[t2] = [d, b, c];
            lengths[t2] = [ldb, lbc, lcd];
            let (b1, b2) = (3 * t1 as u32, 3 * t2 as u32);
            for (new, o) in [(b1, o_ca), (b1 + 1, o_ad), (b2, o_db), (b2 + 1, o_bc)] {
                twin[new as usize] = o;
                if o != NONE {
                    twin[o as usize] = new;
                }
            }
            twin[b1 as usize + 2] = b2 + 2;
            twin[b2 as usize + 2] = b1 + 2;
            edges.remove(&key(a, b));
            edges.insert(key(c, d), (b1 + 2, 2));
            for new in [b1, b1 + 1, b2, b2 + 1] {
                let o = twin[new as usize];
                if o != NONE && !queued[new as usize] && !queued[o as usize] {
                    queued[new as usize] = true;
                    stack.push(new);
                }
            }
        }
        (tris, Self::from_lengths(lengths))
    }

    /// `out = L x` for the positive semi-definite cotan Laplacian.
    pub(crate) fn apply(&self, tris: &[[u32; 3]], x: &[f64], out: &mut [f64]) {
        out.iter_mut().for_each(|o| *o = 0.0);
        for (t, w) in tris.iter().zip(&self.weights) {
            for k in 0..3 {
                let (i, j) = (t[k] as usize, t[(k + 1) % 3] as usize);
                let d = w[k] * (x[i] - x[j]);
                out[i] += d;
                out[j] -= d;
            }
        }
    }

    /// Angle sum at each vertex.
    pub(crate) fn angle_sums(&self, tris: &[[u32; 3]], nv: usize) -> Vec<f64> {
        let mut s = vec![0.0; nv];
        for (t, l) in tris.iter().zip(&self.lengths) {
            let (area4, cosn) = corner_terms(l);
            for k in 0..3 {
                s[t[k] as usize] += area4.atan2(cosn[k]);
            }
        }
        s
    }
}

/// Of a triangle with edge lengths `l` per slot: four times its area (Heron's, at least the
/// least positive number) and, per corner k (between the edges of slots k and k + 2, opposite
/// slot k + 1's), 2·l_k·l_{k+2}·cos of its angle.
fn corner_terms(l: &[f64; 3]) -> (f64, [f64; 3]) {
    let (a, b, c) = (l[0], l[1], l[2]);
    let s = 0.5 * (a + b + c);
    let area = (s * (s - a) * (s - b) * (s - c)).max(0.0).sqrt().max(f64::MIN_POSITIVE);
    let cosn = [0, 1, 2].map(|k| {
        let (opp, e1, e2) = (l[(k + 1) % 3], l[k], l[(k + 2) % 3]);
        e1 * e1 + e2 * e2 - opp * opp
    });
    (4.0 * area, cosn)
}

/// The lower triangle of `L_II` (what a lower Cholesky reads), assembled column by column: a
/// counting sort of the edges by column and a sort of each column's few rows, instead of a
/// sort of every triplet of the matrix.
pub(crate) fn lower_laplacian(intr: &Intrinsic, tris: &[[u32; 3]], index: &[u32], n: usize) -> SparseColMat<u32, f64> {
    let mut diag = vec![0.0; n];
    // A collapsed edge (i == j) is left out: its diagonal and off-diagonal terms cancel.
    let interior_edges = || {
        tris.iter()
            .zip(&intr.weights)
            .flat_map(|(t, w)| (0..3).map(move |k| (index[t[k] as usize], index[t[(k + 1) % 3] as usize], w[k])))
            .filter(|&(i, j, _)| i != j)
    };
    let both_free = |&(i, j, _): &(u32, u32, f64)| i != u32::MAX && j != u32::MAX;
    // The diagonal is summed on the counting pass (`Buckets::new` reads `keys` to its end
    // before `pairs`).
    let keys = interior_edges()
        .inspect(|&(i, j, w)| {
            for v in [i, j] {
                if v != u32::MAX {
                    diag[v as usize] += w;
                }
            }
        })
        .filter(both_free)
        .map(|(i, j, _)| i.min(j) as usize);
    let pairs = interior_edges().filter(both_free).map(|(i, j, w)| (i.min(j) as usize, (i.max(j), -w)));
    let mut below: Buckets<(u32, f64)> = Buckets::new(n, keys, pairs);
    let nnz = below.items.len();
    let mut col_ptr: Vec<u32> = Vec::with_capacity(n + 1);
    let mut row_idx: Vec<u32> = Vec::with_capacity(n + nnz);
    let mut values: Vec<f64> = Vec::with_capacity(n + nnz);
    for c in 0..n {
        col_ptr.push(row_idx.len() as u32);
        row_idx.push(c as u32);
        values.push(diag[c]);
        let rows = below.get_mut(c);
        rows.sort_unstable_by_key(|&(r, _)| r);
        for &(r, w) in rows.iter() {
            if row_idx.last() == Some(&r) {
                if let Some(v) = values.last_mut() {
                    *v += w;
                }
            } else {
                row_idx.push(r);
                values.push(w);
            }
        }
    }
    col_ptr.push(row_idx.len() as u32);
    let symbolic = faer::sparse::SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
    SparseColMat::new(symbolic, values)
}

/// The interior block `L_II` of the cotan Laplacian, factorised.
pub(crate) struct InteriorSolver {
    /// Interior index of each vertex, `u32::MAX` for fixed (boundary) vertices.
    pub index: Vec<u32>,
    num_interior: usize,
    llt: Option<faer::sparse::linalg::solvers::Llt<u32, f64>>,
}

impl InteriorSolver {
    /// Factorises `L_II` where `fixed[v]` marks the Dirichlet vertices.
    pub(crate) fn new(intr: &Intrinsic, tris: &[[u32; 3]], fixed: &[bool]) -> Result<Self, UvError> {
        let mut index = vec![u32::MAX; fixed.len()];
        let mut n = 0u32;
        for (v, &f) in fixed.iter().enumerate() {
            if !f {
                index[v] = n;
                n += 1;
            }
        }
        let num_interior = n as usize;
        if num_interior == 0 {
            return Ok(Self { index, num_interior, llt: None });
        }
        let mat = lower_laplacian(intr, tris, &index, num_interior);
        let llt =
            mat.sp_cholesky(Side::Lower).map_err(|e| UvError::Internal(format!("cholesky of L_II failed: {e:?}")))?;
        Ok(Self { index, num_interior, llt: Some(llt) })
    }

    /// Solves `L_II x = rhs` for several right-hand sides given per vertex (entries at fixed
    /// vertices are ignored); returns per-vertex solutions with 0 at fixed vertices.
    pub(crate) fn solve(&self, rhs: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, UvError> {
        let nv = self.index.len();
        let Some(llt) = &self.llt else {
            return Ok(rhs.iter().map(|_| vec![0.0; nv]).collect());
        };
        let mut b = Mat::<f64>::zeros(self.num_interior, rhs.len());
        for (c, r) in rhs.iter().enumerate() {
            for (v, &i) in self.index.iter().enumerate() {
                if i != u32::MAX {
                    b[(i as usize, c)] = r[v];
                }
            }
        }
        llt.solve_in_place(b.as_mut());
        let mut out = vec![vec![0.0; nv]; rhs.len()];
        for (c, o) in out.iter_mut().enumerate() {
            for (v, &i) in self.index.iter().enumerate() {
                if i != u32::MAX {
                    let x = b[(i as usize, c)];
                    if !x.is_finite() {
                        return Err(UvError::Internal("non-finite Laplacian solve".into()));
                    }
                    o[v] = x;
                }
            }
        }
        Ok(out)
    }
}
