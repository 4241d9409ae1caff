//! Every closed shell of the corpus and fixtures whose faces all mesh so far is a closed,
//! consistently oriented 2-manifold, and its curved triangles lie within the chord of the exact
//! surface (centroids inverted onto the face's surface). Faces not meshed yet are counted by
//! reason, so progress shows.

use cadto3d_tests::{closure, corpus_dir, fixtures_dir, step_files};
use mesher::{discretize_edges, mesh_shell, EdgeBounds, MeshOptions};
use nurbs::{InversionOptions, ShellId};
use std::collections::{BTreeMap, HashMap};

#[test]
fn meshed_closed_shells_are_watertight_and_within_the_chord() -> Result<(), Box<dyn std::error::Error>> {
    let dirs: Vec<_> = [corpus_dir(), fixtures_dir()].into_iter().flatten().collect();
    if dirs.is_empty() {
        eprintln!("skipped: neither CADTO3D_CORPUS nor CADTO3D_FIXTURES is set");
        return Ok(());
    }
    let (mut total, mut complete, mut faces, mut faces_ok, mut triangles) = (0usize, 0usize, 0usize, 0usize, 0usize);
    let mut reasons: BTreeMap<String, usize> = BTreeMap::new();
    let mut worst: f64 = 0.0;
    let mut open_in_file = 0usize;
    for dir in dirs {
        for path in step_files(&dir) {
            let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            let Ok(read) = step_parser::read(&std::fs::read(&path)?) else { continue };
            let m = &read.model;
            let opts = MeshOptions::default();
            let edges = discretize_edges(m, &opts)?;
            let bounds = EdgeBounds { chord: edges.chord, angle: opts.angle, max_edge: None };
            let voids: Vec<ShellId> = m.topology.solids.iter().flat_map(|so| so.voids.iter().copied()).collect();
            for si in 0..m.topology.shells.len() {
                let s = ShellId::from_index(si);
                let sh = &m.topology.shells[si];
                if !sh.is_closed || sh.faces.is_empty() {
                    continue;
                }
                // The file's own topology must be closed (every edge used by two face loops); a
                // CLOSED_SHELL that is not (occt_bug28414) cannot mesh closed.
                let mut edge_uses: HashMap<usize, usize> = HashMap::new();
                for f in &sh.faces {
                    for b in &m.topology.faces[f.face.index()].bounds {
                        if let nurbs::Loop::Edges(es) = &b.lp {
                            for e in es {
                                *edge_uses.entry(e.edge.index()).or_default() += 1;
                            }
                        }
                    }
                }
                if edge_uses.values().any(|&n| n != 2) {
                    open_in_file += 1;
                    continue;
                }
                total += 1;
                faces += sh.faces.len();
                let mesh = mesh_shell(m, s, &edges.polylines, &bounds);
                faces_ok += sh.faces.len() - mesh.failures.len();
                for (_, e) in &mesh.failures {
                    let r = e.to_string();
                    let r = r.split_once(": ").map_or(r.clone(), |(_, x)| x.to_string());
                    *reasons.entry(r).or_default() += 1;
                }
                // Triangle centroids within the chord of their face's surface (curved faces; a
                // stride keeps the test quick on big files).
                let stride = (mesh.triangles.len() / 4000).max(1);
                for (t, f) in mesh.triangles.iter().zip(&mesh.face_of_triangle).step_by(stride) {
                    let Some(sid) = m.topology.faces[f.index()].surface else { continue };
                    if matches!(m.geometry.surfaces[sid.index()], nurbs::Surface::Plane { .. }) {
                        continue;
                    }
                    let c =
                        (mesh.positions[t[0] as usize] + mesh.positions[t[1] as usize] + mesh.positions[t[2] as usize])
                            / 3.0;
                    let inv = m.geometry.invert_surface(sid, c, None, &InversionOptions::default())?;
                    worst = worst.max(inv.distance / bounds.chord);
                }
                if !mesh.failures.is_empty() {
                    continue;
                }
                let entity = sh.entity;
                let (open, misoriented, volume) = closure(&mesh.welded_positions(), &mesh.welded_triangles());
                assert_eq!(
                    (open, misoriented),
                    (0, 0),
                    "{name} shell {entity}: {open} open, {misoriented} misoriented edges"
                );
                assert!(voids.contains(&s) || volume > 0.0, "{name} shell {entity}: volume {volume}");
                complete += 1;
                triangles += mesh.triangles.len();
            }
        }
    }
    eprintln!("{complete}/{total} topologically closed shells fully meshed (watertight, outward), {triangles} triangles; faces meshed {faces_ok}/{faces}; worst centroid deviation {worst:.3} × chord; {open_in_file} CLOSED_SHELLs open in their file skipped");
    for (r, n) in &reasons {
        eprintln!("  {n:>5} faces: {r}");
    }
    assert!(worst <= 1.0, "a triangle centroid is {worst} × chord off its surface");
    assert!(complete > 0);
    Ok(())
}
