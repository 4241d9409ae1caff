//! Triangles whose flat normal points against the exact surface normals at their corners (a
//! fold of the mesh against its surface), counted per face when their longest side is over a
//! thousandth of the chord: a diagnostic for the mesher.
//!
//! A second count follows the judge's (`occt_ref check`) rule more closely: the flat normal
//! against the exact surface normal at the foot of the triangle's centroid ("centroid folds").
//! A third counts triangles with a side under 4 f32 ulps of their coordinates: near-degenerate
//! in a GLB's f32 positions, where the shortest round to one point and the triangle has no area.
//! A fourth counts triangles thinner than 4 f32 ulps (their altitude onto their longest side),
//! whose orientation the f32 rounding decides, and how many of them have every corner shared
//! with another face of the item (on the boundary, where no refinement point can be moved).
//!
//! `cargo run --release -p cadto3d-tests --example folds -- FILE... [--chord MM]`; with
//! `FOLD_FACE=N` set, the folded triangles of face `#N` are printed (corners, flat normal,
//! corner normals, (u,v)), and its centroid folds and short-sided triangles too; with
//! `FACE_COUNTS` set, every face's triangle count is printed (to diff two builds).

use mesher::{mesh_model, Chord, MeshOptions};
use std::collections::BTreeMap;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let chord: f64 = cadto3d_tests::take_option(&mut args, "--chord")?.unwrap_or(0.5);
    let show_face = std::env::var("FOLD_FACE").ok();
    for path in &args {
        let read = step_parser::read(&std::fs::read(path)?)?;
        let m = &read.model;
        let mm = 1e-3 / m.units.length.si_factor;
        let opts = MeshOptions { chord: Chord::Absolute(chord * mm), ..MeshOptions::default() };
        let mesh = mesh_model(m, &opts)?;
        let mut per_face: BTreeMap<usize, (usize, usize)> = BTreeMap::new();
        let (mut folds, mut total) = (0usize, 0usize);
        let mut centroid_folds: BTreeMap<usize, usize> = BTreeMap::new();
        let mut micro: BTreeMap<usize, usize> = BTreeMap::new();
        let mut thin: BTreeMap<usize, (usize, usize)> = BTreeMap::new();
        let inv = nurbs::InversionOptions::default();
        let kind = |f: usize| {
            let face = &m.topology.faces[f];
            (face.entity, face.surface.map_or("faceted", |s| m.geometry.surfaces[s.index()].type_name()))
        };
        for part in &mesh.parts {
            for item in &part.items {
                let sm = &item.mesh;
                let mut faces_of: BTreeMap<u32, std::collections::BTreeSet<usize>> = BTreeMap::new();
                for (t, f) in sm.triangles.iter().zip(&sm.face_of_triangle) {
                    for &i in t {
                        faces_of.entry(sm.welded[i as usize]).or_default().insert(f.index());
                    }
                }
                for (ti, (t, f)) in sm.triangles.iter().zip(&sm.face_of_triangle).enumerate() {
                    let [a, b, c] = t.map(|i| sm.positions[i as usize]);
                    let n = (b - a).cross(c - a);
                    let vn = t.iter().fold(nurbs::Vec3::ZERO, |s, &i| s + sm.normals[i as usize]);
                    let face = &m.topology.faces[f.index()];
                    let show = show_face.as_ref().is_some_and(|v| *v == face.entity.0.to_string());
                    if let (Some(s), Some(uv)) = (face.surface, sm.corner_uvs.get(ti)) {
                        let hint = ((uv[0][0] + uv[1][0] + uv[2][0]) / 3.0, (uv[0][1] + uv[1][1] + uv[2][1]) / 3.0);
                        let centroid = (a + b + c) / 3.0;
                        if let Ok(Some(foot)) = m.geometry.surface_foot_near(s, centroid, hint, &inv) {
                            if let Ok(sp) = m.geometry.surface_point(s, foot.u, foot.v) {
                                let nf = sp.du.cross(sp.dv);
                                let nf = if nf.dot(vn) < 0.0 { -nf } else { nf };
                                if n.dot(nf) < 0.0 {
                                    *centroid_folds.entry(f.index()).or_default() += 1;
                                    if show {
                                        println!(
                                            "    centroid fold {:?} n {:?} foot n {:?} uv {:?}",
                                            [a, b, c],
                                            n.try_normalize(),
                                            nf.try_normalize(),
                                            uv
                                        );
                                    }
                                }
                            }
                        }
                    }
                    if [(b - a).length(), (c - b).length(), (a - c).length()].into_iter().fold(f64::INFINITY, f64::min)
                        < 4e-7 * a.length().max(b.length()).max(c.length())
                    {
                        *micro.entry(f.index()).or_default() += 1;
                        if show {
                            println!(
                                "    micro {:?} welded {:?} uv {:?}",
                                [a, b, c],
                                t.map(|i| sm.welded[i as usize]),
                                sm.corner_uvs.get(ti)
                            );
                        }
                    }
                    let e = per_face.entry(f.index()).or_default();
                    e.1 += 1;
                    total += 1;
                    let longest =
                        [(b - a).length(), (c - b).length(), (a - c).length()].into_iter().fold(0.0, f64::max);
                    let height = n.length() / longest.max(f64::MIN_POSITIVE);
                    if height < 4.0 * f64::from(f32::EPSILON) * a.length().max(b.length()).max(c.length()) {
                        let e = thin.entry(f.index()).or_default();
                        e.0 += 1;
                        e.1 += usize::from(t.iter().all(|&i| faces_of[&sm.welded[i as usize]].len() > 1));
                    }
                    if n.dot(vn) < 0.0 && longest > 1e-3 * chord * mm {
                        e.0 += 1;
                        folds += 1;
                        if show {
                            let uv = sm.corner_uvs.get(ti);
                            println!(
                                "    fold {:?} n {:?} vn {:?} uv {:?}",
                                [a, b, c],
                                n.try_normalize(),
                                t.map(|i| sm.normals[i as usize]),
                                uv
                            );
                        }
                    }
                }
            }
        }
        if std::env::var("FACE_COUNTS").is_ok() {
            for (f, (_, n)) in &per_face {
                let (entity, kind) = kind(*f);
                println!("  count {entity} {kind} {n}");
            }
        }
        let cf: usize = centroid_folds.values().sum();
        println!("{path}: {folds} of {total} triangles folded, {cf} centroid folds");
        // The six faces with the most, by entity and surface type, each with `show(count)`.
        let worst_six = |counts: BTreeMap<usize, (usize, usize)>, show: &dyn Fn((usize, usize)) -> String| {
            let mut w: Vec<_> = counts.into_iter().collect();
            w.sort_by_key(|w| std::cmp::Reverse(w.1 .0));
            let list: Vec<String> = w
                .iter()
                .take(6)
                .map(|&(f, k)| {
                    let (entity, kind) = kind(f);
                    format!("{entity} ({kind}) {}", show(k))
                })
                .collect();
            list.join(", ")
        };
        let za: usize = micro.values().sum();
        if za > 0 {
            let list = worst_six(micro.into_iter().map(|(f, k)| (f, (k, 0))).collect(), &|k| k.0.to_string());
            println!("  triangles with a side under 4 f32 ulps: {za}: {list}");
        }
        let tn: usize = thin.values().map(|v| v.0).sum();
        let tb: usize = thin.values().map(|v| v.1).sum();
        if tn > 0 {
            let list = worst_six(thin, &|k| format!("{}/{}", k.0, k.1));
            println!("  thin in f32 (altitude under 4 ulps): {tn}, {tb} with every corner shared: {list}");
        }
        let mut worst_c: Vec<_> = centroid_folds.into_iter().collect();
        worst_c.sort_by_key(|w| std::cmp::Reverse(w.1));
        for (f, k) in worst_c.into_iter().take(6) {
            let (entity, kind) = kind(f);
            println!("  centroid folds: face {entity} [{f}] ({kind}): {k}");
        }
        let mut worst: Vec<_> = per_face.into_iter().filter(|(_, (f, _))| *f > 0).collect();
        worst.sort_by_key(|w| std::cmp::Reverse(w.1 .0));
        for (f, (k, n)) in worst.into_iter().take(12) {
            let (entity, kind) = kind(f);
            println!("  face {entity} ({kind}): {k} of {n}");
        }
    }
    Ok(())
}
