//! The generated fixtures (`scripts/gen_fixtures.py`, in `CADTO3D_FIXTURES`) read with
//! OpenCascade's face/shell/solid counts (`occt_faces.tsv` beside them, written by
//! `scripts/occt_faces.py`), the right units, surface kinds, boxes, assembly and colours.

use cadto3d_tests::{fixtures_dir, totals};
use nurbs::Surface;
use std::path::Path;

fn read(dir: &Path, name: &str) -> Result<step_parser::StepModel, Box<dyn std::error::Error>> {
    let bytes = std::fs::read(dir.join(name))?;
    Ok(step_parser::read(&bytes)?)
}

fn has_surface(m: &nurbs::Model, f: impl Fn(&Surface) -> bool) -> bool {
    m.topology.faces.iter().filter_map(|fc| fc.surface).any(|s| f(&m.geometry.surfaces[s.index()]))
}

/// Model box over all instances, enumerated (cross-checks `Model::model_bbox`).
fn model_box(m: &nurbs::Model) -> nurbs::BBox {
    let mut b = nurbs::BBox::EMPTY;
    for i in m.instances() {
        b.union(&m.part_stats(i.part).bbox.transformed(&i.transform));
    }
    assert_eq!(b, m.model_bbox());
    b
}

fn close(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
}

#[test]
fn fixtures_match_opencascade_counts() -> Result<(), Box<dyn std::error::Error>> {
    let Some(dir) = fixtures_dir() else {
        eprintln!("skipped: CADTO3D_FIXTURES is not set (scripts/test sets it)");
        return Ok(());
    };
    let table = std::fs::read_to_string(dir.join("occt_faces.tsv"))?;
    let mut n = 0;
    for line in table.lines().filter(|l| !l.starts_with('#') && !l.starts_with("file\t")) {
        let c: Vec<&str> = line.split('\t').collect();
        assert_eq!(c[1], "ok", "OpenCascade failed on fixture {}", c[0]);
        let r = read(&dir, c[0])?;
        let (faces, shells, solids) = totals(&r.model);
        assert_eq!((faces, shells, solids), (c[2].parse()?, c[3].parse()?, c[4].parse()?), "{}", c[0]);
        assert!(r.report.warnings.is_empty(), "{}: {:?}", c[0], r.report.warnings);
        n += 1;
    }
    assert!(n >= 10, "expected 10 fixtures, found {n}");
    Ok(())
}

#[test]
fn fixture_geometry_kinds_units_and_boxes() -> Result<(), Box<dyn std::error::Error>> {
    let Some(dir) = fixtures_dir() else {
        eprintln!("skipped: CADTO3D_FIXTURES is not set");
        return Ok(());
    };
    let cyl = read(&dir, "cylinder.step")?.model;
    assert!(has_surface(&cyl, |s| matches!(s, Surface::Cylinder { radius, .. } if (radius - 10.0).abs() < 1e-9)));
    let b = model_box(&cyl);
    assert!(
        close(b.min.to_array(), [-10.0, -10.0, 0.0], 1e-6) && close(b.max.to_array(), [10.0, 10.0, 30.0], 1e-6),
        "{b:?}"
    );

    let cone = read(&dir, "cone.step")?.model;
    assert!(has_surface(
        &cone,
        |s| matches!(s, Surface::Cone { semi_angle, .. } if semi_angle.abs() > 0.01 && semi_angle.abs() < 1.5)
    ));
    let sphere = read(&dir, "sphere.step")?.model;
    assert!(has_surface(&sphere, |s| matches!(s, Surface::Sphere { radius, .. } if (radius - 10.0).abs() < 1e-9)));
    let b = model_box(&sphere);
    assert!(close(b.min.to_array(), [-10.0; 3], 1e-6) && close(b.max.to_array(), [10.0; 3], 1e-6), "{b:?}");
    let torus = read(&dir, "torus.step")?.model;
    assert!(has_surface(&torus, |s| matches!(s, Surface::Torus { major_radius, minor_radius, .. }
        if (major_radius - 20.0).abs() < 1e-9 && (minor_radius - 5.0).abs() < 1e-9)));
    let loft = read(&dir, "loft_bspline.step")?.model;
    assert!(has_surface(&loft, |s| matches!(s, Surface::BSpline(b) if b.validate().is_ok())));

    let inch = read(&dir, "inches.step")?.model;
    assert_eq!(inch.units.length.name, "inch");
    assert!((inch.units.length.si_factor - 0.0254).abs() < 1e-12);
    let b = model_box(&inch);
    assert!(
        close(b.min.to_array(), [-1.0, -0.5, -0.25], 1e-6) && close(b.max.to_array(), [1.0, 0.5, 0.25], 1e-6),
        "{b:?}"
    );

    let holes = read(&dir, "cylinder_cross_holes.step")?.model;
    assert!(holes.topology.faces.iter().any(|f| f.bounds.len() > 1), "the cylinder wall has hole loops");
    Ok(())
}

#[test]
fn fixture_assembly_reuses_a_part_with_colours() -> Result<(), Box<dyn std::error::Error>> {
    let Some(dir) = fixtures_dir() else {
        eprintln!("skipped: CADTO3D_FIXTURES is not set");
        return Ok(());
    };
    let m = read(&dir, "assembly_colours.step")?.model;
    let inst = m.instances();
    // root + plate + the pin twice
    let leaf: Vec<_> = inst.iter().filter(|i| !m.parts[i.part.index()].items.is_empty()).collect();
    assert_eq!(leaf.len(), 3);
    let pin = leaf.iter().filter(|i| m.part_stats(i.part).faces == 4).collect::<Vec<_>>();
    assert_eq!(pin.len(), 2, "the pin is used twice");
    assert_eq!(pin[0].part, pin[1].part, "one part, two placements");
    assert_ne!(pin[0].transform, pin[1].transform);
    assert_eq!(m.colours.len(), 2);
    let solid_colours: Vec<_> = m.topology.solids.iter().map(|s| s.colour).collect();
    assert!(solid_colours.iter().all(Option::is_some), "{solid_colours:?}");
    Ok(())
}
