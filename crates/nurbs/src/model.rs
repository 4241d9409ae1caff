//! The model: header, units, parts, the assembly tree, presentation, and what the reader skipped.

use crate::ids::{ColourId, EntityId, FaceId, MeshId, PartId, ShellId, SolidId};
use crate::math::Transform;
use crate::{Geometry, Topology};

/// Everything read from one STEP file.
#[derive(Clone, Debug, Default)]
pub struct Model {
    /// Header section.
    pub header: Header,
    /// The model's length and angle units. All geometry is stored in `units.length`.
    pub units: Units,
    /// Curves and surfaces.
    pub geometry: Geometry,
    /// Vertices, edges, faces, shells, solids, meshes.
    pub topology: Topology,
    /// Parts (product definitions with shape), each holding its own shape items.
    pub parts: Vec<Part>,
    /// Assembly occurrences: parent part → child part with a placement.
    pub occurrences: Vec<Occurrence>,
    /// Root parts: those that are not a child of any occurrence.
    pub roots: Vec<PartId>,
    /// Distinct colours.
    pub colours: Vec<Colour>,
    /// Presentation layers.
    pub layers: Vec<Layer>,
}

/// The header section.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Header {
    /// `FILE_DESCRIPTION.description`.
    pub description: Vec<String>,
    /// `FILE_NAME.name`.
    pub file_name: String,
    /// `FILE_NAME.time_stamp`.
    pub time_stamp: String,
    /// `FILE_NAME.author`.
    pub author: Vec<String>,
    /// `FILE_NAME.organization`.
    pub organization: Vec<String>,
    /// `FILE_NAME.preprocessor_version`.
    pub preprocessor_version: String,
    /// `FILE_NAME.originating_system`.
    pub originating_system: String,
    /// `FILE_NAME.authorization`.
    pub authorization: String,
    /// `FILE_SCHEMA` names.
    pub schemas: Vec<String>,
}

/// A unit of measure with its name and its size in SI.
#[derive(Clone, Debug, PartialEq)]
pub struct Unit {
    /// Human name, e.g. `millimetre`, `inch`, `degree`.
    pub name: String,
    /// Size in SI base units: metres for length, radians for plane angle.
    pub si_factor: f64,
}

/// Units of the model.
#[derive(Clone, Debug, PartialEq)]
pub struct Units {
    /// The length unit all coordinates are in.
    pub length: Unit,
    /// The plane-angle unit the file declared. Angles in the model are always radians; this is
    /// what the file's angle-valued parameters were converted from.
    pub plane_angle: Unit,
    /// True when the file declared a length unit (otherwise millimetre is assumed).
    pub length_declared: bool,
}

impl Default for Units {
    fn default() -> Self {
        Units {
            length: Unit { name: "millimetre".into(), si_factor: 1e-3 },
            plane_angle: Unit { name: "radian".into(), si_factor: 1.0 },
            length_declared: false,
        }
    }
}

/// A part: a product definition with a shape representation.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Part {
    /// The `PRODUCT_DEFINITION` (or the shape representation when there is no product).
    pub entity: EntityId,
    /// Product name (else the product id, else the representation name).
    pub name: String,
    /// `PRODUCT.id`.
    pub product_id: String,
    /// Shape items placed in the part's own coordinates.
    pub items: Vec<ShapeItem>,
}

/// A geometric item of a part.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapeItem {
    /// What it is.
    pub kind: ShapeKind,
    /// Placement inside the part (from `MAPPED_ITEM` or a representation relationship).
    pub transform: Transform,
    /// True when a presentation layer or style made it invisible.
    pub invisible: bool,
}

/// The geometric thing a [`ShapeItem`] refers to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShapeKind {
    /// A solid.
    Solid(SolidId),
    /// A shell outside any solid (`SHELL_BASED_SURFACE_MODEL`, a free face set).
    Shell(ShellId),
    /// A tessellated item.
    Mesh(MeshId),
    /// A face on its own: a bare surface in a `GEOMETRIC_SET` (bounded by its natural
    /// boundary or, for a `CURVE_BOUNDED_SURFACE`, by its boundary curves), or a lone face item.
    Face(FaceId),
}

/// One use of a child part inside a parent part.
#[derive(Clone, Debug, PartialEq)]
pub struct Occurrence {
    /// The `NEXT_ASSEMBLY_USAGE_OCCURRENCE` (or the `MAPPED_ITEM` for representation-only assemblies).
    pub entity: EntityId,
    /// Instance name (may be empty).
    pub name: String,
    /// Parent part.
    pub parent: PartId,
    /// Child part.
    pub child: PartId,
    /// Placement of the child in the parent's coordinates.
    pub transform: Transform,
}

/// A colour with transparency (sRGB, components in \[0,1\]).
#[derive(Clone, Debug, PartialEq)]
pub struct Colour {
    /// Red, green, blue in sRGB.
    pub rgb: [f64; 3],
    /// Transparency in \[0,1\] (0 = opaque).
    pub transparency: f64,
    /// Name for pre-defined colours or the `COLOUR_RGB` name.
    pub name: String,
}

/// A presentation layer.
#[derive(Clone, Debug, PartialEq)]
pub struct Layer {
    /// Layer name.
    pub name: String,
    /// Number of items assigned.
    pub num_items: usize,
    /// True when an `INVISIBILITY` names the layer.
    pub invisible: bool,
}

/// Most instances [`Model::instances`] returns.
pub const MAX_INSTANCES: usize = 1 << 22;

/// A placed instance of a part: the part and its world transform (see [`Model::instances`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Instance {
    /// The part.
    pub part: PartId,
    /// Part coordinates → model coordinates.
    pub transform: Transform,
    /// Occurrence path from a root (empty for a root part).
    pub path: Vec<usize>,
}

impl Model {
    /// Every placed instance of every part, walking the assembly tree from the roots.
    /// A part used N times appears N times. Cycles (malformed files) are cut, and so is the
    /// walk past [`MAX_INSTANCES`] (a malformed file can describe exponentially many).
    pub fn instances(&self) -> Vec<Instance> {
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); self.parts.len()];
        for (i, o) in self.occurrences.iter().enumerate() {
            if let Some(c) = children.get_mut(o.parent.index()) {
                c.push(i);
            }
        }
        let mut out = Vec::new();
        let mut stack: Vec<(PartId, Transform, Vec<usize>)> =
            self.roots.iter().rev().map(|&r| (r, Transform::IDENTITY, Vec::new())).collect();
        while let Some((part, t, path)) = stack.pop() {
            if out.len() >= MAX_INSTANCES {
                break;
            }
            out.push(Instance { part, transform: t, path: path.clone() });
            if path.len() > 64 {
                continue; // deeper than any real assembly: a cycle
            }
            for &oi in children[part.index()].iter().rev() {
                let o = &self.occurrences[oi];
                if path.iter().any(|&p| self.occurrences[p].child == o.child) {
                    continue;
                }
                let mut p = path.clone();
                p.push(oi);
                stack.push((o.child, t.then_after(&o.transform), p));
            }
        }
        out
    }

    /// The colour with this id.
    pub fn colour(&self, id: ColourId) -> &Colour {
        &self.colours[id.index()]
    }
}
