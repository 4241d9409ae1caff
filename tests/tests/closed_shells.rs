//! Every corpus file and fixture goes through the whole mesher (`mesh_model`, faces in parallel)
//! and the GLB writer. Every solid or closed shell whose faces all mesh must come out a closed,
//! consistently oriented 2-manifold with positive volume (voids negative), closed also when welded
//! by position (as an importer welds a GLB), its curved triangles
//! within the chord of the exact surface (centroids inverted onto the face's surface), and the
//! GLB must be well formed, in metres, with one node per instance. Where the Khronos validator is
//! installed (`gltf-validate` on PATH, from ../shared/tools), every GLB must have 0 errors and
//! 0 warnings. Every face of a closed shell must mesh; those that do not are listed by reason.

use cadto3d_tests::{
    closure, closure_by_position, corpus_dir, fixtures_dir, gltf_validator, step_files, validate_gltf,
};
use mesher::{mesh_model, MeshOptions};
use nurbs::{InversionOptions, ShapeKind};
use std::collections::{BTreeMap, HashMap};

#[test]
fn meshed_closed_shells_are_watertight_and_within_the_chord() -> Result<(), Box<dyn std::error::Error>> {
    let dirs: Vec<_> = [corpus_dir(), fixtures_dir()].into_iter().flatten().collect();
    if dirs.is_empty() {
        eprintln!("skipped: neither CADTO3D_CORPUS nor CADTO3D_FIXTURES is set");
        return Ok(());
    }
    let validate = gltf_validator();
    let scratch = std::env::temp_dir().join(format!("cadto3d-closed-{}", std::process::id()));
    std::fs::create_dir_all(&scratch)?;
    let (mut total, mut complete, mut faces, mut faces_ok, mut triangles) = (0usize, 0usize, 0usize, 0usize, 0usize);
    let (mut glbs, mut validated) = (0usize, 0usize);
    let mut reasons: BTreeMap<String, usize> = BTreeMap::new();
    let mut not_meshed: Vec<String> = Vec::new();
    let (mut worst, mut worst_at): (f64, String) = (0.0, String::new());
    let mut open_in_file = 0usize;
    for dir in dirs {
        for path in step_files(&dir) {
            let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            let Ok(read) = step_parser::read(&std::fs::read(&path)?) else { continue };
            let m = &read.model;
            let mesh = mesh_model(m, &MeshOptions::default())?;
            for pm in &mesh.parts {
                for item in &pm.items {
                    let shells: Vec<nurbs::ShellId> = match item.kind {
                        ShapeKind::Solid(s) => {
                            let so = &m.topology.solids[s.index()];
                            std::iter::once(so.outer).chain(so.voids.iter().copied()).collect()
                        }
                        ShapeKind::Shell(s) => vec![s],
                        _ => continue,
                    };
                    if !item.closed || shells.iter().any(|s| m.topology.shells[s.index()].faces.is_empty()) {
                        continue;
                    }
                    // The file's own topology must be closed (every edge used by two face loops);
                    // a CLOSED_SHELL that is not (occt_bug28414) cannot mesh closed.
                    let mut edge_uses: HashMap<usize, usize> = HashMap::new();
                    let mut n_faces = 0;
                    for s in &shells {
                        for f in &m.topology.shells[s.index()].faces {
                            n_faces += 1;
                            for b in &m.topology.faces[f.face.index()].bounds {
                                if let nurbs::Loop::Edges(es) = &b.lp {
                                    for e in es {
                                        *edge_uses.entry(e.edge.index()).or_default() += 1;
                                    }
                                }
                            }
                        }
                    }
                    if edge_uses.values().any(|&n| n != 2) {
                        open_in_file += 1;
                        continue;
                    }
                    total += 1;
                    faces += n_faces;
                    let sm = &item.mesh;
                    faces_ok += n_faces - sm.failures.len();
                    for (_, e) in &sm.failures {
                        not_meshed.push(format!("{name}: {e}"));
                        let r = e.to_string();
                        let r = r.split_once("): ").map_or(r.clone(), |(_, x)| x.to_string());
                        *reasons.entry(r).or_default() += 1;
                    }
                    // Triangle centroids within the chord of their face's surface (curved faces; a
                    // stride keeps the test quick on big files).
                    let stride = (sm.triangles.len() / 2000).max(1);
                    for (t, f) in sm.triangles.iter().zip(&sm.face_of_triangle).step_by(stride) {
                        let Some(sid) = m.topology.faces[f.index()].surface else { continue };
                        if matches!(m.geometry.surfaces[sid.index()], nurbs::Surface::Plane { .. }) {
                            continue;
                        }
                        let c =
                            (sm.positions[t[0] as usize] + sm.positions[t[1] as usize] + sm.positions[t[2] as usize])
                                / 3.0;
                        let inv = m.geometry.invert_surface(sid, c, None, &InversionOptions::default())?;
                        if inv.distance / pm.chord > worst {
                            worst = inv.distance / pm.chord;
                            worst_at = format!("{name} face {}", m.topology.faces[f.index()].entity);
                        }
                    }
                    if !sm.failures.is_empty() {
                        continue;
                    }
                    let entity = m.topology.shells[shells[0].index()].entity;
                    let (open, misoriented, volume) = closure(&sm.welded_positions(), &sm.welded_triangles());
                    assert_eq!(
                        (open, misoriented),
                        (0, 0),
                        "{name} shell {entity}: {open} open, {misoriented} misoriented edges"
                    );
                    assert!(volume > 0.0, "{name} shell {entity}: volume {volume}");
                    let by_position = closure_by_position(&sm.welded_positions(), &sm.welded_triangles());
                    assert_eq!(
                        by_position, 0,
                        "{name} shell {entity}: {by_position} edges not used twice once welded by position"
                    );
                    complete += 1;
                    triangles += sm.triangles.len();
                }
            }
            // The GLB of the whole file.
            let scene = cadto3d::build_scene(m, &[mesh.parts.iter().collect()], cadto3d::export::Up::Z);
            let glb = cadto3d::export::to_glb(&scene)?;
            assert_eq!(&glb[..4], b"glTF", "{name}");
            assert_eq!(scene.nodes.len(), m.instances().len(), "{name}: one node per instance");
            glbs += 1;
            if let Some(v) = &validate {
                let out = scratch.join(format!("{glbs}.glb"));
                std::fs::write(&out, &glb)?;
                let text = validate_gltf(v, &out)?;
                assert!(text.contains("errors=0 warnings=0"), "{name}: validator says {text}");
                validated += 1;
                std::fs::remove_file(&out)?;
            }
        }
    }
    std::fs::remove_dir_all(&scratch)?;
    eprintln!("{complete}/{total} topologically closed solids and shells fully meshed (watertight, outward), {triangles} triangles; faces meshed {faces_ok}/{faces}; worst centroid deviation {worst:.3} × chord ({worst_at}); {open_in_file} closed items open in their file skipped; {glbs} GLBs written, {validated} validated clean");
    for (r, n) in &reasons {
        eprintln!("  {n:>5} faces: {r}");
    }
    assert!(worst <= 1.0, "a triangle centroid of {worst_at} is {worst} × chord off its surface");
    assert!(complete > 0);
    // Every face of every closed shell meshes.
    assert_eq!((faces_ok, complete), (faces, total), "faces not meshed: {not_meshed:?}");
    Ok(())
}

/// A `CLOSED_SHELL` whose faces leave edges bounding one face is warned about when read, naming
/// the shell (occt_bug28414: a torus face bounded by one loop of two edges); the fixtures, all
/// closed solids, are not.
#[test]
fn a_shell_declared_closed_but_open_is_warned_about() -> Result<(), Box<dyn std::error::Error>> {
    let warned = |path: &std::path::Path| -> Result<Vec<String>, Box<dyn std::error::Error>> {
        let read = step_parser::read(&std::fs::read(path)?)?;
        Ok(read
            .report
            .warnings
            .iter()
            .filter(|w| w.message.contains("declared closed"))
            .map(|w| w.to_string())
            .collect())
    };
    if let Some(dir) = fixtures_dir() {
        for path in step_files(&dir) {
            let w = warned(&path)?;
            assert!(w.is_empty(), "{}: {w:?}", path.display());
        }
    }
    let Some(corpus) = corpus_dir() else {
        eprintln!("skipped the corpus file: CADTO3D_CORPUS is not set");
        return Ok(());
    };
    let w = warned(&corpus.join("occt_bug28414_bug_toroidal_surface.stp"))?;
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].contains("#971 CLOSED_SHELL") && w[0].contains("2 of its edges") && w[0].contains("(the first #3297)"),
        "{w:?}"
    );
    Ok(())
}

/// A whole sphere meshed finer than the fixed 60 000 refinement points allowed: the cap follows
/// what the face's metric says the bounds ask (at `--quality max` the sphere fixture takes about
/// 174 000 points, and 37 faces of the corpus and fixtures failed there). R 10 mm at a chord of
/// 1 µm takes about 82 000.
#[test]
fn a_whole_sphere_finer_than_60000_points_meshes() -> Result<(), Box<dyn std::error::Error>> {
    let step = cadto3d_tests::ball_step("10.");
    let read = step_parser::read(&step)?;
    let opts = MeshOptions { chord: mesher::Chord::Absolute(1e-3), ..MeshOptions::default() };
    let mesh = mesh_model(&read.model, &opts)?;
    let item = &mesh.parts[0].items[0];
    assert!(item.mesh.failures.is_empty(), "{:?}", item.mesh.failures);
    assert!(item.mesh.is_watertight());
    let points = item.mesh.welded_count();
    // Welded points, boundary ones included: a few hundred on the seam and at the poles.
    assert!(points > 61_000, "{points} points: the case no longer needs more than the old cap");
    assert!(mesh.parts[0].max_error() <= 1e-3, "error {}", mesh.parts[0].max_error());
    Ok(())
}
