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
pub const MAX_INSTANCES: usize = 1 << 20;

/// Deepest assembly nesting followed; deeper paths can only come from cycles.
const MAX_DEPTH: usize = 64;

/// A placed instance of a part: the part and its world transform (see [`Model::instances`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Instance {
    /// The part.
    pub part: PartId,
    /// Part coordinates → model coordinates.
    pub transform: Transform,
    /// The instance this one is placed in (an index into the same list), `None` for a root.
    pub parent: Option<u32>,
    /// The occurrence (index into [`Model::occurrences`]) that places it, `None` for a root.
    pub occurrence: Option<u32>,
}

impl Model {
    /// Occurrences by parent part.
    fn children(&self) -> Vec<Vec<usize>> {
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); self.parts.len()];
        for (i, o) in self.occurrences.iter().enumerate() {
            if o.child.index() < self.parts.len() {
                if let Some(c) = children.get_mut(o.parent.index()) {
                    c.push(i);
                }
            }
        }
        children
    }

    /// Every placed instance of every part, walking the assembly tree from the roots, parents
    /// before children. A part used N times appears N times. Cycles (malformed files) are cut,
    /// and the walk stops after [`MAX_INSTANCES`]: a malformed file can describe exponentially
    /// many. For counts use [`Model::instance_counts`], which never enumerates.
    pub fn instances(&self) -> Vec<Instance> {
        let children = self.children();
        let mut out: Vec<Instance> = Vec::new();
        /// An instance waiting to be listed, with its nesting depth.
        type Pending = (Instance, usize);
        let mut stack: Vec<Pending> = self
            .roots
            .iter()
            .rev()
            .map(|&r| (Instance { part: r, transform: Transform::IDENTITY, parent: None, occurrence: None }, 0))
            .collect();
        while let Some((Instance { part, transform: t, parent, occurrence }, depth)) = stack.pop() {
            if out.len() >= MAX_INSTANCES {
                break;
            }
            let me = out.len() as u32;
            out.push(Instance { part, transform: t, parent, occurrence });
            if depth >= MAX_DEPTH {
                continue;
            }
            for &oi in children[part.index()].iter().rev() {
                let o = &self.occurrences[oi];
                if self.is_ancestor_part(&out, me, o.child) {
                    continue;
                }
                let child = Instance {
                    part: o.child,
                    transform: t.then_after(&o.transform),
                    parent: Some(me),
                    occurrence: Some(oi as u32),
                };
                stack.push((child, depth + 1));
            }
        }
        out
    }

    fn is_ancestor_part(&self, list: &[Instance], mut at: u32, part: PartId) -> bool {
        loop {
            let i = &list[at as usize];
            if i.part == part {
                return true;
            }
            match i.parent {
                Some(p) => at = p,
                None => return false,
            }
        }
    }

    /// Parts reachable from the roots in DFS post-order (children before parents; edges that
    /// would close a cycle are left out), and each part's position in it (`usize::MAX` when
    /// unreachable).
    pub(crate) fn assembly_order(&self) -> (Vec<usize>, Vec<usize>, Vec<Vec<usize>>) {
        let n = self.parts.len();
        let children = self.children();
        let mut order = Vec::with_capacity(n);
        let mut state = vec![0u8; n]; // 0 new, 1 on the stack, 2 done
        for &r in &self.roots {
            if state[r.index()] != 0 {
                continue;
            }
            let mut stack = vec![(r.index(), 0usize)];
            state[r.index()] = 1;
            while let Some((p, k)) = stack.pop() {
                if k < children[p].len() {
                    stack.push((p, k + 1));
                    let c = self.occurrences[children[p][k]].child.index();
                    if state[c] == 0 {
                        state[c] = 1;
                        stack.push((c, 0));
                    }
                } else {
                    state[p] = 2;
                    order.push(p);
                }
            }
        }
        let mut pos = vec![usize::MAX; n];
        for (i, &p) in order.iter().enumerate() {
            pos[p] = i;
        }
        (order, pos, children)
    }

    /// How many times each part is placed (saturating), by dynamic programming over the
    /// assembly graph: linear in parts and occurrences, however many instances there are.
    pub fn instance_counts(&self) -> Vec<u64> {
        let (order, pos, children) = self.assembly_order();
        let mut count = vec![0u64; self.parts.len()];
        for &r in &self.roots {
            count[r.index()] = count[r.index()].saturating_add(1);
        }
        // Parents come after their children in post-order: walk it backwards.
        for &p in order.iter().rev() {
            for &oi in &children[p] {
                let c = self.occurrences[oi].child.index();
                if pos[c] < pos[p] {
                    count[c] = count[c].saturating_add(count[p]);
                }
            }
        }
        count
    }

    /// The colour with this id.
    pub fn colour(&self, id: ColourId) -> &Colour {
        &self.colours[id.index()]
    }
}
