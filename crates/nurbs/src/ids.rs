//! Typed ids. A raw `usize` index never crosses a crate boundary.

use std::fmt;

/// A STEP entity instance name: the `n` of `#n`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct EntityId(pub u64);

impl fmt::Display for EntityId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "#{}", self.0)
    }
}

macro_rules! index_id {
    ($(#[$doc:meta] $name:ident),* $(,)?) => {$(
        #[$doc]
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub struct $name(pub u32);

        impl $name {
            /// Position in the model's table.
            pub fn index(self) -> usize {
                self.0 as usize
            }
            /// The id of the element at table position `i`.
            pub fn from_index(i: usize) -> Self {
                debug_assert!(i <= u32::MAX as usize);
                $name(i as u32)
            }
        }
    )*};
}

index_id!(
    /// A curve in [`crate::Geometry::curves`].
    CurveId,
    /// A surface in [`crate::Geometry::surfaces`].
    SurfaceId,
    /// A vertex in [`crate::Topology::vertices`].
    VertexId,
    /// An edge in [`crate::Topology::edges`].
    EdgeId,
    /// A face in [`crate::Topology::faces`].
    FaceId,
    /// A shell in [`crate::Topology::shells`].
    ShellId,
    /// A solid in [`crate::Topology::solids`].
    SolidId,
    /// A part (product definition) in [`crate::Model::parts`].
    PartId,
    /// A colour in [`crate::Model::colours`].
    ColourId,
    /// A tessellated (ready-triangle) item in [`crate::Topology::meshes`].
    MeshId,
);
