//! On a closed surface a loop that winds around nothing bounds a disk on one side and the rest
//! of the surface on the other; the loop's direction says which (the face lies on its left
//! about the face normal). A sphere of radius 5 cut by the plane x = 3 is either the cap
//! (area 2π·5·2) or the rest of the sphere (4π·25 − 2π·5·2), depending on the loop's
//! direction; both mesh to their own area within the chord. Before, the rest was meshed as
//! the cap (and OpenCascade's `bug28414` torus minus a disk as the disk).

use cadto3d_tests::{mesh_area, one_part_step};
use mesher::{mesh_model, Chord, MeshOptions};
use std::f64::consts::PI;

/// One sphere face bounded by the circle where the plane x = 3 cuts it, run in the circle's
/// direction (counter-clockwise about +x) when `forward`.
fn sphere_cut(forward: bool) -> Vec<u8> {
    let flag = if forward { ".T." } else { ".F." };
    let data = format!(
        "#1=CARTESIAN_POINT('',(0.,0.,0.));
#2=DIRECTION('',(0.,0.,1.));
#3=DIRECTION('',(1.,0.,0.));
#4=AXIS2_PLACEMENT_3D('',#1,#2,#3);
#5=SPHERICAL_SURFACE('',#4,5.);
#10=CARTESIAN_POINT('',(3.,0.,0.));
#11=AXIS2_PLACEMENT_3D('',#10,#3,#2);
#12=CIRCLE('',#11,4.);
#13=CARTESIAN_POINT('',(3.,0.,4.));
#14=VERTEX_POINT('',#13);
#15=EDGE_CURVE('',#14,#14,#12,.T.);
#16=ORIENTED_EDGE('',*,*,#15,{flag});
#17=EDGE_LOOP('',(#16));
#18=FACE_BOUND('',#17,.T.);
#19=ADVANCED_FACE('',(#18),#5,.T.);
#20=OPEN_SHELL('',(#19));
#21=SHELL_BASED_SURFACE_MODEL('',(#20));
"
    );
    one_part_step(&data, "#21")
}

fn meshed_area(bytes: &[u8], chord: f64) -> Result<f64, Box<dyn std::error::Error>> {
    let read = step_parser::read(bytes)?;
    let opts = MeshOptions { chord: Chord::Absolute(chord), ..MeshOptions::default() };
    let mesh = mesh_model(&read.model, &opts)?;
    let part = &mesh.parts[0];
    assert_eq!(part.failures().count(), 0, "{:?}", part.failures().collect::<Vec<_>>());
    assert!(part.max_error() <= chord, "error {} over {chord}", part.max_error());
    let sm = &part.items[0].mesh;
    Ok(mesh_area(&sm.positions, &sm.triangles))
}

#[test]
fn a_loop_on_a_sphere_bounds_the_cap_or_the_rest() -> Result<(), Box<dyn std::error::Error>> {
    let chord = 0.005;
    let cap = 2.0 * PI * 5.0 * 2.0;
    let rest = 4.0 * PI * 25.0 - cap;
    // An inscribed mesh within the chord loses at most its area × 2·chord/R.
    let slack = |a: f64| a * 2.0 * chord / 5.0 + 1e-9;
    let a = meshed_area(&sphere_cut(true), chord)?;
    assert!(a <= cap && a >= cap - slack(cap), "cap: area {a}, exact {cap}");
    let a = meshed_area(&sphere_cut(false), chord)?;
    assert!(a <= rest && a >= rest - slack(rest), "rest: area {a}, exact {rest}");
    Ok(())
}

/// OpenCascade's `bug28414`: one torus face (R 19, r 5) minus a disk, alone in its shell. It
/// meshes to the torus's area less the disk's (it used to be the disk), and its UVs are split
/// for distortion in two (splitting into as many parts as the excess asked gave ten); the
/// packing may cut one of the two, a band over 1.5 times longer than wide, into two pieces
/// (0.38 of the square whole, 0.45 cut).
#[test]
fn a_torus_minus_a_disk_is_the_rest_of_the_torus_in_two_charts() -> Result<(), Box<dyn std::error::Error>> {
    let Some(path) = cadto3d_tests::corpus_file("occt_bug28414_bug_toroidal_surface.stp") else { return Ok(()) };
    let out = cadto3d::convert(&std::fs::read(&path)?, &cadto3d::Options::default())?;
    let part = &out.report.parts[0];
    assert_eq!((part.faces, part.faces_meshed), (1, 1));
    assert!(part.max_chord_error <= part.chord, "error {} over {}", part.max_chord_error, part.chord);
    // The whole torus is 4π²·R·r ≈ 3750.5 mm²; the disk the loop bounds is under 160 mm²
    // (the face's exact area, from OpenCascade, is 3593.3).
    let area: f64 = out
        .scene
        .meshes
        .iter()
        .flat_map(|m| &m.primitives)
        .map(|p| {
            let positions: Vec<nurbs::Vec3> = p.positions.iter().map(|&[x, y, z]| nurbs::Vec3::new(x, y, z)).collect();
            mesh_area(&positions, &p.triangles)
        })
        .sum();
    assert!((area - 3593.3).abs() < 0.01 * 3593.3, "area {area}");
    let uv = part.uv.as_ref().ok_or("no UV report")?;
    assert!(uv.charts <= 3, "{} charts", uv.charts);
    Ok(())
}
