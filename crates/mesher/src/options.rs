//! Tessellation options: chordal and angular deflection, maximum edge length, presets.

/// The chordal deflection: the largest distance allowed between the mesh and the exact geometry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Chord {
    /// In model units.
    Absolute(f64),
    /// As a fraction of the part's bounding-box diagonal.
    Relative(f64),
}

/// The default crease angle, degrees.
pub const DEFAULT_CREASE_DEGREES: f64 = 30.0;

/// How finely to tessellate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshOptions {
    /// Chordal deflection. Default `Relative(5e-4)` (0.05 % of the part's diagonal).
    pub chord: Chord,
    /// Largest angle between the tangents (edges) or normals (faces) of neighbouring samples,
    /// in radians. Default 20°.
    pub angle: f64,
    /// Longest edge allowed, in model units (`None`: no limit). Default `None`.
    pub max_edge: Option<f64>,
    /// Normals are split at edges where the faces meet at more than this angle (radians) and
    /// smooth across gentler and tangent edges. Default 30°.
    pub crease_angle: f64,
}

impl Default for MeshOptions {
    fn default() -> Self {
        MeshOptions::preset(Quality::Medium)
    }
}

/// Presets in the spirit of the commercial importers (Datasmith, PiXYZ): relative chord and an
/// angle limit, coarse to fine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quality {
    /// Chord 0.2 % of the diagonal, 30°: distant props.
    Low,
    /// Chord 0.05 % of the diagonal, 20°: a visually smooth mechanical part.
    Medium,
    /// Chord 0.01 % of the diagonal, 12°: close-ups.
    High,
    /// Chord 0.002 % of the diagonal, 6°: hero assets and baking.
    Max,
}

impl MeshOptions {
    /// The options of a preset.
    pub fn preset(q: Quality) -> Self {
        let (rel, deg) = match q {
            Quality::Low => (2e-3, 30.0),
            Quality::Medium => (5e-4, 20.0),
            Quality::High => (1e-4, 12.0),
            Quality::Max => (2e-5, 6.0),
        };
        MeshOptions {
            chord: Chord::Relative(rel),
            angle: f64::to_radians(deg),
            max_edge: None,
            crease_angle: DEFAULT_CREASE_DEGREES.to_radians(),
        }
    }
    /// Sets [`MeshOptions::chord`].
    pub fn with_chord(mut self, chord: Chord) -> Self {
        self.chord = chord;
        self
    }
    /// Sets [`MeshOptions::angle`] (radians).
    pub fn with_angle(mut self, angle: f64) -> Self {
        self.angle = angle;
        self
    }
    /// Sets [`MeshOptions::max_edge`].
    pub fn with_max_edge(mut self, max_edge: Option<f64>) -> Self {
        self.max_edge = max_edge;
        self
    }
    /// Sets [`MeshOptions::crease_angle`] (radians).
    pub fn with_crease_angle(mut self, crease_angle: f64) -> Self {
        self.crease_angle = crease_angle;
        self
    }
    /// Checks the values: a positive finite chord, an angle in (0, π/2], a positive max edge.
    pub fn validate(&self) -> Result<(), crate::MeshError> {
        let chord = match self.chord {
            Chord::Absolute(c) | Chord::Relative(c) => c,
        };
        if !(chord.is_finite() && chord > 0.0) {
            return Err(crate::MeshError::BadOptions(format!("chord must be positive, got {chord}")));
        }
        if !(self.angle.is_finite() && self.angle > 0.0 && self.angle <= std::f64::consts::FRAC_PI_2) {
            return Err(crate::MeshError::BadOptions(format!("angle must be in (0, 90°], got {} rad", self.angle)));
        }
        if !(self.crease_angle.is_finite() && (0.0..=std::f64::consts::PI).contains(&self.crease_angle)) {
            return Err(crate::MeshError::BadOptions(format!(
                "crease angle must be in [0, 180°], got {} rad",
                self.crease_angle
            )));
        }
        if let Some(m) = self.max_edge {
            if !(m.is_finite() && m > 0.0) {
                return Err(crate::MeshError::BadOptions(format!("max_edge must be positive, got {m}")));
            }
        }
        Ok(())
    }
    /// The absolute chord for a part whose bounding-box diagonal is `diagonal` (model units).
    pub fn absolute_chord(&self, diagonal: f64) -> f64 {
        match self.chord {
            Chord::Absolute(c) => c,
            Chord::Relative(r) => r * diagonal,
        }
    }
}
