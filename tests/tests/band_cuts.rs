//! A face between two loops that wind around a cylinder (a band) is meshed as one polygon: the
//! loops joined by a straight cut in (u,v). Where a loop turns back in the periodic coordinate,
//! a cut from its first point can cross the loop; the cut then starts at the next point whose
//! cut is clear. `pythonocc_cylinder_block`'s face #11706, a cylinder of radius 6.75 between a
//! circle and a loop of 29 edges reaching more than a period around, failed with "boundary
//! segments cross" before (and its solid was open); with the corpus present, every face of the
//! file meshes at 0.05 mm and 0.5 mm. (The solid's closure at the default options is asserted by
//! `closed_shells`; at 0.05 mm two neighbouring faces, #12171 and #12187, still share one
//! triangle over three common boundary points, an edge used four times.)

use cadto3d_tests::corpus_file;
use mesher::{mesh_model, Chord, MeshOptions};

#[test]
fn a_band_whose_loop_turns_back_is_cut_where_the_cut_is_clear() -> Result<(), Box<dyn std::error::Error>> {
    let Some(path) = corpus_file("pythonocc_cylinder_block.stp") else { return Ok(()) };
    let read = step_parser::read(&std::fs::read(&path)?)?;
    let m = &read.model;
    let mm = 1e-3 / m.units.length.si_factor;
    for chord in [0.05, 0.5] {
        let opts = MeshOptions { chord: Chord::Absolute(chord * mm), ..MeshOptions::default() };
        let mesh = mesh_model(m, &opts)?;
        assert!(mesh.edge_failures.is_empty(), "at {chord} mm: {:?}", mesh.edge_failures);
        for part in &mesh.parts {
            for item in &part.items {
                let sm = &item.mesh;
                let failed: Vec<String> =
                    sm.failures.iter().map(|(f, e)| format!("{}: {e}", m.topology.faces[f.index()].entity)).collect();
                assert!(failed.is_empty(), "at {chord} mm: {failed:?}");
            }
        }
    }
    Ok(())
}
