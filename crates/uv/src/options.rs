//! The input mesh view and the options of [`unwrap`](crate::unwrap).

use crate::error::UvError;

/// A borrowed triangle mesh to unwrap.
#[derive(Debug, Clone, Copy)]
pub struct UvInput<'a> {
    /// Vertex positions, any unit. A vertex may be shared by triangles of different groups.
    pub positions: &'a [[f64; 3]],
    /// Triangles as indices into `positions`, counter-clockwise seen from outside.
    pub triangles: &'a [[u32; 3]],
    /// Optional group per triangle (e.g. the CAD face index). Charts never cross a group
    /// border. `None`: charts are split at normal creases sharper than
    /// [`UvOptions::crease_angle`]; triangles in the group [`crate::UNGROUPED`] are split so too
    /// (a mesh mixing CAD faces with bare triangles).
    pub groups: Option<&'a [u32]>,
    /// Optional per-corner native (u,v) of each triangle (the CAD surface parameters, metric
    /// scaled or not). Used as a candidate when it is flip-free and better than BFF, and as a
    /// fallback. Its scale is fitted to the 3D metric (one factor per axis).
    pub native_uv: Option<&'a [[[f64; 2]; 3]]>,
}

impl<'a> UvInput<'a> {
    /// A mesh without groups or native (u,v).
    pub fn new(positions: &'a [[f64; 3]], triangles: &'a [[u32; 3]]) -> Self {
        Self { positions, triangles, groups: None, native_uv: None }
    }

    /// Sets the per-triangle groups.
    pub fn with_groups(mut self, groups: &'a [u32]) -> Self {
        self.groups = Some(groups);
        self
    }

    /// Sets the per-corner native (u,v).
    pub fn with_native_uv(mut self, native_uv: &'a [[[f64; 2]; 3]]) -> Self {
        self.native_uv = Some(native_uv);
        self
    }

    /// Checks indices, lengths and finiteness.
    pub(crate) fn validate(&self) -> Result<(), UvError> {
        /// Past this, a triangle's area from its side lengths (a product of four) overflows.
        const MAX_COORDINATE: f64 = 1e75;
        let num_vertices = self.positions.len();
        if let Some(v) = self.positions.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
            return Err(UvError::NonFinitePosition { vertex: v });
        }
        if let Some(v) = self.positions.iter().position(|p| p.iter().any(|c| c.abs() > MAX_COORDINATE)) {
            return Err(UvError::PositionTooLarge { vertex: v });
        }
        for (t, tri) in self.triangles.iter().enumerate() {
            for &v in tri {
                if v as usize >= num_vertices {
                    return Err(UvError::VertexOutOfRange { triangle: t, vertex: v, num_vertices });
                }
            }
        }
        let expected = self.triangles.len();
        if let Some(g) = self.groups {
            if g.len() != expected {
                return Err(UvError::LengthMismatch { what: "groups", expected, got: g.len() });
            }
        }
        if let Some(n) = self.native_uv {
            if n.len() != expected {
                return Err(UvError::LengthMismatch { what: "native_uv", expected, got: n.len() });
            }
            if let Some(t) = n.iter().position(|c| c.iter().flatten().any(|x| !x.is_finite())) {
                return Err(UvError::NonFiniteNativeUv { triangle: t });
            }
        }
        Ok(())
    }
}

/// Options of [`unwrap`](crate::unwrap).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UvOptions {
    /// Target atlas size in texels (square). Default 1024.
    pub resolution: u32,
    /// Gap between two charts, in texels at `resolution` (charts keep `padding / 2` from the
    /// square's border). Default 4: 4 texels at 1024² (2 per side, enough for bilinear
    /// filtering) and still 1 texel at 256² (two mip levels down).
    pub padding: f64,
    /// Crease angle in radians for the path without groups: an edge whose dihedral angle is
    /// at least this splits charts. Default 30°.
    pub crease_angle: f64,
    /// Merge tangent-continuous groups while the distortion bound holds. **Not implemented
    /// yet**: accepted and ignored. Default `false`.
    pub merge_tangent: bool,
    /// A chart whose best flattening has a mean area distortion max(r, 1/r) above this is
    /// split in two (recursively). Default 1.2. Must be > 1.
    pub max_area_distortion: f64,
}

impl Default for UvOptions {
    fn default() -> Self {
        Self {
            resolution: 1024,
            padding: 4.0,
            crease_angle: 30f64.to_radians(),
            merge_tangent: false,
            max_area_distortion: 1.2,
        }
    }
}

impl UvOptions {
    /// Sets [`UvOptions::resolution`].
    pub fn with_resolution(mut self, resolution: u32) -> Self {
        self.resolution = resolution;
        self
    }
    /// Sets [`UvOptions::padding`].
    pub fn with_padding(mut self, padding: f64) -> Self {
        self.padding = padding;
        self
    }
    /// Sets [`UvOptions::crease_angle`].
    pub fn with_crease_angle(mut self, crease_angle: f64) -> Self {
        self.crease_angle = crease_angle;
        self
    }
    /// Sets [`UvOptions::merge_tangent`].
    pub fn with_merge_tangent(mut self, merge_tangent: bool) -> Self {
        self.merge_tangent = merge_tangent;
        self
    }
    /// Sets [`UvOptions::max_area_distortion`].
    pub fn with_max_area_distortion(mut self, max_area_distortion: f64) -> Self {
        self.max_area_distortion = max_area_distortion;
        self
    }

    pub(crate) fn validate(&self) -> Result<(), UvError> {
        if self.resolution == 0 {
            return Err(UvError::InvalidOption { option: "resolution", reason: "must be > 0" });
        }
        if !(self.padding.is_finite() && self.padding >= 0.0) {
            return Err(UvError::InvalidOption { option: "padding", reason: "must be finite and >= 0" });
        }
        if !(self.crease_angle.is_finite() && self.crease_angle >= 0.0) {
            return Err(UvError::InvalidOption { option: "crease_angle", reason: "must be finite and >= 0" });
        }
        if !(self.max_area_distortion.is_finite() && self.max_area_distortion > 1.0) {
            return Err(UvError::InvalidOption { option: "max_area_distortion", reason: "must be finite and > 1" });
        }
        Ok(())
    }
}
