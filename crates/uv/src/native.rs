//! The native (u,v) candidate: the input's per-corner surface parameters, scaled per axis
//! to the 3D metric (a cylinder's (angle, height) becomes (r·angle, height)) and mirrored
//! if needed so that triangles are counter-clockwise.

use crate::geom::{dot3, sub3, V2, V3};

/// Per-corner scaled native (u,v) for the chart's triangles (`tris` over input vertex ids),
/// or `None` when the native map is degenerate.
pub(crate) fn scaled_native(positions: &[V3], tris: &[[u32; 3]], native: &[[V2; 3]]) -> Option<Vec<[V2; 3]>> {
    let (mut su, mut sv, mut wsum, mut signed) = (0.0, 0.0, 0.0, 0.0);
    for (t, q) in tris.iter().zip(native) {
        let p = t.map(|v| positions[v as usize]);
        let (e1, e2) = (sub3(p[1], p[0]), sub3(p[2], p[0]));
        let d1 = [q[1][0] - q[0][0], q[1][1] - q[0][1]];
        let d2 = [q[2][0] - q[0][0], q[2][1] - q[0][1]];
        let det = d1[0] * d2[1] - d1[1] * d2[0];
        if det == 0.0 || !det.is_finite() {
            continue;
        }
        // [Pu Pv] = [e1 e2] · D⁻¹, D = [d1 d2].
        let inv = [[d2[1] / det, -d2[0] / det], [-d1[1] / det, d1[0] / det]];
        let pu: V3 = [0, 1, 2].map(|i| e1[i] * inv[0][0] + e2[i] * inv[1][0]);
        let pv: V3 = [0, 1, 2].map(|i| e1[i] * inv[0][1] + e2[i] * inv[1][1]);
        let w = 0.5 * det.abs();
        su += w * dot3(pu, pu);
        sv += w * dot3(pv, pv);
        wsum += w;
        signed += 0.5 * det;
    }
    if wsum <= 0.0 || !(su.is_finite() && sv.is_finite()) || su <= 0.0 || sv <= 0.0 {
        return None;
    }
    let (su, sv) = ((su / wsum).sqrt(), (sv / wsum).sqrt());
    let mirror = if signed < 0.0 { -1.0 } else { 1.0 };
    Some(native.iter().map(|q| q.map(|c| [mirror * su * c[0], sv * c[1]])).collect())
}
