//! The natural boundary of a face's surface: the domain rectangle with periodic sides
//! identified and collapsed sides reduced to one key, where a periodic domain's window is
//! placed so that no hole crosses its edge, and holes moved by whole periods into it.

use crate::face_domain::{coord, with_coord, BPoint, Key, Pole, Synth};
use nurbs::SurfaceDomain;

/// Two parameter values this close are the same line (a pole's and a domain side's).
const SAME_PARAMETER: f64 = 1e-12;

/// Twice the signed area of a (u,v) polygon: positive when counter-clockwise.
pub(crate) fn signed_area(l: &[BPoint]) -> f64 {
    let n = l.len();
    (0..n).map(|i| l[i].uv.0 * l[(i + 1) % n].uv.1 - l[(i + 1) % n].uv.0 * l[i].uv.1).sum()
}

/// True when the surface closes on itself in both directions (a torus, a sphere, a B-spline
/// closed both ways): each direction is periodic, or bounded with a pole at both ends.
pub(crate) fn is_closed_surface(dom: &SurfaceDomain, periods: [Option<f64>; 2], poles: &[Pole]) -> bool {
    (0..2).all(|axis| {
        let (lo, hi) = if axis == 0 { dom.u } else { dom.v };
        let pole_at = |at: f64| poles.iter().any(|p| p.axis == axis && (p.at - at).abs() <= SAME_PARAMETER);
        periods[axis].is_some() || (lo.is_finite() && hi.is_finite() && pole_at(lo) && pole_at(hi))
    })
}

/// The natural domain with each periodic direction's window starting in the middle of the
/// widest gap between the holes' ranges, so that no hole crosses the window's edge (the seam
/// the mesh gets there is not an edge of the file).
pub(crate) fn window_clear_of(dom: &SurfaceDomain, periods: [Option<f64>; 2], holes: &[Vec<BPoint>]) -> SurfaceDomain {
    let mut out = dom.clone();
    for axis in 0..2 {
        let Some(per) = periods[axis] else { continue };
        let base = if axis == 0 { dom.u.0 } else { dom.v.0 };
        // Each hole's range, its start reduced into [0, per) from the domain's start.
        let mut spans: Vec<(f64, f64)> = holes
            .iter()
            .map(|l| {
                let (lo, hi) = l.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                    (lo.min(coord(p.uv, axis)), hi.max(coord(p.uv, axis)))
                });
                let a = (lo - base).rem_euclid(per);
                (a, a + (hi - lo))
            })
            .collect();
        if spans.iter().any(|&(a, b)| (b - a).is_nan() || b - a >= per) {
            continue;
        }
        spans.sort_by(|x, y| x.0.total_cmp(&y.0));
        // The widest gap, going round: from the furthest end so far to the next start.
        let (mut best, mut at) = (0.0f64, None);
        let mut reach = spans.iter().map(|s| s.1).fold(f64::NEG_INFINITY, f64::max) - per;
        for &(a, b) in &spans {
            if a - reach > best {
                best = a - reach;
                at = Some(0.5 * (a + reach));
            }
            reach = reach.max(b);
        }
        let Some(mid) = at else { continue };
        let start = base + mid;
        if axis == 0 {
            out.u = (start, start + per);
        } else {
            out.v = (start, start + per);
        }
    }
    out
}

/// The domain rectangle as a face's outer polygon. It runs counter-clockwise; a face whose
/// normal is −S_u × S_v (`same_sense` false) keeps itself on the right of its boundary, so the
/// rectangle is reversed for it.
pub(crate) fn outer_rectangle(
    synth: &mut Synth,
    dom: &SurfaceDomain,
    periods: [Option<f64>; 2],
    poles: &[Pole],
    same_sense: bool,
) -> Result<Vec<BPoint>, String> {
    let mut rect = natural_boundary(synth, dom, periods, poles)?;
    if !same_sense {
        rect.reverse();
    }
    Ok(rect)
}

/// The rectangle of a face bounded by its natural boundary.
fn natural_boundary(
    synth: &mut Synth,
    dom: &SurfaceDomain,
    periods: [Option<f64>; 2],
    poles: &[Pole],
) -> Result<Vec<BPoint>, String> {
    let (u0, u1) = dom.u;
    let (v0, v1) = dom.v;
    if ![u0, u1, v0, v1].iter().all(|x| x.is_finite()) {
        return Err("the face has no boundary and its surface is unbounded".into());
    }
    let is_pole =
        |axis: usize, at: f64| poles.iter().find(|p| p.axis == axis && (p.at - at).abs() <= SAME_PARAMETER).copied();
    // Corners c00 c10 c11 c01, merged by periodicity and by collapsed sides.
    let mut corner = [0usize, 1, 2, 3];
    let union = |corner: &mut [usize; 4], a: usize, b: usize| {
        let (ra, rb) = (corner[a], corner[b]);
        for c in corner.iter_mut() {
            if *c == rb {
                *c = ra;
            }
        }
    };
    if periods[0].is_some() {
        union(&mut corner, 0, 1);
        union(&mut corner, 3, 2);
    }
    if periods[1].is_some() {
        union(&mut corner, 0, 3);
        union(&mut corner, 1, 2);
    }
    let sides_pole = [is_pole(1, v0), is_pole(0, u1), is_pole(1, v1), is_pole(0, u0)];
    let ends = [(0, 1), (1, 2), (2, 3), (3, 0)];
    for (s, &(a, b)) in ends.iter().enumerate() {
        if sides_pole[s].is_some() {
            union(&mut corner, a, b);
        }
    }
    let uv = [(u0, v0), (u1, v0), (u1, v1), (u0, v1)];
    let mut corner_keys: [Option<Key>; 4] = [None; 4];
    let mut ck = |synth: &mut Synth, i: usize| -> Key {
        let r = corner[i];
        *corner_keys[r].get_or_insert_with(|| synth.key())
    };
    let mut out: Vec<BPoint> = Vec::new();
    // Bottom and left are made; right copies left and top copies bottom when periodic.
    let bottom = synth.split(uv[0], uv[1])?;
    let left = synth.split(uv[3], uv[0])?;
    let bottom_keys: Vec<Key> = bottom.iter().map(|_| synth.key()).collect();
    let left_keys: Vec<Key> = left.iter().map(|_| synth.key()).collect();
    for s in 0..4 {
        let (a, b) = ends[s];
        let ka = ck(synth, a);
        let pa = synth.point(uv[a])?.point;
        out.push(BPoint { key: ka, p: pa, uv: uv[a] });
        let (ts, keys): (Vec<f64>, Vec<Key>) = match s {
            0 => (bottom.clone(), bottom_keys.clone()),
            3 => (left.clone(), left_keys.clone()),
            1 if periods[0].is_some() => {
                (left.iter().rev().map(|t| 1.0 - t).collect(), left_keys.iter().rev().copied().collect())
            }
            2 if periods[1].is_some() => {
                (bottom.iter().rev().map(|t| 1.0 - t).collect(), bottom_keys.iter().rev().copied().collect())
            }
            _ => {
                let ts = synth.split(uv[a], uv[b])?;
                let keys = ts.iter().map(|_| synth.key()).collect();
                (ts, keys)
            }
        };
        for (t, k) in ts.into_iter().zip(keys) {
            let q = (uv[a].0 + (uv[b].0 - uv[a].0) * t, uv[a].1 + (uv[b].1 - uv[a].1) * t);
            let (key, p) = match sides_pole[s] {
                Some(pole) => (ka, pole.point),
                None => (k, synth.point(q)?.point),
            };
            out.push(BPoint { key, p, uv: q });
        }
    }
    Ok(out)
}

/// Holes moved by whole periods into the outer polygon's window. A hole that straddles the
/// window's edge (a hole across a seam edge of the file) cannot be represented without splitting.
pub(crate) fn shift_holes_into_window(polygons: &mut [Vec<BPoint>], periods: [Option<f64>; 2]) -> Result<(), String> {
    if polygons.len() < 2 {
        return Ok(());
    }
    let area = |l: &[BPoint]| signed_area(l).abs();
    let outer = (0..polygons.len()).max_by(|&a, &b| area(&polygons[a]).total_cmp(&area(&polygons[b]))).unwrap_or(0);
    for axis in 0..2 {
        let Some(per) = periods[axis] else { continue };
        let range = |l: &[BPoint]| {
            l.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(coord(p.uv, axis)), hi.max(coord(p.uv, axis)))
            })
        };
        let (lo, hi) = range(&polygons[outer]);
        for (i, l) in polygons.iter_mut().enumerate() {
            if i == outer {
                continue;
            }
            let (a, b) = range(l);
            let mid = 0.5 * (a + b);
            let k = if mid < lo {
                ((lo - mid) / per).ceil()
            } else if mid > hi {
                -((mid - hi) / per).ceil()
            } else {
                0.0
            };
            if k != 0.0 {
                for p in l.iter_mut() {
                    p.uv = with_coord(p.uv, axis, coord(p.uv, axis) + k * per);
                }
            }
            let (a, b) = range(l);
            if a < lo || b > hi {
                return Err("a hole crosses the periodic seam: not meshed yet".into());
            }
        }
    }
    Ok(())
}
