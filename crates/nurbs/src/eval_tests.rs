//! Cross-checks of evaluation and inversion on every surface and curve kind: derivatives against
//! central differences, normals against `S_u × S_v`, and inversion round trips.

use crate::*;

/// Seeded xorshift, so failures reproduce.
struct Rng(u64);
impl Rng {
    fn f(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.f()
    }
}

fn frame() -> Frame {
    Frame::from_axis_ref(Vec3::new(1.0, -2.0, 0.5), Some(Vec3::new(0.2, 0.3, 1.0)), Some(Vec3::new(1.0, 0.1, 0.0)))
        .expect("frame")
}

/// A surface of the zoo: id, name, u range, v range.
type Specimen = (SurfaceId, &'static str, (f64, f64), (f64, f64));

/// A geometry holding one of each surface kind.
fn zoo() -> (Geometry, Vec<Specimen>) {
    let mut g = Geometry::default();
    let f = frame();
    let mut out = Vec::new();
    let mut add = |g: &mut Geometry, s: Surface, name, u, v| {
        g.surfaces.push(s);
        g.surface_entities.push(EntityId(0));
        out.push((SurfaceId::from_index(g.surfaces.len() - 1), name, u, v));
    };
    let tau = std::f64::consts::TAU;
    add(&mut g, Surface::Plane { frame: f }, "plane", (-5.0, 5.0), (-5.0, 5.0));
    add(&mut g, Surface::Cylinder { frame: f, radius: 2.5 }, "cylinder", (0.0, tau), (-3.0, 3.0));
    add(&mut g, Surface::Cone { frame: f, radius: 2.0, semi_angle: 0.4 }, "cone", (0.0, tau), (-1.0, 3.0));
    add(&mut g, Surface::Sphere { frame: f, radius: 3.0 }, "sphere", (0.0, tau), (-1.4, 1.4));
    add(
        &mut g,
        Surface::Torus { frame: f, major_radius: 4.0, minor_radius: 1.5, select_outer: None },
        "torus",
        (0.0, tau),
        (-3.0, 3.0),
    );
    // A B-spline curve profile (quarter arc-ish), revolved and extruded.
    g.curves.push(Curve::BSpline(BSplineCurve {
        degree: 3,
        control_points: vec![
            Vec3::new(3.0, 0.0, 0.0),
            Vec3::new(3.5, 0.0, 1.0),
            Vec3::new(2.0, 0.0, 2.0),
            Vec3::new(2.5, 0.0, 3.5),
            Vec3::new(1.0, 0.0, 4.0),
        ],
        weights: Some(vec![1.0, 0.8, 1.2, 1.0, 1.0]),
        knots: vec![0.0, 0.0, 0.0, 0.0, 0.5, 1.0, 1.0, 1.0, 1.0],
        closed: Some(false),
    }));
    g.curve_entities.push(EntityId(0));
    let prof = CurveId(0);
    add(
        &mut g,
        Surface::Revolution { profile: prof, axis_origin: Vec3::ZERO, axis_dir: Vec3::Z },
        "revolution",
        (0.0, tau),
        (0.0, 1.0),
    );
    add(
        &mut g,
        Surface::Extrusion { profile: prof, dir: Vec3::new(0.3, 2.0, 0.1) },
        "extrusion",
        (0.0, 1.0),
        (-1.0, 1.0),
    );
    add(&mut g, Surface::Offset { basis: SurfaceId(3), distance: 0.5 }, "offset", (0.0, tau), (-1.3, 1.3));
    let mut cps = Vec::new();
    let mut ws = Vec::new();
    for i in 0..6 {
        for j in 0..5 {
            cps.push(Vec3::new(i as f64, j as f64 * 1.3, ((i * 7 + j * 3) % 5) as f64 * 0.4));
            ws.push(1.0 + 0.15 * ((i + 2 * j) % 3) as f64);
        }
    }
    add(
        &mut g,
        Surface::BSpline(BSplineSurface {
            degree_u: 3,
            degree_v: 2,
            num_u: 6,
            num_v: 5,
            control_points: cps,
            weights: Some(ws),
            knots_u: vec![0.0, 0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 3.0, 3.0, 3.0],
            knots_v: vec![0.0, 0.0, 0.0, 0.4, 0.7, 1.0, 1.0, 1.0],
            u_closed: None,
            v_closed: None,
        }),
        "bspline",
        (0.0, 3.0),
        (0.0, 1.0),
    );
    add(
        &mut g,
        Surface::RectangularTrimmed {
            basis: SurfaceId(1),
            u1: 0.5,
            u2: 2.0,
            v1: -1.0,
            v2: 1.0,
            usense: true,
            vsense: true,
        },
        "trimmed",
        (0.5, 2.0),
        (-1.0, 1.0),
    );
    (g, out)
}

#[test]
fn derivatives_match_central_differences_and_normals_the_cross_product() -> Result<(), EvalError> {
    let (g, zoo) = zoo();
    let mut rng = Rng(0x1234_5678_9abc_def1);
    for (s, name, ur, vr) in zoo {
        for _ in 0..25 {
            let (u, v) = (rng.range(ur.0 + 0.01, ur.1 - 0.01), rng.range(vr.0 + 0.01, vr.1 - 0.01));
            let p = g.surface_point(s, u, v)?;
            let h = 1e-6;
            let pu = g.surface_point(s, u + h, v)?;
            let mu = g.surface_point(s, u - h, v)?;
            let pv = g.surface_point(s, u, v + h)?;
            let mv = g.surface_point(s, u, v - h)?;
            let checks = [
                ("du", p.du, (pu.point - mu.point) / (2.0 * h)),
                ("dv", p.dv, (pv.point - mv.point) / (2.0 * h)),
                ("duu", p.duu, (pu.du - mu.du) / (2.0 * h)),
                ("duv", p.duv, (pv.du - mv.du) / (2.0 * h)),
                ("dvv", p.dvv, (pv.dv - mv.dv) / (2.0 * h)),
            ];
            for (what, a, fd) in checks {
                let tol = if name == "offset" && what.len() == 3 { 1e-3 } else { 2e-5 };
                assert!((a - fd).length() <= tol * a.length().max(1.0), "{name} {what} at ({u},{v}): {a:?} vs {fd:?}");
            }
            let n = p.du.cross(p.dv).try_normalize().expect("regular point");
            assert!((n - p.normal).length() < 1e-9, "{name} normal at ({u},{v}): {:?} vs {n:?}", p.normal);
        }
    }
    Ok(())
}

#[test]
fn normals_are_defined_at_poles_and_apexes() -> Result<(), EvalError> {
    let (g, _) = zoo();
    let half = std::f64::consts::FRAC_PI_2;
    let sphere = SurfaceId(3);
    let top = g.surface_point(sphere, 0.7, half)?;
    assert!((top.normal - frame().z).length() < 1e-12, "{:?}", top.normal);
    let bottom = g.surface_point(sphere, 2.0, -half)?;
    assert!((bottom.normal + frame().z).length() < 1e-12);
    let cone = SurfaceId(2);
    let apex_v = g.surface_domain(cone)?.collapsed_v[0];
    let n = g.surface_point(cone, 1.0, apex_v)?.normal;
    assert!((n.length() - 1.0).abs() < 1e-12);
    // The revolved profile ends off the axis; the B-spline and all others are regular.
    assert!(g.surface_domain(SurfaceId(5))?.collapsed_v.is_empty());
    assert_eq!(g.surface_domain(sphere)?.collapsed_v, vec![-half, half]);
    Ok(())
}

#[test]
fn inversion_round_trips_on_and_off_every_surface() -> Result<(), EvalError> {
    let (g, zoo) = zoo();
    let opts = InversionOptions::default().with_tolerance(1e-13);
    let mut rng = Rng(0x0dd_ba11_cafe_f00d);
    let mut iters = Vec::new();
    for (s, name, ur, vr) in zoo {
        for k in 0..40 {
            let (u, v) = (rng.range(ur.0 + 0.05, ur.1 - 0.05), rng.range(vr.0 + 0.05, vr.1 - 0.05));
            let sp = g.surface_point(s, u, v)?;
            // On the surface, then slightly off it along the normal (stays the closest point for
            // offsets well inside the curvature radius).
            let off = if k % 2 == 0 { 0.0 } else { rng.range(-0.05, 0.05) };
            let q = sp.point + sp.normal * off;
            let hint = (k % 4 == 1).then_some((u + 0.01, v - 0.01));
            let inv = g.invert_surface(s, q, hint, &opts)?;
            iters.push(inv.iterations);
            assert!(
                (inv.distance - off.abs()).abs() < 1e-9,
                "{name}: distance {} for offset {off} at ({u},{v}) -> ({},{})",
                inv.distance,
                inv.u,
                inv.v
            );
            let back = g.surface_point(s, inv.u, inv.v)?.point;
            assert!((back - sp.point).length() < 1e-8, "{name}: landed at ({},{}) instead of ({u},{v})", inv.u, inv.v);
        }
    }
    Ok(())
}

#[test]
fn a_foot_from_a_nearby_hint_is_the_closest_point_and_never_nearer() -> Result<(), EvalError> {
    let (g, zoo) = zoo();
    let opts = InversionOptions::default().with_tolerance(1e-13);
    let mut rng = Rng(0xf007_5eed);
    for (s, name, ur, vr) in zoo {
        for _ in 0..20 {
            let (u, v) = (rng.range(ur.0 + 0.1, ur.1 - 0.1), rng.range(vr.0 + 0.1, vr.1 - 0.1));
            let sp = g.surface_point(s, u, v)?;
            let off = rng.range(-0.05, 0.05);
            let q = sp.point + sp.normal * off;
            let foot = g.surface_foot_near(s, q, (u + 0.02, v - 0.02), &opts)?;
            let global = g.invert_surface(s, q, None, &opts)?;
            // A local foot bounds the distance from above; from a hint this close it is the foot.
            let Some(foot) = foot else { panic!("{name}: Newton from ({}, {}) did not converge", u + 0.02, v - 0.02) };
            assert!(
                foot.distance >= global.distance - 1e-12,
                "{name}: foot {} under {}",
                foot.distance,
                global.distance
            );
            assert!((foot.distance - off.abs()).abs() < 1e-9, "{name}: foot {} for offset {off}", foot.distance);
        }
    }
    Ok(())
}

#[test]
fn an_inversion_says_whether_it_searched_the_grid() -> Result<(), EvalError> {
    let (g, zoo) = zoo();
    let find = |n: &str| zoo.iter().find(|z| z.1 == n).map(|z| z.0).expect("in the zoo");
    let (bspline, cylinder) = (find("bspline"), find("cylinder"));
    let sp = g.surface_point(bspline, 1.3, 0.55)?;
    let off = sp.point + sp.normal * 0.01;
    let hint = Some((1.32, 0.54));
    let accept = |a: f64| InversionOptions::default().with_accept(a);
    // Newton from the hint lands 0.01 off: taken under an acceptance of 0.02, not under 0.005.
    let taken = g.invert_surface(bspline, off, hint, &accept(0.02))?;
    assert!(!taken.searched && (taken.distance - 0.01).abs() < 1e-9, "{taken:?}");
    let searched = g.invert_surface(bspline, off, hint, &accept(0.005))?;
    assert!(searched.searched && (searched.distance - 0.01).abs() < 1e-9, "{searched:?}");
    // Without a hint, or without an acceptance, the grid is searched; closed forms never search.
    // Without a hint the acceptance plays no part: the mesher's preparation relies on that.
    let unhinted = g.invert_surface(bspline, off, None, &accept(0.02))?;
    assert!(unhinted.searched);
    assert_eq!(unhinted, g.invert_surface(bspline, off, None, &InversionOptions::default())?);
    assert!(g.invert_surface(bspline, off, hint, &InversionOptions::default())?.searched);
    let on_cylinder = g.surface_point(cylinder, 1.0, 0.5)?.point;
    assert!(!g.invert_surface(cylinder, on_cylinder, None, &InversionOptions::default())?.searched);
    Ok(())
}

#[test]
fn inversion_picks_the_seam_side_nearest_the_hint() -> Result<(), EvalError> {
    let (g, _) = zoo();
    let cyl = SurfaceId(1);
    let p = g.surface_point(cyl, 0.0, 1.0)?.point;
    let opts = InversionOptions::default();
    let near_zero = g.invert_surface(cyl, p, Some((0.1, 1.0)), &opts)?;
    let near_tau = g.invert_surface(cyl, p, Some((6.2, 1.0)), &opts)?;
    assert!(near_zero.u.abs() < 1e-12, "{}", near_zero.u);
    assert!((near_tau.u - std::f64::consts::TAU).abs() < 1e-12, "{}", near_tau.u);
    Ok(())
}

#[test]
fn curves_evaluate_and_invert() -> Result<(), EvalError> {
    let mut g = Geometry::default();
    let f = frame();
    let push = |g: &mut Geometry, c: Curve| {
        g.curves.push(c);
        g.curve_entities.push(EntityId(0));
        CurveId::from_index(g.curves.len() - 1)
    };
    let line = push(&mut g, Curve::Line { origin: Vec3::new(1.0, 2.0, 3.0), dir: Vec3::new(0.0, 2.0, 0.0) });
    let circle = push(&mut g, Curve::Circle { frame: f, radius: 2.0 });
    let ellipse = push(&mut g, Curve::Ellipse { frame: f, semi_axis_1: 3.0, semi_axis_2: 1.0 });
    let trimmed = push(&mut g, Curve::Trimmed { basis: circle, t1: 5.0, t2: 1.0, sense: true });
    let hyper = push(&mut g, Curve::Hyperbola { frame: f, semi_axis: 1.0, semi_imag_axis: 2.0 });
    let para = push(&mut g, Curve::Parabola { frame: f, focal_dist: 0.5 });
    let seg_a = push(&mut g, Curve::Trimmed { basis: line, t1: 0.0, t2: 1.0, sense: true });
    let comp = push(
        &mut g,
        Curve::Composite(vec![
            CompositeSegment { curve: seg_a, same_sense: true },
            CompositeSegment { curve: trimmed, same_sense: false },
        ]),
    );
    let d = g.curve_domain(trimmed)?;
    assert!((d.start - 5.0).abs() < 1e-12 && (d.end - (1.0 + std::f64::consts::TAU)).abs() < 1e-12, "{d:?}");
    assert_eq!(g.curve_point(line, 2.0)?.point, Vec3::new(1.0, 6.0, 3.0));
    let opts = InversionOptions::default();
    let mut rng = Rng(42);
    for c in [circle, ellipse, trimmed, hyper, para, comp] {
        let dom = g.curve_domain(c)?;
        let (a, b) = if dom.start.is_finite() { (dom.start, dom.end) } else { (-1.5, 1.5) };
        for _ in 0..20 {
            let t = rng.range(a + 0.01, b - 0.01);
            let cp = g.curve_point(c, t)?;
            let h = 1e-6;
            let fd = (g.curve_point(c, t + h)?.point - g.curve_point(c, t - h)?.point) / (2.0 * h);
            assert!((fd - cp.d1).length() < 1e-5 * cp.d1.length().max(1.0), "{c:?} d1 at {t}");
            let fd2 = (g.curve_point(c, t + h)?.d1 - g.curve_point(c, t - h)?.d1) / (2.0 * h);
            assert!((fd2 - cp.d2).length() < 1e-4 * cp.d2.length().max(1.0), "{c:?} d2 at {t}");
            let inv = g.invert_curve(c, cp.point, Some(t + 0.001), &opts)?;
            assert!(inv.distance < 1e-9, "{c:?} at {t}: {inv:?}");
        }
    }
    assert!((g.curvature_bound(circle, 0.0, 1.0, 8)? - 0.5).abs() < 1e-12);
    Ok(())
}
