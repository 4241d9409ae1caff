//! Closed shells whose faces are all planar mesh into closed, consistently oriented
//! 2-manifolds by construction: every mesh edge is used by exactly two triangles in opposite
//! directions, and the enclosed volume is positive (outward normals).

use cadto3d_tests::{closure, corpus_dir, fixtures_dir, step_files};
use mesher::{discretize_edges, mesh_shell, EdgeBounds, MeshOptions};
use nurbs::{ShellId, Surface};

#[test]
fn planar_closed_shells_are_watertight() -> Result<(), Box<dyn std::error::Error>> {
    let dirs: Vec<_> = [corpus_dir(), fixtures_dir()].into_iter().flatten().collect();
    if dirs.is_empty() {
        eprintln!("skipped: neither CADTO3D_CORPUS nor CADTO3D_FIXTURES is set");
        return Ok(());
    }
    let (mut shells, mut triangles, mut files) = (0usize, 0usize, 0usize);
    for dir in dirs {
        for path in step_files(&dir) {
            let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            let Ok(read) = step_parser::read(&std::fs::read(&path)?) else { continue };
            let m = &read.model;
            let planar_closed: Vec<ShellId> = (0..m.topology.shells.len())
                .map(ShellId::from_index)
                .filter(|&s| {
                    let sh = &m.topology.shells[s.index()];
                    sh.is_closed
                        && !sh.faces.is_empty()
                        && sh.faces.iter().all(|f| {
                            let face = &m.topology.faces[f.face.index()];
                            face.surface
                                .is_some_and(|s| matches!(m.geometry.surfaces[s.index()], Surface::Plane { .. }))
                        })
                })
                .collect();
            if planar_closed.is_empty() {
                continue;
            }
            files += 1;
            // Void shells bound the solid from inside: their sign depends on how the file orients
            // the shell it references, so only their consistency is checked.
            let voids: Vec<ShellId> = m.topology.solids.iter().flat_map(|so| so.voids.iter().copied()).collect();
            let opts = MeshOptions::default();
            let edges = discretize_edges(m, &opts)?;
            let bounds = EdgeBounds { chord: edges.chord, angle: opts.angle, max_edge: None };
            for s in planar_closed {
                let mesh = mesh_shell(m, s, &edges.polylines, &bounds);
                let entity = m.topology.shells[s.index()].entity;
                assert!(mesh.failures.is_empty(), "{name} shell {entity}: {:?}", mesh.failures);
                let degenerate = mesh.triangles.iter().any(|t| t[0] == t[1] || t[1] == t[2] || t[0] == t[2]);
                assert!(!degenerate, "{name} shell {entity}: degenerate triangle");
                let (open, misoriented, volume) = closure(&mesh.welded_positions(), &mesh.welded_triangles());
                assert_eq!(open, 0, "{name} shell {entity}: {open} edges not used exactly twice");
                assert_eq!(misoriented, 0, "{name} shell {entity}: {misoriented} edges used twice in one direction");
                if voids.contains(&s) {
                    assert!(volume.abs() > 0.0, "{name} void shell {entity}: no volume");
                } else {
                    assert!(volume > 0.0, "{name} shell {entity}: volume {volume} (inward normals)");
                }
                shells += 1;
                triangles += mesh.triangles.len();
            }
        }
    }
    eprintln!("{shells} all-planar closed shells in {files} files: watertight and outward, {triangles} triangles");
    assert!(shells > 0, "no all-planar closed shell found");
    Ok(())
}
