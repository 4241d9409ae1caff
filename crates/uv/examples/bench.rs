//! Speed: unwraps generated meshes of about 100k triangles and prints the time per 100k
//! triangles. Run with `cargo run --release -p uv --example bench` (add
//! `RAYON_NUM_THREADS=1` for the single-threaded figure).

#[path = "../tests/common/mod.rs"]
mod common;

use std::time::Instant;

use common::*;
use uv::{UvError, UvOptions};

fn main() -> Result<(), UvError> {
    let cases: Vec<(&str, Mesh)> = vec![
        // One big disk chart.
        ("planar disk 100k", planar_disk(224, 1)),
        // Many CAD-like faces: boxes with groups, fillets, cylinders, spheres.
        ("cad-like parts", cad_like(40)),
        // One closed smooth chart, split for area distortion.
        ("smooth blob (no groups)", smooth_blob(320, 160)),
    ];
    for (name, m) in &cases {
        let t0 = Instant::now();
        let atlas = uv::unwrap(&m.input(), &UvOptions::default())?;
        let dt = t0.elapsed().as_secs_f64();
        let n = m.triangles.len();
        println!(
            "{name:<26} {n:>7} triangles {:>5} charts {dt:>7.3} s  = {:.3} s per 100k triangles",
            atlas.charts.len(),
            dt * 1e5 / n as f64
        );
    }
    Ok(())
}
