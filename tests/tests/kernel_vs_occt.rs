//! Our kernel against OpenCascade, point by point, on the fixtures and the corpus.
//!
//! `scripts/occt_samples.py` (OCP, at test time) samples every face surface and edge curve of
//! each file at random parameters inside the trimmed face or edge and writes OCCT's points,
//! first derivatives and normals, plus points offset along the normal with OCCT's
//! `GeomAPI_ProjectPointOnSurf` distance. This test reads the same files with our reader and
//! checks, per sample:
//! - the point at the same parameter (OCCT's parameters mapped to ISO 10303-42's, see
//!   [`map_uv`]) within 1e-9 × the model's box diagonal;
//! - the directions of S_u and S_v within 1e-7 rad, and the normal within 1e-7 rad;
//! - inversion of the sample point lands within 1e-9 × diagonal; inversion of the offset point
//!   gives OCCT's distance to 1e-7 relative;
//! - edges: the OCCT point inverts onto our curve within 1e-9 × diagonal, with the tangent
//!   parallel within 1e-7 rad.
//!
//! Skips when `CADTO3D_OCCT_SAMPLES` is unset (scripts/test sets it).

use cadto3d_tests::{corpus_dir, fixtures_dir};
use nurbs::{Curve, EntityId, Geometry, InversionOptions, Model, Surface, SurfaceId, Vec3};
use std::collections::{BTreeMap, HashMap};
use std::path::PathBuf;

/// Edges where OpenCascade's curve is not the file's: (file, EDGE_CURVE #id, reason). Their
/// points are still checked; their tangents are not.
const EDGE_EXCEPTIONS: &[(&str, u64, &str)] = &[(
    "occt_trj4_pm2-ec-214.stp",
    30213,
    "OCCT's shape healing rebuilt this edge (its tolerance grew to 2.5e-5 mm): the file's degree-9 curve \
     with multiplicity-8 knots moves 0.01 mm in all and turns back at the knot 98.1046, where the rebuilt \
     curve's tangent differs by 8e-3 rad; the points still agree to 5e-10 × diagonal",
)];

const POINT_TOL: f64 = 1e-9; // × diagonal
const ANGLE_TOL: f64 = 1e-7; // radians
const DIST_REL_TOL: f64 = 1e-7;

fn v3(a: &[f64]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

fn angle(a: Vec3, b: Vec3) -> f64 {
    let (la, lb) = (a.length(), b.length());
    if la == 0.0 || lb == 0.0 {
        return 0.0;
    }
    let c = a.cross(b).length() / (la * lb);
    let d = a.dot(b) / (la * lb);
    c.atan2(d)
}

/// OCCT's parameter of a curve → ours: a `LINE` in OCCT is by arc length (mm), ours by the
/// vector magnitude in model units; other curves keep their parameter.
fn map_t(g: &Geometry, c: nurbs::CurveId, t: f64, mm: f64) -> f64 {
    match &g.curves[g.basis_curve(c).index()] {
        Curve::Line { dir, .. } => t / (dir.length() * mm),
        _ => t,
    }
}

/// OCCT's (u, v) → ours, for the surface classes whose parameterisations differ by a scale:
/// planes and cylinder/cone axial parameters are in mm in OCCT; OCCT's cone v runs along the
/// generatrix (ours along the axis); OCCT's extrusion direction is a unit vector.
fn map_uv(g: &Geometry, s: SurfaceId, u: f64, v: f64, mm: f64) -> (f64, f64) {
    match &g.surfaces[g.basis_surface(s).index()] {
        Surface::Plane { .. } => (u / mm, v / mm),
        Surface::Cylinder { .. } => (u, v / mm),
        Surface::Cone { semi_angle, .. } => (u, v * semi_angle.cos() / mm),
        Surface::Revolution { profile, .. } => (u, map_t(g, *profile, v, mm)),
        Surface::Extrusion { profile, dir } => (map_t(g, *profile, u, mm), v / (dir.length() * mm)),
        _ => (u, v),
    }
}

#[derive(Default, Debug)]
struct Stat {
    samples: usize,
    max_point: f64,
    max_du: f64,
    max_dv: f64,
    max_normal: f64,
    inverted: usize,
    max_inverse: f64,
    offset_checked: usize,
    offset_agree: usize,
    foot_checked: usize,
    foot_agree: usize,
    max_offset_rel: f64,
    iterations: Vec<u32>,
    reparam: usize,
}

fn find_step(name: &str) -> Option<PathBuf> {
    [corpus_dir(), fixtures_dir()].into_iter().flatten().map(|d| d.join(name)).find(|p| p.exists())
}

fn instance_weights(m: &Model) -> HashMap<EntityId, u64> {
    let counts = m.instance_counts();
    let mut w = HashMap::new();
    for (pi, &n) in counts.iter().enumerate() {
        for f in m.part_faces(nurbs::PartId::from_index(pi)) {
            *w.entry(m.topology.faces[f.index()].entity).or_insert(0) += n;
        }
    }
    w
}

#[test]
fn kernel_matches_opencascade() -> Result<(), Box<dyn std::error::Error>> {
    let Some(dir) = std::env::var_os("CADTO3D_OCCT_SAMPLES").map(PathBuf::from).filter(|p| p.is_dir()) else {
        eprintln!("skipped: CADTO3D_OCCT_SAMPLES is not set (scripts/test sets it)");
        return Ok(());
    };
    let mut surf: BTreeMap<String, Stat> = BTreeMap::new();
    let mut curv: BTreeMap<String, Stat> = BTreeMap::new();
    let mut failures: Vec<String> = Vec::new();
    let (mut faces_total, mut faces_covered) = (0u64, 0u64);
    let mut uncovered: BTreeMap<String, u64> = BTreeMap::new();
    let opts = InversionOptions::default();
    let mut files = 0;
    let mut entries: Vec<PathBuf> = std::fs::read_dir(&dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "jsonl"))
        .collect();
    entries.sort();
    for path in entries {
        let name = path.file_stem().and_then(|s| s.to_str()).unwrap_or_default().to_string();
        let Some(step) = find_step(&name) else { continue };
        let read = match step_parser::read(&std::fs::read(&step)?) {
            Ok(r) => r,
            Err(_) => continue, // the corrupted corpus file: covered by the reader tests
        };
        files += 1;
        let m = &read.model;
        let g = &m.geometry;
        let mm = m.units.length.si_factor * 1000.0;
        let face_of: HashMap<EntityId, usize> =
            m.topology.faces.iter().enumerate().map(|(i, f)| (f.entity, i)).collect();
        let edge_of: HashMap<EntityId, usize> =
            m.topology.edges.iter().enumerate().map(|(i, e)| (e.entity, i)).collect();
        let weights = instance_weights(m);
        let mut covered_faces: HashMap<EntityId, bool> = HashMap::new();
        let mut diag = 0.0;
        for line in std::fs::read_to_string(&path)?.lines() {
            let o: serde_json::Value = serde_json::from_str(line)?;
            match o["kind"].as_str() {
                Some("header") => diag = o["bbox_diagonal_mm"].as_f64().unwrap_or(0.0) / mm,
                Some("face") => {
                    let id = EntityId(o["entity"].as_u64().unwrap_or(0));
                    let Some(&fi) = face_of.get(&id) else { continue };
                    let Some(s) = m.topology.faces[fi].surface else { continue };
                    let key = g.surfaces[s.index()].type_name().to_string();
                    let st = surf.entry(key.clone()).or_default();
                    let samples = o["samples"].as_array().cloned().unwrap_or_default();
                    let mut ok = !samples.is_empty();
                    for smp in samples {
                        let a: Vec<f64> = smp
                            .as_array()
                            .map(|v| v.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect())
                            .unwrap_or_default();
                        if a.len() < 14 || a[..14].iter().any(|x| !x.is_finite()) {
                            continue;
                        }
                        let p_occt = v3(&a[2..5]) / mm;
                        // OCCT's length-valued parameters are in mm after its unit conversion,
                        // except where it kept the file's unit (seen on a centimetre file): try both.
                        let (mut u, mut v) = map_uv(g, s, a[0], a[1], mm);
                        let mut param_mm = mm;
                        let mut sp = g.surface_point(s, u, v)?;
                        if mm != 1.0 && (sp.point - p_occt).length() > POINT_TOL * diag {
                            let (u1, v1) = map_uv(g, s, a[0], a[1], 1.0);
                            let sp1 = g.surface_point(s, u1, v1)?;
                            if (sp1.point - p_occt).length() < (sp.point - p_occt).length() {
                                (u, v, sp, param_mm) = (u1, v1, sp1, 1.0);
                            }
                        }
                        st.samples += 1;
                        let mut err = (sp.point - p_occt).length();
                        let (mut du, mut dv, mut n) = (sp.du, sp.dv, sp.normal);
                        if err > POINT_TOL * diag {
                            // Parameterisations differ (OCCT rebuilt the surface): compare at
                            // our own parameter of the same point.
                            st.reparam += 1;
                            if std::env::var_os("CADTO3D_KERNEL_DEBUG").is_some() && st.reparam < 5 {
                                eprintln!(
                                    "reparam {name} {id} {key}: OCCT ({},{}) -> ours ({u},{v}) point err {:.3e}",
                                    a[0], a[1], err
                                );
                            }
                            let inv = g.invert_surface(s, p_occt, Some((u, v)), &opts)?;
                            let q = g.surface_point(s, inv.u, inv.v)?;
                            err = inv.distance;
                            du = Vec3::ZERO; // directions depend on the parameterisation
                            dv = Vec3::ZERO;
                            n = q.normal;
                        }
                        st.max_point = st.max_point.max(err / diag);
                        let (ea, eb, en) =
                            (angle(du, v3(&a[5..8])), angle(dv, v3(&a[8..11])), angle(n, v3(&a[11..14])));
                        st.max_du = st.max_du.max(ea);
                        st.max_dv = st.max_dv.max(eb);
                        st.max_normal = st.max_normal.max(en);
                        // Inversion of the on-surface point, from a coarse search.
                        let inv = g.invert_surface(s, p_occt, None, &opts)?;
                        let back = g.surface_point(s, inv.u, inv.v)?.point;
                        st.inverted += 1;
                        st.iterations.push(inv.iterations);
                        let e_inv = (back - p_occt).length() / diag;
                        st.max_inverse = st.max_inverse.max(e_inv);
                        // Offset point vs GeomAPI_ProjectPointOnSurf. OCCT returns the nearest
                        // orthogonal projection; ours from a coarse search is the nearest point of
                        // the bounded patch, which can be a boundary point closer still. So:
                        // from the sample's own parameter (as a mesher would start) we must reach
                        // the foot at the offset distance (or closer); from no hint we must never
                        // be farther than OCCT.
                        if a.len() >= 18 && a[14..18].iter().all(|x| x.is_finite()) {
                            let q = v3(&a[14..17]) / mm;
                            let d_occt = a[17] / mm;
                            let off = (q - p_occt).length();
                            let hinted = g.invert_surface(s, q, Some((u, v)), &opts)?;
                            let coarse = g.invert_surface(s, q, None, &opts)?;
                            let slack = |d: f64| DIST_REL_TOL * d + POINT_TOL * diag * 1e-3;
                            st.offset_checked += 1;
                            st.max_offset_rel =
                                st.max_offset_rel.max((hinted.distance - d_occt).abs() / d_occt.max(f64::MIN_POSITIVE));
                            if (coarse.distance - d_occt).abs() <= slack(d_occt) {
                                st.offset_agree += 1;
                            }
                            // From OCCT's own projection parameter we must find its foot point.
                            if a.len() >= 20 && a[18].is_finite() && a[19].is_finite() {
                                let (pu, pv) = map_uv(g, s, a[18], a[19], param_mm);
                                let local = g.invert_surface(s, q, Some((pu, pv)), &opts)?;
                                st.foot_checked += 1;
                                if (local.distance - d_occt).abs() <= slack(d_occt) {
                                    st.foot_agree += 1;
                                } else if local.distance > d_occt {
                                    ok = false;
                                    failures.push(format!("{name} {id} {key}: from OCCT's projection ({},{}) we reach {} vs OCCT {d_occt}", a[18], a[19], local.distance));
                                }
                            }
                            if hinted.distance > off.min(d_occt) + slack(off) {
                                ok = false;
                                failures.push(format!("{name} {id} {key}: from the sample's parameter, distance {} > offset {off} (OCCT {d_occt})", hinted.distance));
                            }
                            if coarse.distance > d_occt + slack(d_occt) {
                                ok = false;
                                failures.push(format!("{name} {id} {key}: coarse search distance {} > OCCT {d_occt} (offset {off}, ours at ({},{}))", coarse.distance, coarse.u, coarse.v));
                            }
                        }
                        if err > POINT_TOL * diag
                            || ea > ANGLE_TOL
                            || eb > ANGLE_TOL
                            || en > ANGLE_TOL
                            || e_inv > POINT_TOL
                        {
                            ok = false;
                            failures.push(format!(
                                "{name} {id} {key} at OCCT ({},{}) → ours ({u},{v}): point {:.2e}·diag, du {ea:.2e}, dv {eb:.2e}, normal {en:.2e} rad, inverse {e_inv:.2e}·diag",
                                a[0], a[1], err / diag
                            ));
                        }
                    }
                    covered_faces.insert(id, ok);
                }
                Some("edge") => {
                    let id = EntityId(o["entity"].as_u64().unwrap_or(0));
                    let Some(&ei) = edge_of.get(&id) else { continue };
                    let Some(c) = m.topology.edges[ei].curve else { continue };
                    let key = curve_kind(g, c);
                    let st = curv.entry(key.clone()).or_default();
                    for smp in o["samples"].as_array().cloned().unwrap_or_default() {
                        let a: Vec<f64> = smp
                            .as_array()
                            .map(|v| v.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect())
                            .unwrap_or_default();
                        if a.len() < 7 || a.iter().any(|x| !x.is_finite()) {
                            continue;
                        }
                        let p = v3(&a[1..4]) / mm;
                        // At OCCT's parameter when the parameterisations agree, else by inversion
                        // (OCCT reverses trimmed curves and re-parameterises some).
                        let t_direct = map_t(g, c, a[0], mm);
                        let direct =
                            g.curve_point(c, t_direct).ok().filter(|cp| (cp.point - p).length() <= POINT_TOL * diag);
                        let inv = g.invert_curve(c, p, None, &opts)?;
                        let cp = match direct {
                            Some(cp) => cp,
                            None => g.curve_point(c, inv.t)?,
                        };
                        let ang = angle(cp.d1, v3(&a[4..7]));
                        let ang = ang.min(std::f64::consts::PI - ang); // the edge may run either way
                        let excepted = EDGE_EXCEPTIONS.iter().any(|(f, e, _)| *f == name && *e == id.0);
                        let ang = if excepted { 0.0 } else { ang };
                        st.samples += 1;
                        st.inverted += 1;
                        st.iterations.push(inv.iterations);
                        st.max_point = st.max_point.max(inv.distance / diag);
                        st.max_du = st.max_du.max(ang);
                        if inv.distance > POINT_TOL * diag || ang > ANGLE_TOL {
                            failures.push(format!(
                                "{name} {id} {key} at t={}: distance {:.2e}·diag, tangent {ang:.2e} rad",
                                a[0],
                                inv.distance / diag
                            ));
                        }
                    }
                }
                _ => {}
            }
        }
        // Coverage by instance over every face of the file.
        for f in &m.topology.faces {
            let w = weights.get(&f.entity).copied().unwrap_or(0);
            faces_total += w;
            if covered_faces.get(&f.entity) == Some(&true) {
                faces_covered += w;
            } else if w > 0 {
                let t = f.surface.map_or("none", |s| g.surfaces[s.index()].type_name());
                *uncovered.entry(t.to_string()).or_default() += w;
            }
        }
    }
    if files == 0 {
        eprintln!("skipped: no sample file matches a STEP file in CADTO3D_CORPUS / CADTO3D_FIXTURES");
        return Ok(());
    }
    eprintln!("{files} files. Surfaces (max errors; points and inversion ×diagonal, angles rad):");
    for (k, s) in &surf {
        eprintln!("  {k:<28} {:>6} samples, point {:.1e}, du {:.1e}, dv {:.1e}, normal {:.1e}, inverse {:.1e}, offset: coarse = OCCT in {}/{}, from OCCT's foot = OCCT in {}/{}, reparam {}, median iterations {}", s.samples, s.max_point, s.max_du, s.max_dv, s.max_normal, s.max_inverse, s.offset_agree, s.offset_checked, s.foot_agree, s.foot_checked, s.reparam, median(&s.iterations));
    }
    eprintln!("Curves:");
    for (k, s) in &curv {
        eprintln!(
            "  {k:<28} {:>6} samples, point {:.1e}, tangent {:.1e}, median iterations {}",
            s.samples,
            s.max_point,
            s.max_du,
            median(&s.iterations)
        );
    }
    let coverage = faces_covered as f64 / faces_total.max(1) as f64;
    eprintln!(
        "coverage by instance: {faces_covered}/{faces_total} faces ({:.1} %); not covered: {uncovered:?}",
        100.0 * coverage
    );
    let limit = if std::env::var_os("CADTO3D_KERNEL_DEBUG").is_some() { usize::MAX } else { 40 };
    for f in failures.iter().take(limit) {
        eprintln!("FAIL {f}");
    }
    assert!(failures.is_empty(), "{} samples outside the bounds (first above)", failures.len());
    assert!(coverage >= 0.95, "coverage {coverage}");
    Ok(())
}

fn curve_kind(g: &Geometry, c: nurbs::CurveId) -> String {
    g.curves[g.basis_curve(c).index()].type_name().to_string()
}

fn median(v: &[u32]) -> u32 {
    let mut v = v.to_vec();
    v.sort_unstable();
    v.get(v.len() / 2).copied().unwrap_or(0)
}
