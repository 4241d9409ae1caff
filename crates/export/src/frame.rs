//! The change of frame from the scene's unit and up axis to the output's.

use crate::scene::Up;

/// Output unit and axes: `p_out = scale · R · p`, with R the rotation taking the scene's up axis
/// to +Y (for Z up: (x, y, z) ↦ (x, z, −y), a rotation of −90° about X).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutputFrame {
    /// Output units per scene unit.
    pub scale: f64,
    /// Rotate Z-up data to Y-up.
    pub z_to_y: bool,
}

impl OutputFrame {
    /// The frame for a scene in `unit_in_metres` with `up`, written in `out_unit_in_metres`
    /// with +Y up.
    pub fn new(unit_in_metres: f64, up: Up, out_unit_in_metres: f64) -> OutputFrame {
        OutputFrame { scale: unit_in_metres / out_unit_in_metres, z_to_y: up == Up::Z }
    }

    /// The rotation alone.
    pub fn rotate(&self, v: [f64; 3]) -> [f64; 3] {
        if self.z_to_y {
            [v[0], v[2], -v[1]]
        } else {
            v
        }
    }

    /// A point.
    pub fn point(&self, p: [f64; 3]) -> [f64; 3] {
        let r = self.rotate(p);
        [r[0] * self.scale, r[1] * self.scale, r[2] * self.scale]
    }

    /// A column-major rigid transform M conjugated into the output frame: C·M·C⁻¹ with
    /// C = scale·R, so rotation blocks become R·A·Rᵀ and translations scale·R·t.
    pub fn matrix(&self, m: &[f64; 16]) -> [f64; 16] {
        // Columns of A are m[0..3], m[4..7], m[8..11]; t is m[12..15].
        let col = |j: usize| [m[4 * j], m[4 * j + 1], m[4 * j + 2]];
        let a = [col(0), col(1), col(2)];
        // R·A·Rᵀ: its column j is R·(A·Rᵀ e_j) = R·(A · (row j of R)ᵀ).
        let rt_col = |j: usize| {
            let e = [(j == 0) as u8 as f64, (j == 1) as u8 as f64, (j == 2) as u8 as f64];
            self.rotate_inverse(e)
        };
        let mut out = [0.0; 16];
        for j in 0..3 {
            let c = rt_col(j);
            let ac = [
                a[0][0] * c[0] + a[1][0] * c[1] + a[2][0] * c[2],
                a[0][1] * c[0] + a[1][1] * c[1] + a[2][1] * c[2],
                a[0][2] * c[0] + a[1][2] * c[1] + a[2][2] * c[2],
            ];
            let r = self.rotate(ac);
            out[4 * j..4 * j + 3].copy_from_slice(&r);
        }
        let t = self.point([m[12], m[13], m[14]]);
        out[12..15].copy_from_slice(&t);
        out[15] = 1.0;
        out
    }

    fn rotate_inverse(&self, v: [f64; 3]) -> [f64; 3] {
        if self.z_to_y {
            [v[0], -v[2], v[1]]
        } else {
            v
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn z_up_becomes_y_up_by_a_rotation() {
        let f = OutputFrame::new(0.001, Up::Z, 1.0);
        assert_eq!(f.point([0.0, 0.0, 1000.0]), [0.0, 1.0, 0.0]);
        assert_eq!(f.point([1000.0, 0.0, 0.0]), [1.0, 0.0, 0.0]);
        // Right-handed: x × y = z maps to x' × y' = z'.
        let (x, y) = (f.rotate([1.0, 0.0, 0.0]), f.rotate([0.0, 1.0, 0.0]));
        let z = [x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2], x[0] * y[1] - x[1] * y[0]];
        assert_eq!(z, f.rotate([0.0, 0.0, 1.0]));
    }

    #[test]
    fn conjugated_matrices_commute_with_the_frame() {
        let f = OutputFrame::new(0.001, Up::Z, 1.0);
        // A rotation of 90° about Z and a translation.
        let m = [0.0, 1.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 10.0, 20.0, 30.0, 1.0];
        let apply = |m: &[f64; 16], p: [f64; 3]| {
            [
                m[0] * p[0] + m[4] * p[1] + m[8] * p[2] + m[12],
                m[1] * p[0] + m[5] * p[1] + m[9] * p[2] + m[13],
                m[2] * p[0] + m[6] * p[1] + m[10] * p[2] + m[14],
            ]
        };
        let p = [3.0, -4.0, 5.0];
        let a = f.point(apply(&m, p));
        let b = apply(&f.matrix(&m), f.point(p));
        for k in 0..3 {
            assert!((a[k] - b[k]).abs() < 1e-12, "{a:?} vs {b:?}");
        }
    }
}
