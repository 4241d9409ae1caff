//! Whether a shell is closed by its topology: in a closed 2-manifold every edge bounds two
//! faces (or one face twice, along a seam). A file can declare a `CLOSED_SHELL` whose faces
//! leave edges bounding one face only; its mesh cannot be watertight, whatever the mesher does.

use crate::bounds::{edge_bbox, face_bbox};
use crate::ids::{EdgeId, ShellId};
use crate::math::BBox;
use crate::model::Model;
use std::collections::BTreeMap;

/// A degenerate edge (a pole, an apex) spans at most this fraction of the shell's size: such
/// an edge bounds one face, and the shell is closed around it.
const DEGENERATE_SHARE: f64 = 1e-9;

impl Model {
    /// The edges of shell `s` that bound only one of its faces, once, in edge order: empty for
    /// a topologically closed shell. Degenerate edges (no curve, or no length against the
    /// shell's size, whether their ends are one vertex or two at one place) are not counted.
    pub fn open_edges(&self, s: ShellId) -> Vec<EdgeId> {
        let topo = &self.topology;
        let Some(shell) = topo.shells.get(s.index()) else { return Vec::new() };
        let mut uses: BTreeMap<EdgeId, u32> = BTreeMap::new();
        for sf in &shell.faces {
            for e in topo.face_edges(sf.face) {
                *uses.entry(e).or_default() += 1;
            }
        }
        let once: Vec<EdgeId> = uses.into_iter().filter(|&(_, n)| n == 1).map(|(e, _)| e).collect();
        // The shell's size, measured only when some edge bounds one face (rare in valid files).
        let size = std::cell::OnceCell::new();
        let size = || {
            *size.get_or_init(|| {
                let mut b = BBox::EMPTY;
                for sf in &shell.faces {
                    b.union(&face_bbox(&self.geometry, topo, sf.face));
                }
                b.diagonal()
            })
        };
        once.into_iter()
            .filter(|&e| {
                let Some(edge) = topo.edges.get(e.index()) else { return false };
                let degenerate =
                    edge.curve.is_none() || edge_bbox(&self.geometry, topo, e).diagonal() <= DEGENERATE_SHARE * size();
                !degenerate
            })
            .collect()
    }
}
