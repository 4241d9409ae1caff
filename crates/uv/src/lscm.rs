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
use crate::laplacian::{lower_laplacian, Intrinsic};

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
    // The Dirichlet energy, w (x_i − x_j)²/2 per triangle side (i, j) of weight w and
    // coordinate: its Hessian per coordinate is the cotan Laplacian with the pins fixed, and a
    // pinned end's term goes to the right-hand side.
    let mut system = System { laplacian: lower_laplacian(&intr, &disk.triangles, &index, free), couplings: Vec::new() };
    let mut rhs = vec![0.0; 2 * free];
    for (t, w) in disk.triangles.iter().zip(&intr.weights) {
        for k in 0..3 {
            let (i, j) = (t[k] as usize, t[(k + 1) % 3] as usize);
            if let (None, Some(p)) | (Some(p), None) = (pinned[i], pinned[j]) {
                let f = if pinned[i].is_none() { i } else { j };
                for c in 0..2 {
                    rhs[2 * index[f] as usize + c] += w[k] * p[c];
                }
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
/// 2p, `v_p` at 2p + 1): the cotan Laplacian between the u's and between the v's, and the area
/// term's couplings `(u_lo, v_hi)` and `(v_lo, u_hi)` of free vertices `lo < hi`. The
/// Laplacian's pattern is ordered (AMD) and each vertex's two unknowns take its place: half the
/// ordering's size, and the system built column by column, not from a sort of its triplets. On
/// `occt_trj4_pm2` the maps' instructions went 1.66 → 0.89 G (callgrind); the sort of the
/// triplets was a fifth of them.
struct System {
    /// Lower triangle, over the free vertices ([`lower_laplacian`]).
    laplacian: SparseColMat<u32, f64>,
    /// `(lo, hi, [(u_lo, v_hi), (v_lo, u_hi)])` per contribution.
    couplings: Vec<(u32, u32, [f64; 2])>,
}

/// A [`System`]'s lower triangle and the order of its unknowns (`order`: the unknown at each
/// position; `inverse`: each unknown's position).
struct Assembled {
    lower: SparseColMat<u32, f64>,
    order: Vec<u32>,
    inverse: Vec<u32>,
}

/// An internal error naming what failed.
fn internal(what: &str, e: &dyn std::fmt::Debug) -> UvError {
    UvError::Internal(format!("{what}: {e:?}"))
}

impl System {
    /// `val` on the Hessian entry `(u_a, v_b)` (and its mirror). For `a == b` (a boundary side
    /// from a vertex to itself) the side's two terms, −½ and +½, cancel, and nothing is kept.
    fn add_coupling(&mut self, a: u32, b: u32, val: f64) {
        match a.cmp(&b) {
            std::cmp::Ordering::Less => self.couplings.push((a, b, [val, 0.0])),
            std::cmp::Ordering::Greater => self.couplings.push((b, a, [0.0, val])),
            std::cmp::Ordering::Equal => {}
        }
    }

    /// The lower triangle of the system (rows ascending in each column), and the order of its
    /// unknowns for the factorisation.
    fn assemble(&self) -> Result<Assembled, UvError> {
        let lap = &self.laplacian;
        let n = lap.ncols();
        let (col_ptr, row_idx, lap_values) = (lap.symbolic().col_ptr(), lap.symbolic().row_idx(), lap.val());
        // The couplings by pair, each pair's summed in the order they came.
        let mut couplings = self.couplings.clone();
        couplings.sort_by_key(|c| (c.0, c.1));
        couplings.dedup_by(|later, first| {
            let same = (later.0, later.1) == (first.0, first.1);
            if same {
                first.2[0] += later.2[0];
                first.2[1] += later.2[1];
            }
            same
        });
        let (mut perm, mut perm_inv) = (vec![0u32; n], vec![0u32; n]);
        let mut mem = MemBuffer::try_new(amd::order_scratch::<u32>(n, lap.compute_nnz()))
            .map_err(|e| internal("memory for the ordering", &e))?;
        amd::order(&mut perm, &mut perm_inv, lap.symbolic(), amd::Control::default(), MemStack::new(&mut mem))
            .map_err(|e| internal("ordering of the conformal energy", &e))?;
        let fwd: Vec<u32> = perm.iter().flat_map(|&p| [2 * p, 2 * p + 1]).collect();
        let inv: Vec<u32> = perm_inv.iter().flat_map(|&k| [2 * k, 2 * k + 1]).collect();
        // Column p of the Laplacian: its diagonal first, then its rows q > p ascending
        // (`lower_laplacian`'s layout), each pair's couplings beside its entries.
        let mut out_ptr: Vec<u32> = Vec::with_capacity(2 * n + 1);
        let (mut rows, mut values): (Vec<u32>, Vec<f64>) = (Vec::new(), Vec::new());
        let mut next = 0;
        for p in 0..n {
            let entries = col_ptr[p] as usize..col_ptr[p + 1] as usize;
            let here = &couplings[next..];
            let here = &here[..here.iter().take_while(|c| c.0 as usize == p).count()];
            next += here.len();
            let coupling = |q: u32| here.iter().find(|c| c.1 == q).map_or([0.0; 2], |c| c.2);
            if here.iter().any(|c| !row_idx[entries.clone()].contains(&c.1)) {
                return Err(UvError::Internal("a boundary side that is no side of a triangle".into()));
            }
            let (diag, below) = (lap_values[entries.start], entries.start + 1..entries.end);
            let (u, v) = (2 * p as u32, 2 * p as u32 + 1);
            out_ptr.push(rows.len() as u32);
            rows.push(u);
            values.push(diag);
            for e in below.clone() {
                let q = row_idx[e];
                rows.push(2 * q);
                values.push(lap_values[e]);
                let [uv, _] = coupling(q);
                if uv != 0.0 {
                    rows.push(2 * q + 1);
                    values.push(uv);
                }
            }
            out_ptr.push(rows.len() as u32);
            rows.push(v);
            values.push(diag);
            for e in below {
                let q = row_idx[e];
                let [_, vu] = coupling(q);
                if vu != 0.0 {
                    rows.push(2 * q);
                    values.push(vu);
                }
                rows.push(2 * q + 1);
                values.push(lap_values[e]);
            }
        }
        out_ptr.push(rows.len() as u32);
        let m = 2 * n;
        // Columns and rows built in order above, so the checks hold.
        let lower = SparseColMat::new(SymbolicSparseColMat::new_checked(m, m, out_ptr, None, rows), values);
        Ok(Assembled { lower, order: fwd, inverse: inv })
    }

    /// Solves the system for `rhs` (interleaved like the unknowns).
    fn solve(&self, mut rhs: Vec<f64>) -> Result<Vec<f64>, UvError> {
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
        let free = system.laplacian.ncols();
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
