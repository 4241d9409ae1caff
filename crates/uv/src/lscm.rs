//! The least-squares conformal map of a disk (Lévy et al. 2002, in the form of Mullen et al.
//! 2008): the (u,v) minimising the conformal energy `E_C = E_D − A`, the cotan Dirichlet energy
//! of both coordinates less the signed area of the image, with two boundary vertices pinned and
//! the rest of the boundary free. It measures conformality triangle by triangle, where BFF's
//! harmonic extension on the intrinsic Delaunay triangulation does not: a strip of needles
//! (`occt_bug29715`) came out of BFF at QC 1.055 at best and of this map at 1.043. It is a
//! candidate beside BFF's, tried where BFF's best QC is poor.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::perm::PermRef;
use faer::sparse::linalg::amd;
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymmetricOrdering};
use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use faer::{Conj, MatMut, Par, Side};

use crate::bff::DiskMesh;
use crate::error::UvError;
use crate::geom::{dist3, V2};
use crate::laplacian::Intrinsic;

/// The least-squares conformal map of `disk`, per disk vertex (any rotation and scale: the
/// pins set them).
pub(crate) fn lscm(disk: &DiskMesh) -> Result<Vec<V2>, UvError> {
    let Conformal { system, rhs, pinned, index } = conformal_system(disk)?;
    let nv = disk.positions.len();
    let x = system.solve(rhs)?;
    let mut uv = vec![[0.0; 2]; nv];
    for v in 0..nv {
        uv[v] = match pinned[v] {
            Some(p) => p,
            None => [x[2 * index[v] as usize], x[2 * index[v] as usize + 1]],
        };
        if !uv[v][0].is_finite() || !uv[v][1].is_finite() {
            return Err(UvError::Internal("non-finite least-squares conformal solve".into()));
        }
    }
    Ok(uv)
}

/// The conformal energy of a disk with two pins.
struct Conformal {
    /// Over the free vertices.
    system: System,
    /// The pinned vertices' terms, interleaved like the unknowns.
    rhs: Vec<f64>,
    /// Per disk vertex, its pin.
    pinned: Vec<Option<V2>>,
    /// Per disk vertex, its free index (`u32::MAX` when pinned).
    index: Vec<u32>,
}

/// The conformal energy's system over `disk`'s free vertices.
fn conformal_system(disk: &DiskMesh) -> Result<Conformal, UvError> {
    let nv = disk.positions.len();
    let nb = disk.boundary.len();
    if nb < 3 {
        return Err(UvError::Internal("disk boundary with fewer than 3 edges".into()));
    }
    let boundary: Vec<usize> =
        disk.boundary.iter().map(|&(t, k)| disk.triangles[t as usize][k as usize] as usize).collect();
    // Pins: the first boundary vertex at the origin, the boundary vertex furthest from it (in 3D)
    // on the u axis at its 3D distance.
    let a = boundary[0];
    let b = boundary
        .iter()
        .copied()
        .max_by(|&x, &y| {
            let (dx, dy) = (dist3(disk.positions[a], disk.positions[x]), dist3(disk.positions[a], disk.positions[y]));
            dx.total_cmp(&dy)
        })
        .filter(|&b| b != a)
        .ok_or_else(|| UvError::Internal("a disk boundary of one point".into()))?;
    let mut pinned: Vec<Option<V2>> = vec![None; nv];
    pinned[a] = Some([0.0, 0.0]);
    pinned[b] = Some([dist3(disk.positions[a], disk.positions[b]), 0.0]);
    // Unknowns: the free vertices' u and v (interleaved, see `System`).
    let mut index = vec![u32::MAX; nv];
    let mut n = 0u32;
    for v in 0..nv {
        if pinned[v].is_none() {
            index[v] = n;
            n += 1;
        }
    }
    let free = n as usize;
    let intr = Intrinsic::new(&disk.positions, &disk.triangles);
    let mut system = System::new(free);
    let mut rhs = vec![0.0; 2 * free];
    // The Dirichlet energy: per triangle side (i, j) with weight w, w (x_i − x_j)²/2 for both
    // coordinates; a pinned end's term goes to the right-hand side.
    for (t, w) in disk.triangles.iter().zip(&intr.weights) {
        for k in 0..3 {
            let (i, j) = (t[k] as usize, t[(k + 1) % 3] as usize);
            if i == j {
                continue;
            }
            match (pinned[i], pinned[j]) {
                (None, None) => system.add_edge(index[i], index[j], w[k]),
                (None, Some(p)) => {
                    system.diag[index[i] as usize] += w[k];
                    for c in 0..2 {
                        rhs[2 * index[i] as usize + c] += w[k] * p[c];
                    }
                }
                (Some(p), None) => {
                    system.diag[index[j] as usize] += w[k];
                    for c in 0..2 {
                        rhs[2 * index[j] as usize + c] += w[k] * p[c];
                    }
                }
                (Some(_), Some(_)) => {}
            }
        }
    }
    // −A, A = ½ Σ over boundary edges i → j (interior on the left) of u_i v_j − u_j v_i: the
    // Hessian entry (u_i, v_j) −½ and (u_j, v_i) +½.
    for s in 0..nb {
        let (i, j) = (boundary[s], boundary[(s + 1) % nb]);
        for (x, y, val) in [(i, j, -0.5), (j, i, 0.5)] {
            // The entry (u_x, v_y): both free, one pinned (to the right-hand side), or neither.
            match (pinned[x], pinned[y]) {
                (None, None) => system.add_coupling(index[x], index[y], val),
                (None, Some(p)) => rhs[2 * index[x] as usize] -= val * p[1],
                (Some(p), None) => rhs[2 * index[y] as usize + 1] -= val * p[0],
                (Some(_), Some(_)) => {}
            }
        }
    }
    Ok(Conformal { system, rhs, pinned, index })
}

/// The least-squares conformal system over the free vertices, unknowns interleaved (`u_p` at
/// 2p, `v_p` at 2p + 1). Per free vertex its diagonal (the same for u and v); per pair of free
/// vertices `lo < hi` the entry between their u's (and between their v's) and the area term's
/// couplings `(u_lo, v_hi)` and `(v_lo, u_hi)`. The pattern of the vertices is ordered (AMD) and
/// each vertex's two unknowns take its place: half the ordering's size, and the system built
/// column by column, not from a sort of its triplets. On `occt_trj4_pm2` the maps' instructions
/// went 1.66 → 0.89 G (callgrind); the sort of the triplets was a fifth of them.
struct System {
    diag: Vec<f64>,
    /// `(lo, hi, [uu and vv, (u_lo, v_hi), (v_lo, u_hi)])` per contribution.
    pairs: Vec<(u32, u32, [f64; 3])>,
}

/// A [`System`]'s lower triangle and the order of its unknowns (`order`: the unknown at each
/// position; `inverse`: each unknown's position).
struct Assembled {
    lower: SparseColMat<u32, f64>,
    order: Vec<u32>,
    inverse: Vec<u32>,
}

impl System {
    fn new(free: usize) -> System {
        System { diag: vec![0.0; free], pairs: Vec::new() }
    }

    /// A side of weight `w` between free vertices `i` and `j`: `w (x_i − x_j)²/2` per coordinate.
    fn add_edge(&mut self, i: u32, j: u32, w: f64) {
        self.diag[i as usize] += w;
        self.diag[j as usize] += w;
        if i != j {
            self.pairs.push((i.min(j), i.max(j), [-w, 0.0, 0.0]));
        }
    }

    /// `val` on the Hessian entry `(u_a, v_b)` (and its mirror). For `a == b` (a boundary side
    /// from a vertex to itself) the side's two terms, −½ and +½, cancel, and nothing is kept.
    fn add_coupling(&mut self, a: u32, b: u32, val: f64) {
        match a.cmp(&b) {
            std::cmp::Ordering::Less => self.pairs.push((a, b, [0.0, val, 0.0])),
            std::cmp::Ordering::Greater => self.pairs.push((b, a, [0.0, 0.0, val])),
            std::cmp::Ordering::Equal => {}
        }
    }

    /// The lower triangle of the system (rows ascending in each column), and the order of its
    /// unknowns for the factorisation.
    fn assemble(&self) -> Result<Assembled, UvError> {
        let n = self.diag.len();
        let internal = |what: &str, e: &dyn std::fmt::Debug| UvError::Internal(format!("{what}: {e:?}"));
        // Per vertex its higher neighbours, sorted, each pair's contributions summed.
        let mut start = vec![0usize; n + 1];
        for &(lo, _, _) in &self.pairs {
            start[lo as usize + 1] += 1;
        }
        for p in 0..n {
            start[p + 1] += start[p];
        }
        let mut next = start.clone();
        let mut by_lo: Vec<(u32, [f64; 3])> = vec![(0, [0.0; 3]); self.pairs.len()];
        for &(lo, hi, v) in &self.pairs {
            by_lo[next[lo as usize]] = (hi, v);
            next[lo as usize] += 1;
        }
        let mut neighbours: Vec<Vec<(u32, [f64; 3])>> = Vec::with_capacity(n);
        for p in 0..n {
            let run = &mut by_lo[start[p]..start[p + 1]];
            // Stable, so that a pair's contributions are summed in the order they came.
            run.sort_by_key(|e| e.0);
            let mut merged: Vec<(u32, [f64; 3])> = Vec::with_capacity(run.len());
            for &(q, v) in run.iter() {
                match merged.last_mut() {
                    Some(last) if last.0 == q => {
                        for k in 0..3 {
                            last.1[k] += v[k];
                        }
                    }
                    _ => merged.push((q, v)),
                }
            }
            neighbours.push(merged);
        }
        // The vertices' pattern (lower, with the diagonal), and AMD's order of it.
        let mut col_ptr: Vec<u32> = Vec::with_capacity(n + 1);
        let mut row_idx: Vec<u32> = Vec::new();
        for (p, nb) in neighbours.iter().enumerate() {
            col_ptr.push(row_idx.len() as u32);
            row_idx.push(p as u32);
            row_idx.extend(nb.iter().map(|e| e.0));
        }
        col_ptr.push(row_idx.len() as u32);
        let pattern = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        let (mut perm, mut perm_inv) = (vec![0u32; n], vec![0u32; n]);
        let mut mem = MemBuffer::try_new(amd::order_scratch::<u32>(n, pattern.compute_nnz()))
            .map_err(|e| internal("memory for the ordering", &e))?;
        amd::order(&mut perm, &mut perm_inv, pattern.as_ref(), amd::Control::default(), MemStack::new(&mut mem))
            .map_err(|e| internal("ordering of the conformal energy", &e))?;
        let fwd: Vec<u32> = perm.iter().flat_map(|&p| [2 * p, 2 * p + 1]).collect();
        let inv: Vec<u32> = perm_inv.iter().flat_map(|&k| [2 * k, 2 * k + 1]).collect();
        // The lower triangle of the 2n × 2n system, column by column (rows ascending).
        let mut col_ptr: Vec<u32> = Vec::with_capacity(2 * n + 1);
        let mut row_idx: Vec<u32> = Vec::new();
        let mut values: Vec<f64> = Vec::new();
        let push = |r: usize, v: f64, row_idx: &mut Vec<u32>, values: &mut Vec<f64>| {
            row_idx.push(r as u32);
            values.push(v);
        };
        for (p, nb) in neighbours.iter().enumerate() {
            let (u, v) = (2 * p, 2 * p + 1);
            col_ptr.push(row_idx.len() as u32);
            push(u, self.diag[p], &mut row_idx, &mut values);
            for &(q, e) in nb {
                push(2 * q as usize, e[0], &mut row_idx, &mut values);
                if e[1] != 0.0 {
                    push(2 * q as usize + 1, e[1], &mut row_idx, &mut values);
                }
            }
            col_ptr.push(row_idx.len() as u32);
            push(v, self.diag[p], &mut row_idx, &mut values);
            for &(q, e) in nb {
                if e[2] != 0.0 {
                    push(2 * q as usize, e[2], &mut row_idx, &mut values);
                }
                push(2 * q as usize + 1, e[0], &mut row_idx, &mut values);
            }
        }
        col_ptr.push(row_idx.len() as u32);
        let m = 2 * n;
        // Columns and rows built in order above, so the checks hold.
        let mat = SparseColMat::new(SymbolicSparseColMat::new_checked(m, m, col_ptr, None, row_idx), values);
        Ok(Assembled { lower: mat, order: fwd, inverse: inv })
    }

    /// Solves the system for `rhs` (interleaved like the unknowns).
    fn solve(&self, mut rhs: Vec<f64>) -> Result<Vec<f64>, UvError> {
        let internal = |what: &str, e: &dyn std::fmt::Debug| UvError::Internal(format!("{what}: {e:?}"));
        let Assembled { lower: mat, order: fwd, inverse: inv } = self.assemble()?;
        let m = mat.nrows();
        // AMD's permutation of the vertices, each doubled: a permutation, so the check holds.
        let symbolic = factorize_symbolic_cholesky(
            mat.symbolic(),
            Side::Lower,
            SymmetricOrdering::Custom(PermRef::new_checked(&fwd, &inv, m)),
            CholeskySymbolicParams::default(),
        )
        .map_err(|e| internal("symbolic cholesky of the conformal energy", &e))?;
        let mut l_values = vec![0.0; symbolic.len_val()];
        let scratch = symbolic
            .factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default())
            .or(symbolic.solve_in_place_scratch::<f64>(1, Par::Seq));
        let mut mem = MemBuffer::try_new(scratch).map_err(|e| internal("memory for the cholesky", &e))?;
        symbolic
            .factorize_numeric_llt(
                &mut l_values,
                mat.as_ref(),
                Side::Lower,
                LltRegularization::default(),
                Par::Seq,
                MemStack::new(&mut mem),
                Default::default(),
            )
            .map_err(|e| internal("cholesky of the conformal energy failed", &e))?;
        LltRef::new(&symbolic, &l_values).solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(&mut rhs, m, 1),
            Par::Seq,
            MemStack::new(&mut mem),
        );
        Ok(rhs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bff::grid_disk;

    /// A sheared planar grid with a bump in its height: flat, it maps to itself up to a
    /// similarity (every triangle scaled alike, none turned over); bent, it stays within QC
    /// 1.01 everywhere.
    #[test]
    fn planar_grid_is_a_similarity_and_a_bent_one_stays_conformal() -> Result<(), UvError> {
        let n = 6;
        for bump in [0.0, 0.3] {
            let disk = grid_disk(n, &|x, y| {
                let z = bump * (x * std::f64::consts::PI / f64::from(n)).sin() * (y / f64::from(n));
                [x + 0.1 * y, y, z]
            })?;
            let uv = lscm(&disk)?;
            let mut scales = Vec::new();
            for t in &disk.triangles {
                let p = t.map(|v| disk.positions[v as usize]);
                let q = t.map(|v| uv[v as usize]);
                let (s1, s2, det) = crate::geom::jacobian_singular_values(p, q)
                    .ok_or_else(|| UvError::Internal("degenerate".into()))?;
                assert!(det > 0.0, "turned over");
                if bump == 0.0 {
                    assert!((s1 / s2 - 1.0).abs() < 1e-9, "{s1} {s2}");
                    scales.push(s1);
                } else {
                    assert!(s1 / s2 < 1.01, "{s1} {s2}");
                }
            }
            if bump == 0.0 {
                let (lo, hi) = scales.iter().fold((f64::INFINITY, 0.0f64), |(l, h), &s| (l.min(s), h.max(s)));
                assert!(hi - lo < 1e-9, "scales {lo}..{hi}");
            }
        }
        Ok(())
    }

    /// The system as built column by column is the one the triplets gave before (every free
    /// vertex's u, then every v): entry by entry, with the right-hand side, on a bent and sheared
    /// grid whose two pins sit on its boundary beside free vertices.
    #[test]
    fn the_system_is_the_triplets_one() -> Result<(), UvError> {
        let disk = grid_disk(5, &|x, y| [x + 0.2 * y, y, 0.1 * x * y])?;
        let Conformal { system, rhs, pinned, index } = conformal_system(&disk)?;
        let free = system.diag.len();
        let m = 2 * free;
        // The triplets' assembly, dense and whole.
        let dof = |v: usize, c: usize| match pinned[v] {
            Some(p) => Err(p[c]),
            None => Ok(index[v] as usize + c * free),
        };
        let mut old = vec![vec![0.0; m]; m];
        let mut old_rhs = vec![0.0; m];
        let mut add = |r: Result<usize, f64>, c: Result<usize, f64>, val: f64| {
            for (x, y) in [(r, c), (c, r)] {
                match (x, y) {
                    (Ok(i), Ok(j)) => old[i][j] += val,
                    (Ok(i), Err(p)) => old_rhs[i] -= val * p,
                    _ => {}
                }
            }
        };
        let intr = Intrinsic::new(&disk.positions, &disk.triangles);
        for (t, w) in disk.triangles.iter().zip(&intr.weights) {
            for k in 0..3 {
                let (i, j) = (t[k] as usize, t[(k + 1) % 3] as usize);
                if i == j {
                    continue;
                }
                for c in 0..2 {
                    add(dof(i, c), dof(i, c), 0.5 * w[k]);
                    add(dof(j, c), dof(j, c), 0.5 * w[k]);
                    add(dof(i, c), dof(j, c), -w[k]);
                }
            }
        }
        let boundary: Vec<usize> = (0..disk.boundary.len()).map(|i| disk.boundary_vertex(i) as usize).collect();
        let pins = boundary.iter().filter(|&&v| pinned[v].is_some()).count();
        for s in 0..boundary.len() {
            let (i, j) = (boundary[s], boundary[(s + 1) % boundary.len()]);
            add(dof(i, 0), dof(j, 1), -0.5);
            add(dof(j, 0), dof(i, 1), 0.5);
        }
        // The new one, its unknown 2p + c being the old p + c·free.
        let mat = system.assemble()?.lower;
        let was = |k: usize| k / 2 + (k % 2) * free;
        let mut new = vec![vec![0.0; m]; m];
        let (col_ptr, row_idx, values) = (mat.symbolic().col_ptr(), mat.symbolic().row_idx(), mat.val());
        for c in 0..m {
            for e in col_ptr[c] as usize..col_ptr[c + 1] as usize {
                let r = row_idx[e] as usize;
                if r < c {
                    return Err(UvError::Internal(format!("entry ({r}, {c}) above the diagonal")));
                }
                new[was(r)][was(c)] += values[e];
                if r != c {
                    new[was(c)][was(r)] += values[e];
                }
            }
        }
        let scale = old.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
        for a in 0..m {
            for b in 0..m {
                assert!((old[a][b] - new[a][b]).abs() <= 1e-12 * scale, "({a}, {b}): {} vs {}", old[a][b], new[a][b]);
            }
            assert!((old_rhs[a] - rhs[2 * (a % free) + a / free]).abs() <= 1e-12 * scale, "rhs {a}");
        }
        assert_eq!(pins, 2, "both pins on the boundary");
        assert!(old_rhs.iter().any(|x| x.abs() > 0.0), "the pins reach the right-hand side");
        Ok(())
    }
}
