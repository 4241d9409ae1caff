//! Mapping the entity arena to the `nurbs` model: units, geometry, topology, the assembly
//! tree and presentation. Every item that cannot be mapped is skipped with a [`Warning`] naming
//! it; the rest of the file is still read.

mod assembly;
pub(crate) mod geometry;
mod presentation;
mod tessellated;
mod topology;
mod units;

use crate::arena::{Arena, Entity, Param};
use crate::error::Warning;
use nurbs::Model;

/// Nesting depth beyond which an item is treated as malformed (cyclic references).
const MAX_DEPTH: u32 = 96;

/// What a record slot has been mapped to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Memo {
    None,
    InProgress,
    Failed,
    Curve(u32),
    Surface(u32),
    Vertex(u32),
    Edge(u32),
    Face(u32),
    Shell(u32),
    Solid(u32),
    Mesh(u32),
}

/// Result of mapping one item; the message becomes a warning on the item that gave up.
pub(crate) type MapResult<T> = Result<T, String>;

pub(crate) struct Ctx<'r, 'a> {
    pub ar: &'r Arena<'a>,
    pub model: Model,
    pub memo: Vec<Memo>,
    pub warnings: Vec<Warning>,
    /// Factor from the current representation's length unit to the model's.
    pub scale: f64,
    /// Radians per plane-angle unit of the current representation.
    pub angle: f64,
    depth: u32,
}

impl<'r, 'a> Ctx<'r, 'a> {
    pub fn warn(&mut self, e: Entity<'_, '_>, message: impl Into<String>) {
        self.warnings.push(Warning {
            entity: e.id(),
            line: e.line(),
            entity_type: entity_type_label(&e),
            message: message.into(),
        });
    }

    /// Runs `f` for slot `s` unless it is already mapped; guards against cycles and deep nesting.
    pub fn memoized(
        &mut self,
        e: Entity<'r, 'a>,
        f: impl FnOnce(&mut Self, Entity<'r, 'a>) -> MapResult<Memo>,
    ) -> MapResult<Memo> {
        let s = e.slot() as usize;
        match self.memo[s] {
            Memo::None => {}
            Memo::InProgress => return Err(format!("{} refers to itself", e.id())),
            Memo::Failed => return Err(format!("{} could not be read", e.id())),
            m => return Ok(m),
        }
        if self.depth > MAX_DEPTH {
            return Err("nested too deeply".into());
        }
        self.memo[s] = Memo::InProgress;
        self.depth += 1;
        let r = f(self, e);
        self.depth -= 1;
        self.memo[s] = match &r {
            Ok(m) => *m,
            Err(_) => Memo::Failed,
        };
        r
    }
}

/// Type label for messages: the simple name, or the parts joined by '+'.
pub(crate) fn entity_type_label(e: &Entity<'_, '_>) -> String {
    if e.is_complex() {
        e.parts().map(|(n, _)| n).collect::<Vec<_>>().join("+")
    } else {
        e.type_name().to_string()
    }
}

/// An entity's attributes in ISO order, attribute 0 being the name. For a complex instance they
/// are those of its principal part, whose own list lacks the name (that lives in the
/// `REPRESENTATION_ITEM` part), so indices shift by one.
#[derive(Clone, Copy)]
pub(crate) struct Attrs<'r, 'a> {
    args: crate::arena::Args<'r, 'a>,
    shift: bool,
}

impl<'r, 'a> Attrs<'r, 'a> {
    pub fn get(&self, k: usize) -> Option<Param<'r, 'a>> {
        if self.shift {
            k.checked_sub(1).and_then(|k| self.args.get(k))
        } else {
            self.args.get(k)
        }
    }
}

/// The principal type of an entity among `types` (its simple type, or the first matching part of
/// a complex instance), as spelled in `types`, with its attributes. A simple instance of a type
/// not in `types` gives its own name (for the error message).
pub(crate) fn principal<'r, 'a, 't>(e: &Entity<'r, 'a>, types: &[&'t str]) -> Option<(&'t str, Attrs<'r, 'a>)>
where
    'a: 't,
{
    let known = |n: &str| types.iter().copied().find(|t| t.eq_ignore_ascii_case(n));
    if e.is_complex() {
        e.parts().find_map(|(n, a)| known(n).map(|t| (t, Attrs { args: a, shift: true })))
    } else {
        let t = e.type_name();
        Some((known(t).unwrap_or(t), Attrs { args: e.args(), shift: false }))
    }
}

/// Follows a reference parameter.
pub(crate) fn deref<'r, 'a>(p: Option<Param<'r, 'a>>, what: &str) -> MapResult<Entity<'r, 'a>> {
    let p = p.ok_or_else(|| format!("missing {what}"))?;
    match p.reference() {
        Some(id) => p.entity().ok_or_else(|| format!("{what} refers to #{id}, which does not exist")),
        None => Err(format!("{what} is not a reference")),
    }
}

/// Reads a real parameter.
pub(crate) fn real(p: Option<Param<'_, '_>>, what: &str) -> MapResult<f64> {
    let v = p.and_then(|p| p.real()).ok_or_else(|| format!("{what} is not a number"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{what} is not finite"))
    }
}

/// Builds the model from the arena.
pub(crate) fn map_model(ar: &Arena<'_>, header: nurbs::Header) -> (Model, Vec<Warning>) {
    let mut cx = Ctx {
        ar,
        model: Model { header, ..Model::default() },
        memo: vec![Memo::None; ar.len()],
        warnings: Vec::new(),
        scale: 1.0,
        angle: 1.0,
        depth: 0,
    };
    let mut units = units::Units::collect(&mut cx);
    assembly::build(&mut cx, &mut units);
    cx.model.units = units.model_units();
    presentation::apply(&mut cx);
    warn_open_shells(&mut cx);
    (cx.model, cx.warnings)
}

/// A warning for each `CLOSED_SHELL` whose faces leave edges bounding one face only: its mesh
/// will have holes there, and the report's watertight count will say so. A shell the reader
/// already warned about, or one of whose faces it did (a face or a bound skipped), is left to
/// that warning: the hole may be the reader's.
fn warn_open_shells(cx: &mut Ctx<'_, '_>) {
    let warned: std::collections::BTreeSet<u64> = cx.warnings.iter().map(|w| w.entity.0).collect();
    let (model, topo) = (&cx.model, &cx.model.topology);
    let warned_about = |s: &nurbs::Shell| {
        warned.contains(&s.entity.0) || s.faces.iter().any(|f| warned.contains(&topo.faces[f.face.index()].entity.0))
    };
    // (shell entity, message), found before any is warned about.
    let open: Vec<(u64, String)> = topo
        .shells
        .iter()
        .enumerate()
        .filter(|(_, shell)| shell.is_closed && !warned_about(shell))
        .filter_map(|(i, shell)| {
            let open = model.open_edges(nurbs::ShellId::from_index(i));
            let edge = topo.edges[open.first()?.index()].entity;
            let message = format!(
                "declared closed, but {} of its edges bound one face only (the first {edge}): its mesh cannot be \
                 watertight",
                open.len()
            );
            Some((shell.entity.0, message))
        })
        .collect();
    for (entity, message) in open {
        if let Some(e) = cx.ar.get(entity) {
            cx.warn(e, message);
        }
    }
}
