//! A `CURVE_BOUNDED_SURFACE` standing alone in a `GEOMETRIC_SET` is bounded by its boundary
//! curves, not by its basis surface's natural boundary: a plane (unbounded) trimmed to a 10 × 10
//! square by two polylines, with a circular hole of radius 3, meshes to the square's area
//! minus the hole's, within the chord. The square's corners are kept because each composite
//! segment becomes an edge of its own. With an implicit outer boundary the reader warns; a
//! boundary whose segments do not join fails the face with the reason.

use cadto3d_tests::{mesh_area, one_part_step};
use mesher::{mesh_model, MeshOptions};
use nurbs::{Loop, ShapeKind};

/// A part whose shape is a geometric set holding one curve-bounded plane; `implicit` is the
/// surface's `implicit_outer` flag; with `gap` the second polyline starts half a unit from where
/// the first one ends.
fn file(implicit: bool, gap: bool) -> Vec<u8> {
    let flag = if implicit { ".T." } else { ".F." };
    let last = if gap { "#19" } else { "#12" };
    let data = format!(
        "#1=CARTESIAN_POINT('',(0.,0.,0.));
#2=DIRECTION('',(0.,0.,1.));
#3=DIRECTION('',(1.,0.,0.));
#4=AXIS2_PLACEMENT_3D('',#1,#2,#3);
#5=PLANE('',#4);
#10=CARTESIAN_POINT('',(0.,0.,0.));
#11=CARTESIAN_POINT('',(10.,0.,0.));
#12=CARTESIAN_POINT('',(10.,10.,0.));
#13=CARTESIAN_POINT('',(0.,10.,0.));
#14=POLYLINE('',(#10,#11,#12));
#15=POLYLINE('',(#10,#13,{last}));
#19=CARTESIAN_POINT('',(10.,9.5,0.));
#16=COMPOSITE_CURVE_SEGMENT(.CONTINUOUS.,.T.,#14);
#17=COMPOSITE_CURVE_SEGMENT(.CONTINUOUS.,.F.,#15);
#18=BOUNDARY_CURVE('',(#16,#17),.F.);
#20=CARTESIAN_POINT('',(5.,5.,0.));
#21=AXIS2_PLACEMENT_3D('',#20,#2,#3);
#22=CIRCLE('',#21,3.);
#23=COMPOSITE_CURVE_SEGMENT(.CONTINUOUS.,.F.,#22);
#24=BOUNDARY_CURVE('',(#23),.F.);
#25=CURVE_BOUNDED_SURFACE('sheet',#5,(#18,#24),{flag});
#26=GEOMETRIC_SET('',(#25));
"
    );
    one_part_step(&data, "#26")
}

#[test]
fn boundary_curves_trim_the_surface() -> Result<(), Box<dyn std::error::Error>> {
    let read = step_parser::read(&file(false, false))?;
    let m = &read.model;
    assert!(read.report.warnings.is_empty(), "{:?}", read.report.warnings);
    let items = &m.parts[0].items;
    assert_eq!(items.len(), 1);
    let ShapeKind::Face(f) = items[0].kind else { panic!("not a face: {:?}", items[0].kind) };
    let bounds = &m.topology.faces[f.index()].bounds;
    let edges: Vec<usize> = bounds
        .iter()
        .map(|b| match &b.lp {
            Loop::Edges(e) => e.len(),
            other => panic!("not an edge loop: {other:?}"),
        })
        .collect();
    assert_eq!(edges, [2, 1], "one edge per composite segment");

    let chord = 0.01;
    let opts = MeshOptions { chord: mesher::Chord::Absolute(chord), ..MeshOptions::default() };
    let mesh = mesh_model(m, &opts)?;
    let part = &mesh.parts[0];
    assert_eq!(part.failures().count(), 0, "{:?}", part.failures().collect::<Vec<_>>());
    let sm = &part.items[0].mesh;
    let area = mesh_area(&sm.positions, &sm.triangles);
    let exact = 100.0 - std::f64::consts::PI * 9.0;
    // An inscribed polygon of the hole within the chord leaves at most its perimeter × chord.
    let slack = 2.0 * std::f64::consts::PI * 3.0 * chord;
    assert!(area >= exact && area <= exact + slack, "area {area}, exact {exact}");
    for corner in [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]] {
        assert!(sm.positions.iter().any(|p| [p.x, p.y] == corner), "corner {corner:?} is not a vertex");
    }
    Ok(())
}

#[test]
fn an_implicit_outer_boundary_is_warned() -> Result<(), Box<dyn std::error::Error>> {
    let read = step_parser::read(&file(true, false))?;
    assert!(
        read.report.warnings.iter().any(|w| w.message.contains("implicit outer boundary")),
        "{:?}",
        read.report.warnings
    );
    Ok(())
}

#[test]
fn segments_that_do_not_join_fail_the_face() -> Result<(), Box<dyn std::error::Error>> {
    let read = step_parser::read(&file(false, true))?;
    assert!(read.model.parts[0].items.is_empty(), "{:?}", read.model.parts[0].items);
    let w = read.report.warnings.iter().find(|w| w.message.contains("from where the one before it ends"));
    assert!(w.is_some_and(|w| w.message.starts_with("surface skipped")), "{:?}", read.report.warnings);
    Ok(())
}
