//! Regression: CAD meshers make 3D slivers (a row of triangles a billionth of their length
//! thick), zero-area triangles on exactly collinear distinct vertices, and faces whose size
//! spans orders of magnitude (small faces end up a few texels wide). The packing's rotation
//! rounded such triangles clockwise in f64, and narrowing the corners to f32 (glTF) flipped
//! many more. No triangle may be clockwise, in f64 or in f32.

mod common;

use common::*;
use uv::{metrics, UvError, UvOptions};

/// One planar face in its own frame: a row of `n` edges crossing the face, doubled by a
/// second row `thickness` below it (0: every triangle of the strip between the rows has
/// zero area on distinct collinear vertices), and fans from an apex above and one below.
/// The strip is a diagonal of the face, so the packing's rotation does not align it with
/// an axis. Returns (positions in the plane, triangles).
fn fan_with_strip(n: usize, thickness: f64, rng: &mut Rng) -> (Vec<[f64; 2]>, Vec<[u32; 3]>) {
    let mut xs: Vec<f64> = (0..=n).map(|i| i as f64 / n as f64).collect();
    for x in &mut xs[1..n] {
        *x += 0.3 * (rng.next() - 0.5) / n as f64;
    }
    let mut p: Vec<[f64; 2]> = xs.iter().map(|&x| [x, 0.0]).collect();
    // Second row: shifted by half a cell so that no vertex repeats when the strip is flat.
    let rows = p.len() as u32;
    for i in 0..=n {
        let x = if i == n { xs[i] - 0.25 / n as f64 } else { 0.5 * (xs[i] + xs[i + 1]) };
        p.push([x, -thickness]);
    }
    let apex = p.len() as u32;
    p.push([0.37, 1.0]);
    p.push([0.61, -0.8]);
    let mut t = Vec::new();
    for i in 0..n as u32 {
        t.push([i, i + 1, apex]);
        t.push([rows + i + 1, rows + i, apex + 1]);
        let (r0, r1) = (rows + i, rows + i + 1);
        t.push([r0, r1, i + 1]);
        t.push([r0, i + 1, i]);
    }
    (p, t)
}

/// Faces of very different sizes, each rotated arbitrarily in 3D, with native (u,v) = the
/// planar coordinates (mirrored on every other face, as a CAD surface parameterisation can
/// be).
fn sliver_faces() -> Mesh {
    let mut rng = Rng::new(2024);
    let mut m = Mesh::default();
    let (mut groups, mut native) = (Vec::new(), Vec::new());
    for face in 0..24u32 {
        let thickness = match face % 3 {
            0 => 0.0,
            1 => 1e-9,
            _ => 1e-12,
        };
        let (p2, tris) = fan_with_strip(6 + (face as usize % 5), thickness, &mut rng);
        let size = 10f64.powf(-3.0 * rng.next());
        let (a, b, c) = (6.3 * rng.next(), 3.1 * rng.next(), 6.3 * rng.next());
        let rot = |v: [f64; 3]| {
            let (ca, sa, cb, sb, cc, sc) = (a.cos(), a.sin(), b.cos(), b.sin(), c.cos(), c.sin());
            let v = [ca * v[0] - sa * v[1], sa * v[0] + ca * v[1], v[2]];
            let v = [v[0], cb * v[1] - sb * v[2], sb * v[1] + cb * v[2]];
            [cc * v[0] - sc * v[1], sc * v[0] + cc * v[1], v[2]]
        };
        let base = m.positions.len() as u32;
        let offset = [3.0 * face as f64, 0.0, 0.0];
        for q in &p2 {
            let r = rot([size * q[0], size * q[1], 0.0]);
            m.positions.push([r[0] + offset[0], r[1] + offset[1], r[2] + offset[2]]);
        }
        let mirror = if face % 2 == 0 { 1.0 } else { -1.0 };
        for t in &tris {
            m.triangles.push(t.map(|v| v + base));
            groups.push(face);
            let nat = t.map(|v| [mirror * 7.0 * p2[v as usize][0], 3.0 * p2[v as usize][1]]);
            native.push(nat);
        }
    }
    m.groups = Some(groups);
    m.native_uv = Some(native);
    m
}

fn flipped_f32(corner_uvs: &[[[f64; 2]; 3]]) -> usize {
    let narrowed: Vec<[[f64; 2]; 3]> = corner_uvs.iter().map(|q| q.map(|c| c.map(|x| x as f32 as f64))).collect();
    metrics::flipped_triangles(&narrowed)
}

#[test]
fn slivers_never_flip_in_f64_or_f32() -> Result<(), UvError> {
    let m = sliver_faces();
    for (name, mesh) in [("slivers native", m.clone()), ("slivers bff", Mesh { native_uv: None, ..m })] {
        for resolution in [1024, 256] {
            let opts = UvOptions::default().with_resolution(resolution);
            let atlas = uv::unwrap(&mesh.input(), &opts)?;
            println!(
                "{name} at {resolution}: flipped f64 {} f32 {}",
                metrics::flipped_triangles(&atlas.corner_uvs),
                flipped_f32(&atlas.corner_uvs)
            );
            assert_eq!(metrics::flipped_triangles(&atlas.corner_uvs), 0, "{name} at {resolution}: flipped in f64");
            assert_eq!(flipped_f32(&atlas.corner_uvs), 0, "{name} at {resolution}: flipped in f32");
        }
        let (atlas, r) = check_gates(name, &mesh, &UvOptions::default())?;
        println!("{}", describe(name, &atlas, &r));
        assert!(r.qc_mean <= 1.05, "{name}: qc {}", r.qc_mean);
    }
    Ok(())
}
