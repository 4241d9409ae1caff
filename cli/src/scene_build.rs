//! From a meshed model to an export scene: one mesh per part with one primitive per material,
//! one node per placed instance (named instance-else-product), one material per distinct colour
//! and sidedness. Items' own placements are baked into their part's mesh. With several levels of
//! detail, each instance's node is a group holding one child per level, `Name_LOD0..n`, the
//! convention Unity's importer turns into a LOD group.

use crate::part_uv::{is_mirroring, unwrap_part, written_items, ItemUvs, UvReport};
use crate::UvLayout;
use export::{Material, Mesh, Node, Primitive, Scene, Up};
use mesher::{ItemMesh, PartMesh};
use nurbs::{ColourId, Model, PartId, ShapeKind, Transform};
use rayon::prelude::*;
use std::collections::BTreeMap;

/// An item's output vertices per (item vertex, primitive, (u,v) bits), the id first given to
/// each: per item vertex a short list, most recent first, since most vertices have one (u,v) in
/// one primitive and a seam vertex a few. (A `BTreeMap` of the pairs per primitive was 2.5 % of
/// `assembly_parts`' conversion.) One per item, shared by its primitives, so its size follows
/// the item's vertices whatever the number of colours.
#[derive(Default)]
struct Remap {
    /// Per item vertex, its latest entry, or `u32::MAX`.
    head: Vec<u32>,
    /// Primitive, (u,v) bits, output vertex, and the vertex's previous entry (or `u32::MAX`).
    entries: Vec<(usize, [u32; 2], u32, u32)>,
}

impl Remap {
    /// Starts an item of `vertices` vertices (those of the item before are others).
    fn start(&mut self, vertices: usize) {
        self.head.clear();
        self.head.resize(vertices, u32::MAX);
        self.entries.clear();
    }

    /// The output vertex of `(v, uv)` in primitive `prim`: the one given before, else `new`.
    fn id_or(&mut self, v: u32, prim: usize, uv: [u32; 2], new: u32) -> u32 {
        let v = v as usize;
        if v >= self.head.len() {
            self.head.resize(v + 1, u32::MAX);
        }
        let mut e = self.head[v];
        while e != u32::MAX {
            let (p, bits, id, previous) = self.entries[e as usize];
            if p == prim && bits == uv {
                return id;
            }
            e = previous;
        }
        self.entries.push((prim, uv, new, self.head[v]));
        self.head[v] = (self.entries.len() - 1) as u32;
        new
    }
}

/// Column-major 4×4 of a nurbs transform.
fn matrix(t: &Transform) -> [f64; 16] {
    let m = &t.m;
    [
        m[0][0], m[1][0], m[2][0], 0.0, m[0][1], m[1][1], m[2][1], 0.0, m[0][2], m[1][2], m[2][2], 0.0, m[0][3],
        m[1][3], m[2][3], 1.0,
    ]
}

/// The colour of each triangle of an item: the face's, else the shell's, else the solid's, else
/// the tessellated item's.
fn triangle_colours(model: &Model, item: &ItemMesh) -> Vec<Option<ColourId>> {
    let topo = &model.topology;
    let item_colour = match item.kind {
        ShapeKind::Solid(s) => {
            let so = &topo.solids[s.index()];
            topo.shells[so.outer.index()].colour.or(so.colour)
        }
        ShapeKind::Shell(s) => topo.shells[s.index()].colour,
        ShapeKind::Mesh(m) => topo.meshes[m.index()].colour,
        ShapeKind::Face(_) => None,
    };
    if item.mesh.face_of_triangle.is_empty() {
        return vec![item_colour; item.mesh.triangles.len()];
    }
    item.mesh.face_of_triangle.iter().map(|f| topo.faces[f.index()].colour.or(item_colour)).collect()
}

/// The name of an instance: its occurrence's name, else its part's.
pub(crate) fn instance_name(model: &Model, inst: &nurbs::Instance) -> String {
    let part = &model.parts[inst.part.index()];
    match inst.occurrence.map(|o| &model.occurrences[o as usize]) {
        Some(occ) if !occ.name.trim().is_empty() => occ.name.clone(),
        _ => part.name.clone(),
    }
}

/// Builds the scene of a meshed model without UVs: `levels` holds the part meshes of each level
/// of detail, finest first (one level for a plain scene). `up` is the model's up axis.
pub fn build_scene(model: &Model, levels: &[Vec<&PartMesh>], up: Up) -> Scene {
    build_scene_with_uvs(model, levels, up, &|_| None).scene
}

/// A scene built with UV atlases ([`build_scene_with_uvs`]).
#[derive(Clone, Debug)]
pub struct SceneWithUvs {
    /// The scene.
    pub scene: Scene,
    /// Per level and part mesh (in the order given), how its atlas came out.
    pub uv: Vec<Vec<Option<UvReport>>>,
    /// Wall seconds of the atlases, all parts of all levels (they unwrap in parallel).
    pub uv_seconds: f64,
}

/// [`build_scene`] with a UV atlas (TEXCOORD_0) for every part mesh `uv_of` gives options for.
/// A part whose unwrap fails is written without UVs and says why.
pub fn build_scene_with_uvs(
    model: &Model,
    levels: &[Vec<&PartMesh>],
    up: Up,
    uv_of: &(dyn Fn(PartId) -> Option<(uv::UvOptions, UvLayout)> + Sync),
) -> SceneWithUvs {
    let mut scene = Scene::new(model.units.length.si_factor, up);
    let mut materials: BTreeMap<(Option<ColourId>, bool), usize> = BTreeMap::new();
    // Per level, per part, its mesh in the scene.
    let mut part_mesh: Vec<Vec<Option<usize>>> = vec![vec![None; model.parts.len()]; levels.len()];
    let lods = levels.len() > 1;
    // The atlases, every part of every level in parallel.
    // Per job: the (u,v), the report, and the part mesh refined for the atlas when it was.
    type Unwrapped = (Option<ItemUvs>, Option<UvReport>, Option<PartMesh>);
    let jobs: Vec<(usize, usize)> =
        levels.iter().enumerate().flat_map(|(l, pms)| (0..pms.len()).map(move |i| (l, i))).collect();
    // A level that kept its finer level's mesh (`Tessellation::at_most`) shares it in the scene:
    // one mesh, one atlas.
    let alias: Vec<Option<usize>> = jobs
        .iter()
        .map(|&(l, i)| {
            let pm = levels[l][i];
            (l > 0).then(|| levels[l - 1].iter().position(|q| q.part == pm.part && *q == pm)).flatten()
        })
        .collect();
    let t = std::time::Instant::now();
    let unwrap = |(l, i): (usize, usize), refine: bool| -> Unwrapped {
        match uv_of(levels[l][i].part) {
            Some((o, layout)) => {
                let (uvs, report, refined) = unwrap_part(model, levels[l][i], &o, &layout, refine);
                (uvs, Some(report), refined)
            }
            None => (None, None, None),
        }
    };
    let mut unwrapped: Vec<Unwrapped> = jobs
        .par_iter()
        .zip(&alias)
        .map(|(&job, a)| if a.is_none() { unwrap(job, true) } else { (None, None, None) })
        .collect();
    // Triangle counts never grow from one level to the next: a part refined for its atlas
    // (`UvReport::triangles_added`) to more triangles than its finer level writes is unwrapped
    // again unrefined (its tessellation has no more than the finer one's, `Tessellation::at_most`).
    let mut written = vec![0usize; jobs.len()];
    let mut job_of: BTreeMap<(usize, PartId), usize> = BTreeMap::new();
    for (k, &(l, i)) in jobs.iter().enumerate() {
        let pm = levels[l][i];
        job_of.insert((l, pm.part), k);
        let finer = l.checked_sub(1).and_then(|f| job_of.get(&(f, pm.part))).copied();
        written[k] = match alias[k] {
            Some(_) => finer.map_or(pm.triangle_count(), |f| written[f]),
            None => unwrapped[k].2.as_ref().map_or(pm.triangle_count(), PartMesh::triangle_count),
        };
        if finer.is_some_and(|f| written[k] > written[f] && unwrapped[k].2.is_some()) {
            unwrapped[k] = unwrap((l, i), false);
            written[k] = pm.triangle_count();
        }
    }
    let uv_seconds = t.elapsed().as_secs_f64();
    let mut reports: Vec<Vec<Option<UvReport>>> = levels.iter().map(|l| vec![None; l.len()]).collect();
    for ((&(level, i), (uvs, report, refined)), a) in jobs.iter().zip(unwrapped).zip(&alias) {
        let pm = refined.as_ref().unwrap_or(levels[level][i]);
        if let Some(j) = *a {
            part_mesh[level][pm.part.index()] = part_mesh[level - 1][pm.part.index()];
            // The finer level's atlas, done once: no seconds of its own.
            reports[level][i] = reports[level - 1][j].clone().map(|r| UvReport { seconds: 0.0, ..r });
            continue;
        }
        reports[level][i] = report;
        let part = &model.parts[pm.part.index()];
        // Primitives by material, each with its own compacted vertex list: a vertex is one
        // (mesh vertex, (u,v)) pair, so vertices split only where a UV seam runs.
        let mut prims: BTreeMap<usize, Primitive> = BTreeMap::new();
        let mut remap = Remap::default();
        for (w, item) in written_items(model, pm).enumerate() {
            // Vertices of different items are never shared.
            remap.start(item.mesh.positions.len());
            let shape = &part.items[item.item];
            let item_uvs = uvs.as_ref().and_then(|u| u.get(w));
            let colours = triangle_colours(model, item);
            let double_sided = !item.closed;
            let t = &shape.transform;
            // A mirroring placement turns the winding over: the triangles are turned back.
            let mirrored = is_mirroring(t);
            for (ti, tri) in item.mesh.triangles.iter().enumerate() {
                let key = (colours[ti], double_sided);
                let next = materials.len();
                let mi = *materials.entry(key).or_insert(next);
                let prim = prims.entry(mi).or_insert_with(|| {
                    let uvs = item_uvs.map(|_| Vec::new());
                    Primitive { material: mi, uvs, ..Primitive::default() }
                });
                let corner_uvs = item_uvs.and_then(|u| u.get(ti));
                let mut out = [0u32; 3];
                for k in 0..3 {
                    let v = tri[k];
                    let uv = corner_uvs.map_or([0.0f32; 2], |c| c[k]);
                    let n = prim.positions.len() as u32;
                    let id = remap.id_or(v, mi, uv.map(f32::to_bits), n);
                    if id == n {
                        let p = t.apply_point(item.mesh.positions[v as usize]);
                        let nn = t.apply_vector(item.mesh.normals[v as usize]).try_normalize().unwrap_or_default();
                        prim.positions.push(p.to_array());
                        prim.normals.push(nn.to_array());
                        if let Some(u) = prim.uvs.as_mut() {
                            u.push(uv);
                        }
                    }
                    out[k] = id;
                }
                if mirrored {
                    out.swap(1, 2);
                }
                prim.triangles.push(out);
            }
        }
        if prims.is_empty() {
            continue;
        }
        part_mesh[level][pm.part.index()] = Some(scene.meshes.len());
        let name = if lods { format!("{}_LOD{level}", part.name) } else { part.name.clone() };
        scene.meshes.push(Mesh { name, primitives: prims.into_values().collect() });
    }
    // Materials in index order.
    let mut mats: Vec<(usize, (Option<ColourId>, bool))> = materials.into_iter().map(|(k, v)| (v, k)).collect();
    mats.sort_by_key(|m| m.0);
    for (_, (colour, double_sided)) in mats {
        scene.materials.push(match colour {
            Some(c) => {
                let c = model.colour(c);
                let name = if c.name.is_empty() {
                    format!("rgb_{:.3}_{:.3}_{:.3}", c.rgb[0], c.rgb[1], c.rgb[2])
                } else {
                    c.name.clone()
                };
                let name = if double_sided { format!("{name}_double_sided") } else { name };
                Material { name, srgb: c.rgb, alpha: 1.0 - c.transparency.clamp(0.0, 1.0), double_sided }
            }
            None => Material {
                name: if double_sided { "default_double_sided".into() } else { "default".into() },
                double_sided,
                ..Material::default()
            },
        });
    }
    // Nodes: one per placed instance, parents before children (LOD children come between, so
    // each instance's node is looked up).
    let mut node_of: Vec<usize> = Vec::new();
    for inst in model.instances() {
        let name = instance_name(model, &inst);
        let local = inst.occurrence.map_or(export::IDENTITY, |o| matrix(&model.occurrences[o as usize].transform));
        let idx = scene.nodes.len();
        let meshes: Vec<Option<usize>> = part_mesh.iter().map(|l| l[inst.part.index()]).collect();
        if lods {
            scene.nodes.push(Node { name: name.clone(), matrix: local, children: Vec::new(), mesh: None });
            for (level, mesh) in meshes.iter().enumerate() {
                if mesh.is_some() {
                    let child = scene.nodes.len();
                    let lod = Node {
                        name: format!("{name}_LOD{level}"),
                        matrix: export::IDENTITY,
                        children: Vec::new(),
                        mesh: *mesh,
                    };
                    scene.nodes.push(lod);
                    scene.nodes[idx].children.push(child);
                }
            }
        } else {
            scene.nodes.push(Node { name, matrix: local, children: Vec::new(), mesh: meshes[0] });
        }
        node_of.push(idx);
        match inst.parent {
            Some(p) => scene.nodes[node_of[p as usize]].children.push(idx),
            None => scene.roots.push(idx),
        }
    }
    SceneWithUvs { scene, uv: reports, uv_seconds }
}

#[cfg(test)]
mod tests {
    use super::Remap;

    /// A pair keeps the id it was first given, a vertex's other (u,v) or primitive gets its
    /// own, and a new item gives new ids for the same pairs.
    #[test]
    fn a_pair_keeps_its_first_id_within_its_item() -> Result<(), String> {
        let mut r = Remap::default();
        r.start(6);
        // Primitive 1 has a vertex of its own before (5, [1, 2]) comes to it, so a remap that
        // ignored the primitive would give that pair primitive 0's id 0, not 1.
        let ids = [
            r.id_or(5, 0, [1, 2], 0),
            r.id_or(2, 0, [1, 2], 1),
            r.id_or(5, 0, [1, 3], 2),
            r.id_or(3, 1, [0, 0], 0),
            r.id_or(5, 1, [1, 2], 1),
            r.id_or(5, 0, [1, 2], 3),
            r.id_or(5, 0, [1, 3], 3),
            r.id_or(2, 0, [1, 2], 3),
            r.id_or(5, 1, [1, 2], 2),
            r.id_or(9, 0, [0, 0], 4),
        ];
        if ids != [0, 1, 2, 0, 1, 0, 2, 1, 1, 4] {
            return Err(format!("ids {ids:?}"));
        }
        r.start(6);
        let again = [r.id_or(5, 0, [1, 2], 7), r.id_or(2, 0, [1, 2], 8)];
        if again != [7, 8] {
            return Err(format!("after a new item {again:?}"));
        }
        Ok(())
    }
}
