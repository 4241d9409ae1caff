//! A surface whose parametrisation is uneven is refined for its shape, not for its speed. A
//! parabolic trough, 10 long and curved across, whose v runs along the straight direction as a
//! cubic with its control points bunched at one end (the middle of v lies at x = 1.475), needs
//! about the triangles of the same trough parametrised evenly. The surface at a side's (u,v)
//! midpoint lies along the straight rulings away from the side's 3D midpoint, and beside the
//! flat triangle: measured at the same parameters, the bunched face failed (over 60 000 points).
//! The mesher confirms such samples by the triangle's own point's foot on the surface. The
//! deviation is checked here independently, against the exact parabola, on a dense grid of
//! points of every triangle.

use cadto3d_tests::{mesh_area, one_part_step};
use mesher::{mesh_model, Chord, MeshOptions};

/// The trough as one face of an open shell, with the four control columns at `xs` (the first 0,
/// the last 10).
fn file(xs: [f64; 4]) -> Vec<u8> {
    let mut data = String::new();
    // Control points #(10 + 4 i + j): row i across (y, z), column j along x.
    let rows = [(0.0, 0.0), (5.0, 4.0), (10.0, 0.0)];
    for (i, (y, z)) in rows.iter().enumerate() {
        for (j, x) in xs.iter().enumerate() {
            data += &format!("#{}=CARTESIAN_POINT('',({x:?},{y:?},{z:?}));\n", 10 + 4 * i + j);
        }
    }
    data += "#30=B_SPLINE_SURFACE_WITH_KNOTS('',2,3,((#10,#11,#12,#13),(#14,#15,#16,#17),(#18,#19,#20,#21)),\
.UNSPECIFIED.,.F.,.F.,.F.,(3,3),(4,4),(0.,1.),(0.,1.),.UNSPECIFIED.);
#31=VERTEX_POINT('',#10);
#32=VERTEX_POINT('',#13);
#33=VERTEX_POINT('',#21);
#34=VERTEX_POINT('',#18);
#40=DIRECTION('',(1.,0.,0.));
#41=VECTOR('',#40,1.);
#42=LINE('',#10,#41);
#43=LINE('',#18,#41);
#44=B_SPLINE_CURVE_WITH_KNOTS('',2,(#13,#17,#21),.UNSPECIFIED.,.F.,.F.,(3,3),(0.,1.),.UNSPECIFIED.);
#45=B_SPLINE_CURVE_WITH_KNOTS('',2,(#10,#14,#18),.UNSPECIFIED.,.F.,.F.,(3,3),(0.,1.),.UNSPECIFIED.);
#50=EDGE_CURVE('',#31,#32,#42,.T.);
#51=EDGE_CURVE('',#32,#33,#44,.T.);
#52=EDGE_CURVE('',#34,#33,#43,.T.);
#53=EDGE_CURVE('',#31,#34,#45,.T.);
#60=ORIENTED_EDGE('',*,*,#50,.T.);
#61=ORIENTED_EDGE('',*,*,#51,.T.);
#62=ORIENTED_EDGE('',*,*,#52,.F.);
#63=ORIENTED_EDGE('',*,*,#53,.F.);
#64=EDGE_LOOP('',(#60,#61,#62,#63));
#65=FACE_OUTER_BOUND('',#64,.T.);
#66=ADVANCED_FACE('trough',(#65),#30,.F.);
#67=OPEN_SHELL('',(#66));
#68=SHELL_BASED_SURFACE_MODEL('',(#67));
";
    one_part_step(&data, "#68")
}

/// Triangles of the trough's mesh at `chord`, with its area and achieved error checked.
fn triangles(xs: [f64; 4], chord: f64) -> Result<usize, Box<dyn std::error::Error>> {
    let read = step_parser::read(&file(xs))?;
    let opts = MeshOptions { chord: Chord::Absolute(chord), ..MeshOptions::default() };
    let mesh = mesh_model(&read.model, &opts)?;
    let part = &mesh.parts[0];
    assert_eq!(part.failures().count(), 0, "{:?}", part.failures().collect::<Vec<_>>());
    let sm = &part.items[0].mesh;
    // The trough's exact area: 10 × the parabola's length, (10t, 8t(1 − t)) for t in [0, 1].
    let n = 100_000;
    let arc: f64 = (0..n).map(|k| (100.0 + (8.0 - 16.0 * (k as f64 + 0.5) / n as f64).powi(2)).sqrt() / n as f64).sum();
    let (area, exact) = (mesh_area(&sm.positions, &sm.triangles), 10.0 * arc);
    assert!(area <= exact && area >= exact * (1.0 - 1e-3), "area {area}, exact {exact}");
    assert!(sm.max_error <= chord, "max error {} over the chord {chord}", sm.max_error);
    let worst = max_deviation(&sm.positions, &sm.triangles);
    assert!(worst <= chord, "a triangle stands {worst} off the trough, over the chord {chord}");
    Ok(sm.triangles.len())
}

/// Distance from (y, z) to the trough's parabola (10t, 8t(1 − t)), t in [0, 1]: the nearest of
/// 200 samples, polished by Newton on the squared distance.
fn to_parabola(y: f64, z: f64) -> f64 {
    let d2 = |t: f64| (10.0 * t - y).powi(2) + (8.0 * t * (1.0 - t) - z).powi(2);
    let mut t = (0..=200).map(|k| k as f64 / 200.0).min_by(|a, b| d2(*a).total_cmp(&d2(*b))).unwrap_or(0.5);
    for _ in 0..20 {
        // f(t) = ½ d²'(t) and its derivative, with P(t) = (10t, 8t − 8t²).
        let (p, dp, ddp) = ((10.0 * t, 8.0 * t * (1.0 - t)), (10.0, 8.0 - 16.0 * t), (0.0, -16.0));
        let f = (p.0 - y) * dp.0 + (p.1 - z) * dp.1;
        let df = dp.0 * dp.0 + dp.1 * dp.1 + (p.0 - y) * ddp.0 + (p.1 - z) * ddp.1;
        if df <= 0.0 {
            break;
        }
        t = (t - f / df).clamp(0.0, 1.0);
    }
    d2(t).sqrt()
}

/// The largest distance from the trough of the points of a 10 × 10 barycentric grid on every
/// triangle.
fn max_deviation(positions: &[nurbs::Vec3], triangles: &[[u32; 3]]) -> f64 {
    let n = 10;
    let mut worst = 0.0f64;
    for t in triangles {
        let [a, b, c] = t.map(|i| positions[i as usize]);
        for i in 0..=n {
            for j in 0..=n - i {
                let (wb, wc) = (i as f64 / n as f64, j as f64 / n as f64);
                let p = a * (1.0 - wb - wc) + b * wb + c * wc;
                worst = worst.max(to_parabola(p.y, p.z));
            }
        }
    }
    worst
}

#[test]
fn bunched_parameters_along_a_straight_direction_cost_no_triangles() -> Result<(), Box<dyn std::error::Error>> {
    let chord = 0.01;
    let even = triangles([0.0, 10.0 / 3.0, 20.0 / 3.0, 10.0], chord)?;
    let bunched = triangles([0.0, 0.2, 0.4, 10.0], chord)?;
    eprintln!("even {even} triangles, bunched {bunched}");
    assert!(bunched <= even + even / 4, "bunched {bunched} triangles, even {even}");
    Ok(())
}
