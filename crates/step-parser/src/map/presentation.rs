//! Colours (`STYLED_ITEM` → … → `COLOUR_RGB` / `DRAUGHTING_PRE_DEFINED_COLOUR`), transparency,
//! `OVER_RIDING_STYLED_ITEM`, presentation layers and invisibility.

use super::{Ctx, Memo};
use crate::arena::Entity;
use nurbs::{Colour, ColourId, Layer, ShapeKind};
use std::collections::{HashMap, HashSet};

/// Nesting limit for walking a style tree.
const MAX_STYLE_DEPTH: u32 = 16;

#[derive(Default)]
struct Found {
    rgb: Option<([f64; 3], String)>,
    transparency: Option<f64>,
}

fn predefined(name: &str) -> Option<[f64; 3]> {
    Some(match name.to_ascii_lowercase().as_str() {
        "red" => [1.0, 0.0, 0.0],
        "green" => [0.0, 1.0, 0.0],
        "blue" => [0.0, 0.0, 1.0],
        "yellow" => [1.0, 1.0, 0.0],
        "magenta" => [1.0, 0.0, 1.0],
        "cyan" => [0.0, 1.0, 1.0],
        "black" => [0.0, 0.0, 0.0],
        "white" => [1.0, 1.0, 1.0],
        _ => return None,
    })
}

/// Walks a style tree for the surface colour and transparency, skipping curve/point/text styles.
fn walk(e: Entity<'_, '_>, depth: u32, found: &mut Found, seen: &mut HashSet<u32>) {
    if depth > MAX_STYLE_DEPTH || !seen.insert(e.slot()) {
        return;
    }
    for skip in [
        "CURVE_STYLE",
        "POINT_STYLE",
        "TEXT_STYLE",
        "SYMBOL_STYLE",
        "SURFACE_STYLE_BOUNDARY",
        "SURFACE_STYLE_PARAMETER_LINE",
        "SURFACE_STYLE_SILHOUETTE",
        "SURFACE_STYLE_SEGMENTATION_CURVE",
        "SURFACE_STYLE_CONTROL_GRID",
    ] {
        if e.is(skip) {
            return;
        }
    }
    if e.is("COLOUR_RGB") {
        let a = e.args();
        let c = [1, 2, 3].map(|k| a.get(k).and_then(|p| p.real()).unwrap_or(0.0).clamp(0.0, 1.0));
        found.rgb.get_or_insert((c, a.get(0).and_then(|p| p.string()).unwrap_or_default()));
        return;
    }
    if e.is("DRAUGHTING_PRE_DEFINED_COLOUR") {
        let name = e.args().get(0).and_then(|p| p.string()).unwrap_or_default();
        if let Some(c) = predefined(&name) {
            found.rgb.get_or_insert((c, name));
        }
        return;
    }
    if e.is("SURFACE_STYLE_TRANSPARENT") {
        if let Some(t) = e.args().get(0).and_then(|p| p.real()) {
            found.transparency.get_or_insert(t.clamp(0.0, 1.0));
        }
        return;
    }
    for (_, args) in e.parts() {
        for p in args.iter() {
            visit_param(p, depth, found, seen);
        }
    }
}

fn visit_param(p: crate::arena::Param<'_, '_>, depth: u32, found: &mut Found, seen: &mut HashSet<u32>) {
    if let Some(e) = p.entity() {
        walk(e, depth + 1, found, seen);
    } else if let Some(l) = p.list() {
        for q in l.iter() {
            visit_param(q, depth + 1, found, seen);
        }
    }
}

pub(crate) fn apply(cx: &mut Ctx<'_, '_>) {
    let ar = cx.ar;
    let mut index: HashMap<(u64, u64, u64, u64), ColourId> = HashMap::new();
    let mut invisible: HashSet<u32> = HashSet::new();
    let mut layer_of: HashMap<u32, usize> = HashMap::new();
    // Styled items first, then overriding ones, so that overrides win.
    let overriding: Vec<_> = ar.of_type("OVER_RIDING_STYLED_ITEM").iter().map(|e| e.slot()).collect();
    let is_override: HashSet<u32> = overriding.iter().copied().collect();
    let styled: Vec<_> =
        ar.of_type("STYLED_ITEM").iter().map(|e| e.slot()).filter(|s| !is_override.contains(s)).collect();
    for e in ar.of_type("PRESENTATION_LAYER_ASSIGNMENT") {
        let a = e.args();
        let name = a.get(0).and_then(|p| p.string()).unwrap_or_default();
        let n = a.get(2).and_then(|p| p.list()).map_or(0, |l| l.len());
        layer_of.insert(e.slot(), cx.model.layers.len());
        cx.model.layers.push(Layer { name, num_items: n, invisible: false });
    }
    for e in ar.of_type("INVISIBILITY") {
        let Some(list) = e.args().get(0).and_then(|p| p.list()) else { continue };
        for p in list.iter() {
            let Some(t) = p.entity() else { continue };
            if let Some(&li) = layer_of.get(&t.slot()) {
                cx.model.layers[li].invisible = true;
                if let Some(items) = t.args().get(2).and_then(|p| p.list()) {
                    invisible.extend(items.iter().filter_map(|p| p.entity()).map(|i| i.slot()));
                }
            } else if t.is("STYLED_ITEM") {
                if let Some(i) = t.args().get(2).and_then(|p| p.entity()) {
                    invisible.insert(i.slot());
                }
            }
        }
    }
    for s in styled.into_iter().chain(overriding) {
        let e = ar.at(s);
        if e.is("ANNOTATION_OCCURRENCE") || e.is("DRAUGHTING_ANNOTATION_OCCURRENCE") {
            continue; // PMI presentation, not the shape's colour
        }
        let Some((_, a)) = super::principal(&e, &["OVER_RIDING_STYLED_ITEM", "STYLED_ITEM"]) else { continue };
        let Some(target) = a.get(2).and_then(|p| p.entity()) else {
            cx.warn(e, "styled item without a target skipped");
            continue;
        };
        let mut found = Found::default();
        if let Some(styles) = a.get(1) {
            visit_param(styles, 0, &mut found, &mut HashSet::new());
        }
        let Some((rgb, name)) = found.rgb else { continue };
        let transparency = found.transparency.unwrap_or(0.0);
        let key = (rgb[0].to_bits(), rgb[1].to_bits(), rgb[2].to_bits(), transparency.to_bits());
        let id = *index.entry(key).or_insert_with(|| {
            cx.model.colours.push(Colour { rgb, transparency, name });
            ColourId::from_index(cx.model.colours.len() - 1)
        });
        assign(cx, target, id, 0);
    }
    if !invisible.is_empty() {
        let topo = &cx.model.topology;
        let hidden_entities: HashSet<nurbs::EntityId> = invisible.iter().map(|&s| ar.at(s).id()).collect();
        for part in &mut cx.model.parts {
            for item in &mut part.items {
                let entity = match item.kind {
                    ShapeKind::Solid(s) => topo.solids[s.index()].entity,
                    ShapeKind::Shell(s) => topo.shells[s.index()].entity,
                    ShapeKind::Mesh(m) => topo.meshes[m.index()].entity,
                    ShapeKind::Face(f) => topo.faces[f.index()].entity,
                };
                if hidden_entities.contains(&entity) {
                    item.invisible = true;
                }
            }
        }
    }
}

/// Gives the colour to the mapped item a styled item points at.
fn assign(cx: &mut Ctx<'_, '_>, target: Entity<'_, '_>, id: ColourId, depth: u32) {
    if depth > 8 {
        return;
    }
    let topo = &mut cx.model.topology;
    match cx.memo[target.slot() as usize] {
        Memo::Solid(i) => topo.solids[i as usize].colour = Some(id),
        Memo::Shell(i) => topo.shells[i as usize].colour = Some(id),
        Memo::Face(i) => topo.faces[i as usize].colour = Some(id),
        Memo::Mesh(i) => topo.meshes[i as usize].colour = Some(id),
        Memo::Surface(i) => {
            // A bare surface placed as a face (GEOMETRIC_SET): colour the faces on it.
            for f in topo.faces.iter_mut().filter(|f| f.bounds.is_empty() && f.surface == Some(nurbs::SurfaceId(i))) {
                f.colour = Some(id);
            }
        }
        _ => {
            // Containers: a surface model's shells, an oriented shell or face, a mapped item's
            // representation items.
            let a = target.args();
            if target.is("SHELL_BASED_SURFACE_MODEL") || target.is("FACE_BASED_SURFACE_MODEL") {
                if let Some(l) = a.get(1).and_then(|p| p.list()) {
                    for p in l.iter().filter_map(|p| p.entity()) {
                        assign(cx, p, id, depth + 1);
                    }
                }
            } else if target.is("ORIENTED_FACE")
                || target.is("ORIENTED_CLOSED_SHELL")
                || target.is("ORIENTED_OPEN_SHELL")
            {
                if let Some(inner) = a.get(2).and_then(|p| p.entity()) {
                    assign(cx, inner, id, depth + 1);
                }
            } else if target.is("MAPPED_ITEM") {
                let rep = a.get(1).and_then(|p| p.entity()).and_then(|m| m.args().get(1).and_then(|p| p.entity()));
                if let Some(items) = rep.and_then(|r| r.args().get(1).and_then(|p| p.list())) {
                    for p in items.iter().filter_map(|p| p.entity()) {
                        assign(cx, p, id, depth + 1);
                    }
                }
            }
        }
    }
}
