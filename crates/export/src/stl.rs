//! Binary STL: every placed triangle in world coordinates (STL has no instancing), in the output
//! unit, +Y up like the glTF output unless the scene is Y-up already.

use crate::frame::OutputFrame;
use crate::scene::Scene;
use crate::ExportError;

/// Column-major 4×4 product a·b.
pub(crate) fn mul(a: &[f64; 16], b: &[f64; 16]) -> [f64; 16] {
    let mut o = [0.0; 16];
    for c in 0..4 {
        for r in 0..4 {
            o[4 * c + r] = (0..4).map(|k| a[4 * k + r] * b[4 * c + k]).sum();
        }
    }
    o
}

/// True when the linear part of a column-major matrix mirrors (negative determinant).
pub(crate) fn mirrors(m: &[f64; 16]) -> bool {
    let det =
        m[0] * (m[5] * m[10] - m[9] * m[6]) - m[4] * (m[1] * m[10] - m[9] * m[2]) + m[8] * (m[1] * m[6] - m[5] * m[2]);
    det < 0.0
}

pub(crate) fn apply(m: &[f64; 16], p: [f64; 3]) -> [f64; 3] {
    [
        m[0] * p[0] + m[4] * p[1] + m[8] * p[2] + m[12],
        m[1] * p[0] + m[5] * p[1] + m[9] * p[2] + m[13],
        m[2] * p[0] + m[6] * p[1] + m[10] * p[2] + m[14],
    ]
}

/// Every (mesh, world matrix) drawn by the scene, depth first from the roots.
pub(crate) fn placements(scene: &Scene) -> Vec<(usize, [f64; 16])> {
    let mut out = Vec::new();
    let mut stack: Vec<(usize, [f64; 16], usize)> =
        scene.roots.iter().rev().map(|&r| (r, crate::IDENTITY, 0)).collect();
    while let Some((n, parent, depth)) = stack.pop() {
        let node = &scene.nodes[n];
        let world = mul(&parent, &node.matrix);
        if let Some(m) = node.mesh {
            out.push((m, world));
        }
        if depth < 64 {
            for &c in node.children.iter().rev() {
                stack.push((c, world, depth + 1));
            }
        }
    }
    out
}

/// The scene as binary STL, in `out_unit_in_metres` (1.0 for metres).
pub fn to_stl(scene: &Scene, out_unit_in_metres: f64) -> Result<Vec<u8>, ExportError> {
    scene.validate()?;
    let frame = OutputFrame::new(scene.unit_in_metres, scene.up, out_unit_in_metres);
    let placed = placements(scene);
    let count: usize =
        placed.iter().map(|(m, _)| scene.meshes[*m].primitives.iter().map(|p| p.triangles.len()).sum::<usize>()).sum();
    let count32 = u32::try_from(count).map_err(|_| ExportError::TooLarge(format!("{count} triangles in an STL")))?;
    let mut out = Vec::with_capacity(84 + 50 * count);
    let mut header = [b' '; 80];
    let text = format!("binary STL from {}", scene.generator);
    let n = text.len().min(80);
    header[..n].copy_from_slice(&text.as_bytes()[..n]);
    out.extend_from_slice(&header);
    out.extend_from_slice(&count32.to_le_bytes());
    for (m, world) in placed {
        for p in &scene.meshes[m].primitives {
            let flip = mirrors(&world);
            for t in &p.triangles {
                let t = if flip { [t[0], t[2], t[1]] } else { *t };
                let v = t.map(|i| frame.point(apply(&world, p.positions[i as usize])));
                let (a, b) = (
                    [v[1][0] - v[0][0], v[1][1] - v[0][1], v[1][2] - v[0][2]],
                    [v[2][0] - v[0][0], v[2][1] - v[0][1], v[2][2] - v[0][2]],
                );
                let c = [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
                let l = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
                let nrm = if l > 0.0 { c.map(|x| x / l) } else { [0.0; 3] };
                for x in nrm.iter().chain(v.iter().flatten()) {
                    out.extend_from_slice(&(*x as f32).to_le_bytes());
                }
                out.extend_from_slice(&0u16.to_le_bytes());
            }
        }
    }
    Ok(out)
}
