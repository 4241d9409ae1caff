//! Every generated mesh through the hard gates, plus quality figures that can fail.

mod common;

use std::f64::consts::PI;

use common::*;
use uv::{Candidate, UvError, UvOptions};

fn opts() -> UvOptions {
    UvOptions::default()
}

#[test]
fn planar_disk_irregular() -> Result<(), UvError> {
    let m = planar_disk(24, 7);
    let (atlas, r) = check_gates("planar disk", &m, &opts())?;
    println!("{}", describe("planar disk", &atlas, &r));
    assert_eq!(atlas.flattened_charts(), 1);
    assert_eq!(atlas.charts[0].candidate, Candidate::Disk);
    assert!(r.qc_mean <= 1.0 + 1e-6, "qc {}", r.qc_mean);
    assert!(r.area_distortion <= 1.0 + 1e-6, "area {}", r.area_distortion);
    Ok(())
}

#[test]
fn hemisphere() -> Result<(), UvError> {
    let m = sphere_band(48, 16, 0.0, PI / 2.0);
    let (atlas, r) = check_gates("hemisphere", &m, &opts())?;
    println!("{}", describe("hemisphere", &atlas, &r));
    assert!(r.qc_mean <= 1.05, "qc {}", r.qc_mean);
    assert!(atlas.charts.iter().all(|c| c.area_distortion <= 1.2));
    Ok(())
}

#[test]
fn cylinder_tube() -> Result<(), UvError> {
    let mut m = cylinder(48, 12, 1.0, 3.0, Some(&mut Rng::new(3)));
    m.native_uv = None;
    let (atlas, r) = check_gates("cylinder", &m, &opts())?;
    println!("{}", describe("cylinder", &atlas, &r));
    assert_eq!(atlas.flattened_charts(), 1);
    assert!(matches!(atlas.charts[0].candidate, Candidate::Cut | Candidate::Rectangle));
    assert!(r.qc_mean <= 1.05, "qc {}", r.qc_mean);
    let fill = chart_obb_fill(&atlas, 0);
    assert!(fill >= 0.95, "obb fill {fill}");
    Ok(())
}

#[test]
fn cylinder_anisotropic() -> Result<(), UvError> {
    // Long thin triangles spanning the whole length, as a CAD mesher makes them.
    let mut m = cylinder(64, 1, 0.5, 10.0, None);
    m.native_uv = None;
    let (atlas, r) = check_gates("cylinder anisotropic", &m, &opts())?;
    println!("{}", describe("cylinder anisotropic", &atlas, &r));
    assert_eq!(atlas.flattened_charts(), 1);
    assert!(r.qc_mean <= 1.05, "qc {}", r.qc_mean);
    let fill = chart_obb_fill(&atlas, 0);
    assert!(fill >= 0.95, "obb fill {fill}");
    Ok(())
}

#[test]
fn cylinder_irregular() -> Result<(), UvError> {
    // Vertices jittered around the axis: no straight edge path from end to end.
    let mut m = cylinder(48, 16, 1.0, 3.0, Some(&mut Rng::new(5)));
    m.native_uv = None;
    let mut rng = Rng::new(99);
    for p in &mut m.positions {
        let (a, z) = (p[1].atan2(p[0]) + 0.35 * (2.0 * PI / 48.0) * (rng.next() - 0.5), p[2]);
        let z = if z > 0.0 && z < 3.0 { z + 0.3 * (3.0 / 16.0) * (rng.next() - 0.5) } else { z };
        *p = [a.cos(), a.sin(), z];
    }
    let (atlas, r) = check_gates("cylinder irregular", &m, &opts())?;
    println!("{}", describe("cylinder irregular", &atlas, &r));
    assert_eq!(atlas.flattened_charts(), 1);
    assert!(r.qc_mean <= 1.05, "qc {}", r.qc_mean);
    let fill = chart_obb_fill(&atlas, 0);
    assert!(fill >= 0.95, "obb fill {fill}");
    Ok(())
}

#[test]
fn needle_strip_keeps_its_angles() -> Result<(), UvError> {
    // A long, gently doubly curved strip of needles (cells 27 times longer than wide), as the
    // mesher makes along a blade's rulings (`occt_bug29715`). Flattened on the intrinsic
    // Delaunay triangulation alone its QC was 1.039; the input's triangulation gives 1.026, and
    // with the least-squares conformal map among the candidates 1.025.
    let mut m = param_grid(6, 8, false, false, Some(&mut Rng::new(11)), &|u, v| {
        // Every other row shifted by 0.7 of a cell: half the triangles are obtuse needles.
        let row = (v * 8.0).round() as usize;
        let x = 20.0 * (u + if row % 2 == 1 && u > 0.0 && u < 1.0 { 0.7 / 6.0 } else { 0.0 });
        let y = v - 0.5;
        [x, y, 2.0 * (PI * u).sin() * y * y + 0.05 * x * y]
    });
    m.native_uv = None;
    let (atlas, r) = check_gates("needle strip", &m, &opts())?;
    println!("{}", describe("needle strip", &atlas, &r));
    assert!(r.qc_mean <= 1.03, "qc {}", r.qc_mean);
    Ok(())
}

#[test]
fn cylinder_native_uv() -> Result<(), UvError> {
    // Native (angle, height) in [0,1]², not metric-scaled: the per-axis fit must fix it.
    let m = cylinder(40, 10, 1.0, 2.0, None);
    let m = remove_triangles(&m, &|_| false);
    // The welded seam makes the chart an annulus; the native (u,v) is a rectangle.
    let (atlas, r) = check_gates("cylinder native", &m, &opts())?;
    println!("{}", describe("cylinder native", &atlas, &r));
    assert!(r.qc_mean <= 1.01, "qc {}", r.qc_mean);
    let fill = chart_obb_fill(&atlas, 0);
    assert!(fill >= 0.95, "obb fill {fill}");
    Ok(())
}

#[test]
fn cylinder_with_cross_holes() -> Result<(), UvError> {
    let mut m = cylinder(64, 24, 1.0, 4.0, Some(&mut Rng::new(11)));
    m.native_uv = None;
    // A cross hole along x through the middle: two holes in the tube.
    let m = remove_triangles(&m, &|c| (c[1] * c[1] + (c[2] - 2.0) * (c[2] - 2.0)).sqrt() < 0.45);
    let (atlas, r) = check_gates("cylinder cross holes", &m, &opts())?;
    println!("{}", describe("cylinder cross holes", &atlas, &r));
    assert!(r.qc_mean <= 1.05, "qc {}", r.qc_mean);
    Ok(())
}

#[test]
fn cone_frustum_flattens() -> Result<(), UvError> {
    let mut m = cone_frustum(48, 10);
    m.native_uv = None;
    let (atlas, r) = check_gates("cone frustum", &m, &opts())?;
    println!("{}", describe("cone frustum", &atlas, &r));
    assert_eq!(atlas.flattened_charts(), 1);
    assert!(r.qc_mean <= 1.05, "qc {}", r.qc_mean);
    Ok(())
}

/// A cone up to its apex is a disk whose apex concentrates all the curvature: cut from the
/// apex to the base circle, it develops onto a circular sector (QC ≈ 1), which neither the
/// uncut disk nor the native (angle, height) achieves.
#[test]
fn cone_with_apex_develops() -> Result<(), UvError> {
    let m = cone_with_apex(64, 16, 10.0, 20.0);
    let (atlas, r) = check_gates("cone with apex", &m, &opts())?;
    println!("{}", describe("cone with apex", &atlas, &r));
    let main = atlas
        .charts
        .iter()
        .max_by(|a, b| a.area_3d.total_cmp(&b.area_3d))
        .ok_or(UvError::Internal("no chart".into()))?;
    assert_eq!(main.candidate, Candidate::ConeCut);
    assert!(r.qc_mean <= 1.01, "qc {}", r.qc_mean);
    assert!(r.area_distortion <= 1.01, "area {}", r.area_distortion);
    Ok(())
}

#[test]
fn closed_sphere() -> Result<(), UvError> {
    let m = sphere_band(48, 24, 0.0, PI);
    let (atlas, r) = check_gates("sphere", &m, &opts())?;
    println!("{}", describe("sphere", &atlas, &r));
    // One chart: cut open, with cones placed for area distortion (its six sides are tried and
    // come out worse in QC or in area distortion at this resolution).
    assert_eq!(atlas.flattened_charts(), 1);
    assert_eq!(atlas.charts[0].candidate, Candidate::Cones);
    assert!(r.area_distortion <= 1.2, "area {}", r.area_distortion);
    assert!(r.qc_mean <= 1.05, "qc {}", r.qc_mean);
    Ok(())
}

#[test]
fn closed_torus() -> Result<(), UvError> {
    let m = torus(48, 16);
    let (atlas, r) = check_gates("torus", &m, &opts())?;
    println!("{}", describe("torus", &atlas, &r));
    assert!(r.qc_mean <= 1.1, "qc {}", r.qc_mean);
    // Its cone-cut pieces fill their boxes sparsely: halved, 0.515 of the square (0.456 whole).
    assert!(r.utilisation >= 0.5, "utilisation {}", r.utilisation);
    Ok(())
}

#[test]
fn plane_with_holes() -> Result<(), UvError> {
    let m = planar_disk(30, 5);
    let m = remove_triangles(&m, &|c| {
        ((c[0] - 0.35).powi(2) + c[1].powi(2)).sqrt() < 0.2
            || ((c[0] + 0.35).powi(2) + (c[1] - 0.2).powi(2)).sqrt() < 0.15
    });
    let (atlas, r) = check_gates("plane with holes", &m, &opts())?;
    println!("{}", describe("plane with holes", &atlas, &r));
    assert_eq!(atlas.flattened_charts(), 1);
    assert!(r.qc_mean <= 1.0 + 1e-6, "qc {}", r.qc_mean);
    Ok(())
}

#[test]
fn planar_annulus() -> Result<(), UvError> {
    let mut m = annulus(48, 6);
    m.native_uv = None;
    let (atlas, r) = check_gates("annulus", &m, &opts())?;
    println!("{}", describe("annulus", &atlas, &r));
    assert_eq!(atlas.flattened_charts(), 1);
    assert!(r.qc_mean <= 1.0 + 1e-6, "qc {}", r.qc_mean);
    Ok(())
}

/// Two equal discs, one chart each: whole, two discs at best sit on the square's diagonal
/// (0.54 of it without gutters; these pack to 0.503 at 4 texels), and their halves side by
/// side pack to 0.615.
#[test]
fn two_discs_pack_in_halves() -> Result<(), UvError> {
    let (a, b) = (planar_disk(24, 3), planar_disk(24, 4));
    let n = a.positions.len() as u32;
    let m = Mesh {
        positions: a.positions.iter().copied().chain(b.positions.iter().map(|p| [p[0] + 3.0, p[1], 0.0])).collect(),
        triangles: a.triangles.iter().copied().chain(b.triangles.iter().map(|t| t.map(|v| v + n))).collect(),
        groups: Some(a.triangles.iter().map(|_| 0).chain(b.triangles.iter().map(|_| 1)).collect()),
        native_uv: None,
    };
    let (atlas, r) = check_gates("two discs", &m, &opts())?;
    println!("{}", describe("two discs", &atlas, &r));
    assert_eq!(atlas.flattened_charts(), 2);
    assert_eq!(atlas.charts.len(), 4);
    assert!(r.utilisation >= 0.6, "utilisation {}", r.utilisation);
    Ok(())
}

#[test]
fn fillet_chain_groups() -> Result<(), UvError> {
    let m = fillet_chain(6, 8, 10);
    let (atlas, r) = check_gates("fillet chain", &m, &opts())?;
    println!("{}", describe("fillet chain", &atlas, &r));
    assert_eq!(atlas.flattened_charts(), 5);
    assert!(r.qc_mean <= 1.01, "qc {}", r.qc_mean);
    for c in 0..5 {
        let fill = chart_obb_fill(&atlas, c);
        assert!(fill >= 0.95, "chart {c} obb fill {fill}");
    }
    Ok(())
}

#[test]
fn box_with_groups() -> Result<(), UvError> {
    let m = boxed(6, [1.0, 2.0, 0.5]);
    let (atlas, r) = check_gates("box groups", &m, &opts())?;
    println!("{}", describe("box groups", &atlas, &r));
    assert_eq!(atlas.flattened_charts(), 6);
    assert!(r.utilisation >= 0.6, "utilisation {}", r.utilisation);
    Ok(())
}

#[test]
fn box_without_groups_splits_at_creases() -> Result<(), UvError> {
    let mut m = boxed(5, [1.0, 1.0, 1.0]);
    m.groups = None;
    let (atlas, r) = check_gates("box creases", &m, &opts())?;
    println!("{}", describe("box creases", &atlas, &r));
    assert_eq!(atlas.flattened_charts(), 6);
    Ok(())
}

#[test]
fn smooth_part_without_groups() -> Result<(), UvError> {
    let m = smooth_blob(64, 32);
    let (atlas, r) = check_gates("smooth blob", &m, &opts())?;
    println!("{}", describe("smooth blob", &atlas, &r));
    assert!(r.qc_mean <= 1.1, "qc {}", r.qc_mean);
    Ok(())
}

#[test]
fn degenerate_and_non_manifold_input() -> Result<(), UvError> {
    // A square, a repeated-vertex triangle, a zero-area sliver, a non-manifold fin and a
    // duplicate of vertex 1.
    let m = Mesh {
        positions: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.5, 0.0, 0.0],
            [0.5, 0.5, 1.0],
            [0.5, -0.5, 1.0],
            [1.0, 0.0, 0.0],
        ],
        triangles: vec![[0, 1, 2], [0, 2, 3], [0, 0, 1], [0, 4, 1], [0, 1, 5], [1, 0, 6], [7, 2, 5]],
        groups: None,
        native_uv: None,
    };
    check_gates("degenerate", &m, &opts())?;
    Ok(())
}

#[test]
fn invalid_input_is_an_error() {
    let p = [[0.0, 0.0, f64::NAN]];
    let t = [[0, 0, 0]];
    assert!(matches!(uv::unwrap(&uv::UvInput::new(&p, &t), &opts()), Err(UvError::NonFinitePosition { .. })));
    // Finite, but its triangle's area from its side lengths would overflow.
    let p = [[0.0; 3], [1e100, 0.0, 0.0], [0.0, 1e100, 0.0]];
    let t = [[0, 1, 2]];
    assert!(matches!(uv::unwrap(&uv::UvInput::new(&p, &t), &opts()), Err(UvError::PositionTooLarge { vertex: 1 })));
    let p = [[0.0; 3]];
    let t = [[0, 1, 0]];
    assert!(matches!(uv::unwrap(&uv::UvInput::new(&p, &t), &opts()), Err(UvError::VertexOutOfRange { .. })));
    let bad = UvOptions { padding: -1.0, ..opts() };
    assert!(matches!(uv::unwrap(&uv::UvInput::new(&[], &[]), &bad), Err(UvError::InvalidOption { .. })));
}

#[test]
fn empty_mesh_gives_empty_atlas() -> Result<(), UvError> {
    let atlas = uv::unwrap(&uv::UvInput::new(&[], &[]), &opts())?;
    assert!(atlas.charts.is_empty() && atlas.corner_uvs.is_empty());
    Ok(())
}

#[test]
fn cad_like_assembly_packs_tightly() -> Result<(), UvError> {
    let m = cad_like(3);
    let (atlas, r) = check_gates("cad-like", &m, &opts())?;
    println!("{}", describe("cad-like", &atlas, &r));
    // The coarse spheres (576 triangles) come out in six sides each, better than one chart cut
    // open with cones (QC 1.0266 → 1.0213, utilisation at 2 texels 0.705 → 0.841).
    assert!(r.qc_mean <= 1.03, "qc {}", r.qc_mean);
    assert_eq!(atlas.flattened_charts(), 54);
    // With 2 texels of padding, as the utilisation target is stated.
    let two = UvOptions { padding: 2.0, ..opts() };
    let atlas2 = uv::unwrap(&m.input(), &two)?;
    let util = uv::metrics::utilisation(&atlas2.corner_uvs);
    println!("cad-like utilisation at 2 texels padding: {util:.3}");
    assert!(util >= 0.8, "utilisation {util}");
    assert_eq!(uv::metrics::overlap_texels(&atlas2.corner_uvs, 1024), 0);
    Ok(())
}

#[test]
fn same_bits_whatever_the_thread_count() -> Result<(), UvError> {
    let m = cad_like(2);
    let run = |threads: usize| -> Result<Vec<u64>, UvError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| UvError::Internal(e.to_string()))?;
        let atlas = pool.install(|| uv::unwrap(&m.input(), &opts()))?;
        Ok(atlas.corner_uvs.iter().flatten().flatten().map(|x| x.to_bits()).collect())
    };
    assert_eq!(run(1)?, run(3)?);
    Ok(())
}
