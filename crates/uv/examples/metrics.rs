//! Prints the atlas metrics of every generated test mesh:
//! `cargo run -p uv --example metrics`.

#[path = "../tests/common/mod.rs"]
mod common;

use std::f64::consts::PI;

use common::*;
use uv::{metrics, UvError, UvOptions};

fn main() -> Result<(), UvError> {
    let no_native = |mut m: Mesh| {
        m.native_uv = None;
        m
    };
    let mut boxn = boxed(5, [1.0, 1.0, 1.0]);
    boxn.groups = None;
    let cases: Vec<(&str, Mesh)> = vec![
        ("planar disk", planar_disk(24, 7)),
        ("hemisphere", sphere_band(48, 16, 0.0, PI / 2.0)),
        ("cylinder", no_native(cylinder(48, 12, 1.0, 3.0, Some(&mut Rng::new(3))))),
        ("cylinder anisotropic", no_native(cylinder(64, 1, 0.5, 10.0, None))),
        ("cylinder native uv", cylinder(40, 10, 1.0, 2.0, None)),
        ("cylinder irregular", {
            let mut m = no_native(cylinder(48, 16, 1.0, 3.0, Some(&mut Rng::new(5))));
            let mut rng = Rng::new(99);
            for p in &mut m.positions {
                let (a, z) = (p[1].atan2(p[0]) + 0.35 * (2.0 * PI / 48.0) * (rng.next() - 0.5), p[2]);
                let z = if z > 0.0 && z < 3.0 { z + 0.3 * (3.0 / 16.0) * (rng.next() - 0.5) } else { z };
                *p = [a.cos(), a.sin(), z];
            }
            m
        }),
        (
            "cylinder cross holes",
            remove_triangles(&no_native(cylinder(64, 24, 1.0, 4.0, Some(&mut Rng::new(11)))), &|c| {
                (c[1] * c[1] + (c[2] - 2.0) * (c[2] - 2.0)).sqrt() < 0.45
            }),
        ),
        ("cone frustum", no_native(cone_frustum(48, 10))),
        ("sphere", sphere_band(48, 24, 0.0, PI)),
        ("torus", torus(48, 16)),
        ("annulus", no_native(annulus(48, 6))),
        ("fillet chain", fillet_chain(6, 8, 10)),
        ("box groups", boxed(6, [1.0, 2.0, 0.5])),
        ("box creases", boxn),
        ("smooth blob", smooth_blob(64, 32)),
        ("cad-like x3", cad_like(3)),
    ];
    for (name, m) in &cases {
        let atlas = uv::unwrap(&m.input(), &UvOptions::default())?;
        let r = metrics::report(&m.input(), &atlas, 1024);
        let fills: Vec<String> =
            (0..atlas.charts.len().min(6) as u32).map(|c| format!("{:.3}", chart_obb_fill(&atlas, c))).collect();
        println!(
            "{} flips {} overlap {} obb [{}]",
            describe(name, &atlas, &r),
            r.flipped,
            r.overlap_texels,
            fills.join(" ")
        );
    }
    Ok(())
}
