//! The scene: a node tree, meshes (one per distinct part), and materials.

/// Which axis of the scene's data points up.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Up {
    /// +Z up (the CAD convention, and STEP's usual one). Written rotated to +Y up.
    #[default]
    Z,
    /// +Y up already.
    Y,
}

/// The identity matrix, column-major.
pub const IDENTITY: [f64; 16] = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0];

/// A node of the scene tree.
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    /// Name (the instance name, else the product name).
    pub name: String,
    /// Placement in the parent node, column-major 4×4 in scene units (rigid).
    pub matrix: [f64; 16],
    /// Children (indices into [`Scene::nodes`]).
    pub children: Vec<usize>,
    /// Mesh drawn at this node (index into [`Scene::meshes`]).
    pub mesh: Option<usize>,
}

impl Default for Node {
    fn default() -> Self {
        Node { name: String::new(), matrix: IDENTITY, children: Vec::new(), mesh: None }
    }
}

/// A mesh: the geometry of one part, in the part's coordinates and scene units.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Name (the part's).
    pub name: String,
    /// One primitive per material.
    pub primitives: Vec<Primitive>,
}

/// Triangles sharing one material and one vertex list.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Primitive {
    /// Positions in scene units.
    pub positions: Vec<[f64; 3]>,
    /// Unit normals, one per position.
    pub normals: Vec<[f64; 3]>,
    /// Texture coordinates, one per position, when the mesh has them.
    pub uvs: Option<Vec<[f32; 2]>>,
    /// Triangles, counter-clockwise seen from the front.
    pub triangles: Vec<[u32; 3]>,
    /// Index into [`Scene::materials`].
    pub material: usize,
}

/// A material: a colour, its opacity, and whether both sides are drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Name.
    pub name: String,
    /// Base colour in sRGB, components in \[0,1\] (converted to linear on writing glTF).
    pub srgb: [f64; 3],
    /// Opacity in \[0,1\]: below 1 the material blends.
    pub alpha: f64,
    /// Draw both sides (open shells, whose inside can be seen).
    pub double_sided: bool,
}

impl Default for Material {
    /// A neutral light grey for parts without a colour.
    fn default() -> Self {
        Material { name: "default".into(), srgb: [0.8, 0.8, 0.8], alpha: 1.0, double_sided: false }
    }
}

/// A scene to write.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// All nodes.
    pub nodes: Vec<Node>,
    /// Top-level nodes.
    pub roots: Vec<usize>,
    /// Meshes, each referenced by any number of nodes (instancing).
    pub meshes: Vec<Mesh>,
    /// Materials.
    pub materials: Vec<Material>,
    /// Size of one scene unit in metres (0.001 for millimetres).
    pub unit_in_metres: f64,
    /// The scene data's up axis.
    pub up: Up,
    /// Written as the glTF `asset.generator`.
    pub generator: String,
}

impl Scene {
    /// An empty scene in the given unit (metres per unit) and up axis.
    pub fn new(unit_in_metres: f64, up: Up) -> Scene {
        Scene {
            nodes: Vec::new(),
            roots: Vec::new(),
            meshes: Vec::new(),
            materials: Vec::new(),
            unit_in_metres,
            up,
            generator: concat!("cadto3d ", env!("CARGO_PKG_VERSION")).to_string(),
        }
    }

    /// Checks that every index points at something.
    pub(crate) fn validate(&self) -> Result<(), crate::ExportError> {
        let bad = |m: String| Err(crate::ExportError::InvalidScene(m));
        for (i, n) in self.nodes.iter().enumerate() {
            if n.children.iter().any(|&c| c >= self.nodes.len()) {
                return bad(format!("node {i} has a child out of range"));
            }
            if n.mesh.is_some_and(|m| m >= self.meshes.len()) {
                return bad(format!("node {i} has a mesh out of range"));
            }
        }
        if self.roots.iter().any(|&r| r >= self.nodes.len()) {
            return bad("a root node is out of range".into());
        }
        for (i, m) in self.meshes.iter().enumerate() {
            for p in &m.primitives {
                if p.material >= self.materials.len() {
                    return bad(format!("mesh {i} uses a material out of range"));
                }
                if p.normals.len() != p.positions.len() || p.uvs.as_ref().is_some_and(|u| u.len() != p.positions.len())
                {
                    return bad(format!("mesh {i}: attribute lengths differ"));
                }
                if p.triangles.iter().flatten().any(|&v| v as usize >= p.positions.len()) {
                    return bad(format!("mesh {i}: a triangle index is out of range"));
                }
            }
        }
        // Everything must stay finite once narrowed to f32 (in metres): a NaN or infinity would
        // be written as JSON null in the accessor bounds.
        let fits = |x: f64| ((x * self.unit_in_metres) as f32).is_finite();
        for (i, m) in self.meshes.iter().enumerate() {
            for p in &m.primitives {
                if !p.positions.iter().flatten().all(|&x| fits(x)) || !p.normals.iter().flatten().all(|x| x.is_finite())
                {
                    return bad(format!("mesh {i}: a position or normal is not finite in f32"));
                }
            }
        }
        if !self.nodes.iter().all(|n| n.matrix.iter().all(|&x| fits(x))) {
            return bad("a node matrix is not finite in f32".into());
        }
        if !(self.unit_in_metres.is_finite() && self.unit_in_metres > 0.0) {
            return bad(format!("unit size {} m", self.unit_in_metres));
        }
        Ok(())
    }
}

/// sRGB component → linear (the glTF base colour is linear).
pub fn srgb_to_linear(c: f64) -> f64 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}
