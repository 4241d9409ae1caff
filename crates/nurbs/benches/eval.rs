//! Evaluation throughput of B-spline surfaces of degree 3 and 5 (single thread): point, first
//! and second derivatives and normal per call, and points-only de Boor on a curve.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use nurbs::{BSplineSurface, EntityId, Geometry, Surface, SurfaceId, Vec3};

/// A `n × n` net of degree `p` in both directions with uniform interior knots.
fn surface(p: u32, n: u32, rational: bool) -> Geometry {
    let knots = |n: u32| {
        let spans = n - p;
        let mut k = vec![0.0; p as usize + 1];
        k.extend((1..spans).map(f64::from));
        k.extend(std::iter::repeat_n(f64::from(spans), p as usize + 1));
        k
    };
    let mut cps = Vec::new();
    let mut ws = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let (x, y) = (f64::from(i), f64::from(j));
            cps.push(Vec3::new(x, y, (x * 0.7).sin() * (y * 0.4).cos()));
            ws.push(1.0 + 0.2 * ((i + j) % 3) as f64);
        }
    }
    let mut g = Geometry::default();
    g.surfaces.push(Surface::BSpline(BSplineSurface {
        degree_u: p,
        degree_v: p,
        num_u: n,
        num_v: n,
        control_points: cps,
        weights: rational.then_some(ws),
        knots_u: knots(n),
        knots_v: knots(n),
        u_closed: None,
        v_closed: None,
    }));
    g.surface_entities.push(EntityId(0));
    g
}

fn bench(c: &mut Criterion) {
    const GRID: u32 = 100;
    let mut group = c.benchmark_group("bspline_surface_point");
    group.throughput(Throughput::Elements(u64::from(GRID * GRID)));
    for (p, rational) in [(3, false), (3, true), (5, false), (5, true)] {
        let g = surface(p, 16, rational);
        let s = SurfaceId(0);
        let span = f64::from(16 - p);
        let label = format!("degree {p}{}", if rational { " rational" } else { "" });
        group.bench_function(BenchmarkId::from_parameter(label), |b| {
            b.iter(|| {
                let mut acc = 0.0;
                for i in 0..GRID {
                    for j in 0..GRID {
                        let u = span * f64::from(i) / f64::from(GRID - 1);
                        let v = span * f64::from(j) / f64::from(GRID - 1);
                        if let Ok(sp) = g.surface_point(s, u, v) {
                            acc += sp.point.z + sp.normal.x;
                        }
                    }
                }
                acc
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
