//! Products, shape representations and the assembly tree.
//!
//! - A part is a `PRODUCT_DEFINITION` with its shape (`SHAPE_DEFINITION_REPRESENTATION`), plus
//!   the representations linked to that shape by plain `SHAPE_REPRESENTATION_RELATIONSHIP`s.
//! - `NEXT_ASSEMBLY_USAGE_OCCURRENCE` + `CONTEXT_DEPENDENT_SHAPE_REPRESENTATION` give an
//!   occurrence whose placement comes from `REPRESENTATION_RELATIONSHIP_WITH_TRANSFORMATION`.
//! - A `MAPPED_ITEM` of another product's representation is an occurrence too; of an
//!   unowned representation, its items are inlined with the mapping's transform.
//! - Representations holding geometry that no product reaches become root parts of their own.

use super::units::Units;
use super::{deref, Ctx};
use crate::arena::{Args, Entity, Slot};
use nurbs::{Occurrence, Part, PartId, ShapeItem, ShapeKind, Transform};
use std::collections::{HashMap, HashSet};

/// Shape representation types (those that can hold geometry), by upper-case name.
fn is_geometric_rep_name(n: &str) -> bool {
    n.ends_with("SHAPE_REPRESENTATION")
        && n != "SHAPE_DIMENSION_REPRESENTATION"
        && n != "CONTEXT_DEPENDENT_SHAPE_REPRESENTATION"
}

/// True for a shape representation, simple or complex.
fn is_shape_representation(e: &Entity<'_, '_>) -> bool {
    if e.is_complex() {
        e.parts().any(|(n, _)| is_geometric_rep_name(&n.to_ascii_uppercase()))
    } else {
        is_geometric_rep_name(&e.type_name().to_ascii_uppercase())
    }
}

/// `(name, items, context)` of a representation.
fn rep_args<'r, 'a>(e: &Entity<'r, 'a>) -> Args<'r, 'a> {
    e.part("REPRESENTATION").unwrap_or_else(|| e.args())
}

fn string_arg(a: &Args<'_, '_>, k: usize) -> String {
    a.get(k).and_then(|p| p.string()).unwrap_or_default()
}

struct Graph {
    /// Plain representation relationships, both directions.
    links: HashMap<Slot, Vec<Slot>>,
    /// Representation → the part whose shape it is.
    owner: HashMap<Slot, PartId>,
    /// Representations visited while collecting parts (or mapped into one).
    reached: HashSet<Slot>,
    /// Representations per part (collected through links).
    reps_of: Vec<Vec<Slot>>,
}

pub(crate) fn build(cx: &mut Ctx<'_, '_>, units: &mut Units) {
    let ar = cx.ar;
    let slots = |name: &str| ar.of_type(name).iter().map(|e| e.slot()).collect::<Vec<_>>();
    let mut reps: Vec<Slot> = ar
        .simple_type_counts()
        .map(|(n, _)| n)
        .filter(|n| is_geometric_rep_name(n))
        .flat_map(|n| ar.slots_of_simple_type(n).iter().copied())
        .chain(ar.complex().filter(|e| is_shape_representation(e)).map(|e| e.slot()))
        .collect();
    reps.sort_unstable();
    let mut pds = slots("PRODUCT_DEFINITION");
    pds.extend(slots("PRODUCT_DEFINITION_WITH_ASSOCIATED_DOCUMENTS"));
    pds.sort_unstable();
    let sdrs = slots("SHAPE_DEFINITION_REPRESENTATION");
    let nauos = slots("NEXT_ASSEMBLY_USAGE_OCCURRENCE");
    let cdsrs = slots("CONTEXT_DEPENDENT_SHAPE_REPRESENTATION");
    let mapped_sources: HashSet<Slot> = ar
        .of_type("REPRESENTATION_MAP")
        .iter()
        .filter_map(|e| e.args().get(1).and_then(|p| p.entity()))
        .map(|r| r.slot())
        .collect();
    let mut srrs: Vec<Slot> = slots("SHAPE_REPRESENTATION_RELATIONSHIP");
    srrs.extend(slots("REPRESENTATION_RELATIONSHIP"));
    srrs.sort_unstable();
    srrs.dedup();
    srrs.retain(|&s| !ar.at(s).is("REPRESENTATION_RELATIONSHIP_WITH_TRANSFORMATION"));

    // The model's length unit: that of the first representation with shape items.
    let first_geometric = reps.iter().map(|&s| ar.at(s)).find(|r| {
        rep_args(r)
            .get(1)
            .and_then(|p| p.list())
            .is_some_and(|l| l.iter().any(|p| p.entity().is_some_and(|i| !i.is("AXIS2_PLACEMENT_3D"))))
    });
    let ctx_of = |r: &Entity<'_, '_>| rep_args(r).get(2).and_then(|p| p.entity()).map(|c| c.slot());
    units.model = units.of_context(first_geometric.as_ref().and_then(ctx_of));

    // Parts from product definitions.
    let mut part_of_pd: HashMap<Slot, PartId> = HashMap::new();
    for &s in &pds {
        let e = ar.at(s);
        let a = e.args();
        let mut part = Part { entity: e.id(), ..Part::default() };
        if let Ok(pdf) = deref(a.get(2), "formation") {
            if let Ok(prod) = deref(pdf.args().get(2), "product") {
                let pa = prod.args();
                part.product_id = string_arg(&pa, 0);
                part.name = string_arg(&pa, 1);
                if part.name.is_empty() {
                    part.name = part.product_id.clone();
                }
            }
        }
        part_of_pd.insert(s, PartId::from_index(cx.model.parts.len()));
        cx.model.parts.push(part);
    }

    let mut g = Graph {
        links: HashMap::new(),
        owner: HashMap::new(),
        reached: HashSet::new(),
        reps_of: vec![Vec::new(); cx.model.parts.len()],
    };
    for &s in &sdrs {
        let e = ar.at(s);
        let a = e.args();
        let (Ok(pds_e), Ok(rep)) = (deref(a.get(0), "definition"), deref(a.get(1), "used_representation")) else {
            cx.warn(e, "shape definition with a dangling reference skipped");
            continue;
        };
        let Some(pd) = pds_e.args().get(2).and_then(|p| p.entity()) else { continue };
        if let Some(&part) = part_of_pd.get(&pd.slot()) {
            g.owner.entry(rep.slot()).or_insert(part);
            g.reps_of[part.index()].push(rep.slot());
            if cx.model.parts[part.index()].name.is_empty() {
                cx.model.parts[part.index()].name = string_arg(&rep_args(&rep), 0);
            }
        }
    }
    for &s in &srrs {
        let a = ar.at(s).part("REPRESENTATION_RELATIONSHIP").unwrap_or_else(|| ar.at(s).args());
        if let (Some(r1), Some(r2)) = (a.get(2).and_then(|p| p.entity()), a.get(3).and_then(|p| p.entity())) {
            g.links.entry(r1.slot()).or_default().push(r2.slot());
            g.links.entry(r2.slot()).or_default().push(r1.slot());
        }
    }

    // Collect each part's representations through the plain links.
    for pi in 0..cx.model.parts.len() {
        let part = PartId::from_index(pi);
        let mut stack = g.reps_of[pi].clone();
        let mut seen: HashSet<Slot> = HashSet::new();
        let mut out = Vec::new();
        while let Some(r) = stack.pop() {
            if !seen.insert(r) || g.owner.get(&r).is_some_and(|&o| o != part) {
                continue;
            }
            out.push(r);
            if let Some(l) = g.links.get(&r) {
                stack.extend(l.iter().copied());
            }
        }
        out.sort_unstable();
        g.reps_of[pi] = out;
    }
    for pi in 0..cx.model.parts.len() {
        for r in g.reps_of[pi].clone() {
            add_rep_items(cx, units, &mut g, PartId::from_index(pi), r, Transform::IDENTITY, 0);
        }
    }

    // Occurrences from NAUO + CDSR.
    let mut placed: HashSet<Slot> = HashSet::new();
    for &s in &cdsrs {
        let e = ar.at(s);
        let a = e.args();
        let (Ok(rel), Ok(pds_e)) =
            (deref(a.get(0), "representation_relation"), deref(a.get(1), "represented_product_relation"))
        else {
            cx.warn(e, "context dependent shape representation with a dangling reference skipped");
            continue;
        };
        let Some(nauo) = pds_e.args().get(2).and_then(|p| p.entity()) else { continue };
        let na = nauo.args();
        let parent = na.get(3).and_then(|p| p.entity()).and_then(|p| part_of_pd.get(&p.slot()).copied());
        let child = na.get(4).and_then(|p| p.entity()).and_then(|p| part_of_pd.get(&p.slot()).copied());
        let (Some(parent), Some(child)) = (parent, child) else {
            cx.warn(nauo, "assembly usage whose product definitions are missing skipped");
            continue;
        };
        match relationship_transform(cx, units, &g, &rel, child) {
            Ok(t) => {
                placed.insert(nauo.slot());
                cx.model.occurrences.push(Occurrence {
                    entity: nauo.id(),
                    name: occurrence_name(&na),
                    parent,
                    child,
                    transform: t,
                });
            }
            Err(m) => cx.warn(rel, format!("assembly placement skipped: {m}")),
        }
    }
    // Occurrences made by MAPPED_ITEMs, per (parent, child): a NAUO without a CDSR is placed by one.
    let mut by_mapping: HashMap<(PartId, PartId), usize> = HashMap::new();
    for o in &cx.model.occurrences {
        if ar.get(o.entity.0).is_some_and(|e| e.is("MAPPED_ITEM")) {
            *by_mapping.entry((o.parent, o.child)).or_default() += 1;
        }
    }
    for &s in &nauos {
        if placed.contains(&s) {
            continue;
        }
        let e = ar.at(s);
        let na = e.args();
        let parent = na.get(3).and_then(|p| p.entity()).and_then(|p| part_of_pd.get(&p.slot()).copied());
        let child = na.get(4).and_then(|p| p.entity()).and_then(|p| part_of_pd.get(&p.slot()).copied());
        if let (Some(parent), Some(child)) = (parent, child) {
            // Without a CDSR the child may be placed by a MAPPED_ITEM (then it is already an
            // occurrence), else it sits at the parent's origin.
            let mapped = by_mapping.get_mut(&(parent, child)).filter(|n| **n > 0).map(|n| *n -= 1).is_some();
            if !mapped {
                cx.model.occurrences.push(Occurrence {
                    entity: e.id(),
                    name: occurrence_name(&na),
                    parent,
                    child,
                    transform: Transform::IDENTITY,
                });
            }
        }
    }

    // Representations with geometry that no product reached become parts of their own.
    for &r in &reps {
        if g.reached.contains(&r) || g.owner.contains_key(&r) || mapped_sources.contains(&r) || linked_to_reached(&g, r)
        {
            continue;
        }
        let e = ar.at(r);
        // A representation that only re-lists items already placed (validation properties,
        // shape aspects) adds no geometry.
        let items_known = rep_args(&e).get(1).and_then(|p| p.list()).is_some_and(|l| {
            l.iter().filter_map(|p| p.entity()).any(|i| !matches!(cx.memo[i.slot() as usize], super::Memo::None))
        });
        if items_known {
            continue;
        }
        let part = PartId::from_index(cx.model.parts.len());
        cx.model.parts.push(Part { entity: e.id(), name: string_arg(&rep_args(&e), 0), ..Part::default() });
        add_rep_items(cx, units, &mut g, part, r, Transform::IDENTITY, 0);
        if cx.model.parts[part.index()].items.is_empty() {
            cx.model.parts.pop();
        }
    }

    let children: HashSet<PartId> = cx.model.occurrences.iter().map(|o| o.child).collect();
    cx.model.roots = (0..cx.model.parts.len()).map(PartId::from_index).filter(|p| !children.contains(p)).collect();
}

fn linked_to_reached(g: &Graph, r: Slot) -> bool {
    g.links.get(&r).is_some_and(|l| l.iter().any(|x| g.reached.contains(x) || g.owner.contains_key(x)))
}

fn occurrence_name(na: &Args<'_, '_>) -> String {
    let name = string_arg(na, 1);
    if name.is_empty() {
        string_arg(na, 0)
    } else {
        name
    }
}

/// Sets the current unit scale from a representation's context.
fn enter_context(cx: &mut Ctx<'_, '_>, units: &Units, rep: &Entity<'_, '_>) {
    let u = units.of_context(rep_args(rep).get(2).and_then(|p| p.entity()).map(|c| c.slot()));
    cx.scale = u.length_si / units.model.length_si;
    cx.angle = u.angle_si;
}

/// The child→parent transform of a `REPRESENTATION_RELATIONSHIP_WITH_TRANSFORMATION`.
fn relationship_transform<'r, 'a>(
    cx: &mut Ctx<'r, 'a>,
    units: &Units,
    g: &Graph,
    rel: &Entity<'r, 'a>,
    child: PartId,
) -> Result<Transform, String> {
    let rr = rel.part("REPRESENTATION_RELATIONSHIP").ok_or("not a representation relationship")?;
    let rep1 = deref(rr.get(2), "rep_1")?;
    let rep2 = deref(rr.get(3), "rep_2")?;
    let op = rel.part("REPRESENTATION_RELATIONSHIP_WITH_TRANSFORMATION").ok_or("no transformation")?;
    enter_context(cx, units, &rep2);
    let t_op = deref(op.get(0), "transformation_operator")?;
    // rep_1 is normally the child's representation: the transform maps rep_1 into rep_2.
    let t = if t_op.is("ITEM_DEFINED_TRANSFORMATION") {
        let ta = t_op.args();
        let from = cx.placement(ta.get(2), "transform_item_1")?.to_transform();
        let to = cx.placement(ta.get(3), "transform_item_2")?.to_transform();
        to.then_after(&from.try_inverse().ok_or("singular placement")?)
    } else {
        cx.transform_of(op.get(0), "transformation_operator")?
    };
    let child_reps = &g.reps_of[child.index()];
    if child_reps.contains(&rep2.slot()) && !child_reps.contains(&rep1.slot()) {
        return t.try_inverse().ok_or_else(|| "singular transformation".into());
    }
    Ok(t)
}

/// Adds the shape items of a representation to a part.
fn add_rep_items(
    cx: &mut Ctx<'_, '_>,
    units: &Units,
    g: &mut Graph,
    part: PartId,
    rep: Slot,
    t: Transform,
    depth: u32,
) {
    if depth > 32 {
        return;
    }
    g.reached.insert(rep);
    let ar = cx.ar;
    let re = ar.at(rep);
    let Some(items) = rep_args(&re).get(1).and_then(|p| p.list()) else { return };
    for p in items.iter() {
        enter_context(cx, units, &re);
        let Some(item) = p.entity() else {
            if p.reference().is_some() {
                cx.warn(re, format!("item #{} does not exist", p.reference().unwrap_or(0)));
            }
            continue;
        };
        let push = |cx: &mut Ctx<'_, '_>, kind| {
            cx.model.parts[part.index()].items.push(ShapeItem { kind, transform: t, invisible: false })
        };
        if item.is("MANIFOLD_SOLID_BREP") || item.is("BREP_WITH_VOIDS") || item.is("FACETED_BREP") {
            match cx.solid(item) {
                Ok(s) => push(cx, ShapeKind::Solid(s)),
                Err(m) => cx.warn(item, format!("solid skipped: {m}")),
            }
        } else if item.is("SHELL_BASED_SURFACE_MODEL") || item.is("FACE_BASED_SURFACE_MODEL") {
            let Some(list) = item.args().get(1).and_then(|p| p.list()) else { continue };
            for sp in list.iter() {
                match cx.shell(Some(sp)) {
                    Ok((s, _)) => push(cx, ShapeKind::Shell(s)),
                    Err(m) => cx.warn(item, format!("shell skipped: {m}")),
                }
            }
        } else if item.is("CLOSED_SHELL")
            || item.is("OPEN_SHELL")
            || item.is("ORIENTED_CLOSED_SHELL")
            || item.is("ORIENTED_OPEN_SHELL")
        {
            match cx.shell(Some(p)) {
                Ok((s, _)) => push(cx, ShapeKind::Shell(s)),
                Err(m) => cx.warn(item, format!("shell skipped: {m}")),
            }
        } else if super::tessellated::is_tessellated_item(&item) {
            match cx.tessellated(item) {
                Ok(m) => push(cx, ShapeKind::Mesh(m)),
                Err(m) => cx.warn(item, format!("tessellated item skipped: {m}")),
            }
        } else if item.is("ADVANCED_FACE") || item.is("FACE_SURFACE") {
            match cx.face(item) {
                Ok(f) => push(cx, ShapeKind::Face(f)),
                Err(m) => cx.warn(item, format!("face skipped: {m}")),
            }
        } else if item.is("GEOMETRIC_SET") || item.is("GEOMETRIC_CURVE_SET") {
            // Wireframe sets carry curves and points (not shape for a mesh); surfaces in them
            // become faces bounded by their natural or curve boundaries.
            let Some(list) = item.args().get(1).and_then(|p| p.list()) else { continue };
            for el in list.iter() {
                let Some(se) = el.entity() else { continue };
                if !is_surface_entity(&se) {
                    continue;
                }
                match cx.surface_entity(se).and_then(|s| Ok((s, cx.curve_bounds(se, s)?))) {
                    Ok((s, bounds)) => {
                        let name = se.args().get(0).and_then(|p| p.string()).unwrap_or_default();
                        let faces = &mut cx.model.topology.faces;
                        faces.push(nurbs::Face {
                            entity: se.id(),
                            name,
                            surface: Some(s),
                            same_sense: true,
                            bounds,
                            colour: None,
                        });
                        let f = nurbs::FaceId::from_index(faces.len() - 1);
                        push(cx, ShapeKind::Face(f));
                    }
                    Err(m) => cx.warn(se, format!("surface skipped: {m}")),
                }
            }
        } else if item.is("MAPPED_ITEM") {
            if let Err(m) = mapped_item(cx, units, g, part, &item, t, depth) {
                cx.warn(item, format!("mapped item skipped: {m}"));
            }
        }
    }
}

/// Surface entities that can stand as a face of their own.
fn is_surface_entity(e: &Entity<'_, '_>) -> bool {
    use super::geometry::{BSPLINE_SURFACE_TYPES, SURFACE_TYPES};
    SURFACE_TYPES.iter().chain(BSPLINE_SURFACE_TYPES).any(|t| e.is(t))
}

fn mapped_item<'r, 'a>(
    cx: &mut Ctx<'r, 'a>,
    units: &Units,
    g: &mut Graph,
    part: PartId,
    item: &Entity<'r, 'a>,
    t: Transform,
    depth: u32,
) -> Result<(), String> {
    let a = item.args();
    let map = deref(a.get(1), "mapping_source")?;
    let ma = map.args();
    let origin = cx.transform_of(ma.get(0), "mapping_origin")?;
    let target = cx.transform_of(a.get(2), "mapping_target")?;
    let rep = deref(ma.get(1), "mapped_representation")?;
    let local = target.then_after(&origin.try_inverse().ok_or("singular mapping origin")?);
    let t2 = t.then_after(&local);
    match g.owner.get(&rep.slot()).copied() {
        Some(child) if child != part => {
            let name = a.get(0).and_then(|p| p.string()).unwrap_or_default();
            cx.model.occurrences.push(Occurrence { entity: item.id(), name, parent: part, child, transform: t2 });
        }
        _ => add_rep_items(cx, units, g, part, rep.slot(), t2, depth + 1),
    }
    Ok(())
}
