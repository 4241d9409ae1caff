//! End-to-end tests across the cadto3d crates, on generated fixtures (`CADTO3D_FIXTURES`) and on
//! the real corpus (`CADTO3D_CORPUS`). Tests skip, saying so, when a folder is absent.
#![deny(missing_docs)]
#![forbid(unsafe_code)]

use std::path::PathBuf;

/// The corpus folder, if `CADTO3D_CORPUS` names one that exists.
pub fn corpus_dir() -> Option<PathBuf> {
    std::env::var_os("CADTO3D_CORPUS").map(PathBuf::from).filter(|p| p.is_dir())
}

/// The generated fixtures folder, if `CADTO3D_FIXTURES` names one that exists.
pub fn fixtures_dir() -> Option<PathBuf> {
    std::env::var_os("CADTO3D_FIXTURES").map(PathBuf::from).filter(|p| p.is_dir())
}

/// Removes `--name VALUE` from the arguments of a diagnostic example and parses the value;
/// `None` when the option is absent.
pub fn take_option<T: std::str::FromStr>(args: &mut Vec<String>, name: &str) -> Result<Option<T>, String>
where
    T::Err: std::fmt::Display,
{
    let Some(i) = args.iter().position(|a| a == name) else { return Ok(None) };
    let value = args.get(i + 1).ok_or(format!("{name} needs a value"))?.parse().map_err(|e| format!("{name}: {e}"))?;
    args.drain(i..i + 2);
    Ok(Some(value))
}

/// A corpus file, or `None` after saying why the test skips (no corpus, or the file absent).
pub fn corpus_file(name: &str) -> Option<PathBuf> {
    let Some(dir) = corpus_dir() else {
        eprintln!("skipped: CADTO3D_CORPUS is not set");
        return None;
    };
    existing(dir.join(name))
}

/// A corpus file read and meshed at an absolute chord in millimetres (the default angle), or
/// `None` when it is absent (see [`corpus_file`]).
pub fn mesh_corpus_file(
    name: &str,
    chord_mm: f64,
) -> Result<Option<(nurbs::Model, mesher::ModelMesh)>, Box<dyn std::error::Error>> {
    let Some(path) = corpus_file(name) else { return Ok(None) };
    let model = step_parser::read(&std::fs::read(path)?)?.model;
    let mm = 1e-3 / model.units.length.si_factor;
    let opts = mesher::MeshOptions { chord: mesher::Chord::Absolute(chord_mm * mm), ..mesher::MeshOptions::default() };
    let mesh = mesher::mesh_model(&model, &opts)?;
    Ok(Some((model, mesh)))
}

/// Triangles of a model's mesh on the faces `keep` picks by entity id, and of those the ones
/// folded over the surface: the flat normal against the written normal (the exact surface
/// normal, averaged across tangent edges) at one of its corners.
pub fn folded_triangles(model: &nurbs::Model, mesh: &mesher::ModelMesh, keep: &dyn Fn(u64) -> bool) -> (usize, usize) {
    folded_triangles_at(model, mesh, keep, &|p| p)
}

/// [`folded_triangles`] with the flat normals taken from the positions as a GLB stores them:
/// in metres, rounded to f32. A triangle thinner than a few f32 ulps of its coordinates is
/// turned over or not by that rounding. The positions are rounded in the part's own frame, as
/// the exporter writes a mesh (instances place it by node transforms; the Z-up to Y-up turn
/// only swaps axes).
pub fn folded_triangles_in_f32(
    model: &nurbs::Model,
    mesh: &mesher::ModelMesh,
    keep: &dyn Fn(u64) -> bool,
) -> (usize, usize) {
    let metres = model.units.length.si_factor;
    let round = |x: f64| f64::from((x * metres) as f32);
    folded_triangles_at(model, mesh, keep, &|p| nurbs::Vec3::new(round(p.x), round(p.y), round(p.z)))
}

fn folded_triangles_at(
    model: &nurbs::Model,
    mesh: &mesher::ModelMesh,
    keep: &dyn Fn(u64) -> bool,
    stored: &dyn Fn(nurbs::Vec3) -> nurbs::Vec3,
) -> (usize, usize) {
    let (mut triangles, mut folded) = (0usize, 0usize);
    for_each_fold(model, mesh, stored, &mut |entity, is_folded| {
        if keep(entity) {
            triangles += 1;
            folded += usize::from(is_folded);
        }
    });
    (folded, triangles)
}

/// Folded and all triangles by face entity id.
pub type FoldsByFace = std::collections::BTreeMap<u64, (usize, usize)>;

/// [`folded_triangles`] of every face at once.
pub fn folded_triangles_by_face(model: &nurbs::Model, mesh: &mesher::ModelMesh) -> FoldsByFace {
    let mut by_face = FoldsByFace::new();
    for_each_fold(model, mesh, &|p| p, &mut |entity, is_folded| {
        let e: &mut (usize, usize) = by_face.entry(entity).or_default();
        e.0 += usize::from(is_folded);
        e.1 += 1;
    });
    by_face
}

/// Calls `visit` with every triangle's face entity and whether it is folded (see
/// [`folded_triangles`]), its flat normal taken from the `stored` positions.
fn for_each_fold(
    model: &nurbs::Model,
    mesh: &mesher::ModelMesh,
    stored: &dyn Fn(nurbs::Vec3) -> nurbs::Vec3,
    visit: &mut dyn FnMut(u64, bool),
) {
    for item in mesh.parts.iter().flat_map(|p| &p.items) {
        let sm = &item.mesh;
        for (t, f) in sm.triangles.iter().zip(&sm.face_of_triangle) {
            let [a, b, c] = t.map(|i| stored(sm.positions[i as usize]));
            let flat = (b - a).cross(c - a);
            let folded = t.iter().any(|&i| flat.dot(sm.normals[i as usize]) < 0.0);
            visit(model.topology.faces[f.index()].entity.0, folded);
        }
    }
}

/// A generated fixture, or `None` after saying why the test skips.
pub fn fixture_file(name: &str) -> Option<PathBuf> {
    let Some(dir) = fixtures_dir() else {
        eprintln!("skipped: CADTO3D_FIXTURES is not set");
        return None;
    };
    existing(dir.join(name))
}

fn existing(path: PathBuf) -> Option<PathBuf> {
    if path.is_file() {
        Some(path)
    } else {
        eprintln!("skipped: {} is missing", path.display());
        None
    }
}

/// The Khronos validator (`gltf-validate` on PATH, from ../shared/tools), if installed.
pub fn gltf_validator() -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path).map(|d| d.join("gltf-validate")).find(|p| p.is_file())
}

/// The validator's summary line for a glTF file (it contains `errors=0 warnings=0` when clean).
pub fn validate_gltf(validator: &std::path::Path, file: &std::path::Path) -> std::io::Result<String> {
    let run = std::process::Command::new(validator).arg("--summary").arg(file).output()?;
    Ok(String::from_utf8_lossy(&run.stdout).into_owned())
}

/// STEP files in a folder, sorted.
pub fn step_files(dir: &std::path::Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| {
                    p.extension()
                        .and_then(|e| e.to_str())
                        .is_some_and(|e| matches!(e.to_ascii_lowercase().as_str(), "stp" | "step" | "p21"))
                })
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// Faces, shells and solids of a read model, counted per placed instance.
pub fn totals(m: &nurbs::Model) -> (usize, usize, usize) {
    let mut t = (0, 0, 0);
    for (i, n) in m.instance_counts().into_iter().enumerate() {
        let s = m.part_stats(nurbs::PartId::from_index(i));
        let n = n as usize;
        t.0 += s.faces * n;
        t.1 += s.shells * n;
        t.2 += s.solids * n;
    }
    t
}

/// Closure and orientation of a triangle mesh: edges not used by exactly two triangles, edges
/// used twice in the same direction, and the signed enclosed volume (positive for outward
/// normals). A closed, consistently oriented 2-manifold has `(0, 0, v > 0)`.
pub fn closure(positions: &[nurbs::Vec3], triangles: &[[u32; 3]]) -> (usize, usize, f64) {
    let mut count: std::collections::HashMap<(u32, u32), (usize, i32)> = std::collections::HashMap::new();
    let mut volume = 0.0;
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let e = count.entry((a.min(b), a.max(b))).or_default();
            e.0 += 1;
            e.1 += if a < b { 1 } else { -1 };
        }
        let [p, q, r] = t.map(|i| positions[i as usize]);
        volume += p.dot(q.cross(r)) / 6.0;
    }
    let open = count.values().filter(|c| c.0 != 2).count();
    let misoriented = count.values().filter(|c| c.0 == 2 && c.1 != 0).count();
    (open, misoriented, volume)
}

/// Edges that are not used by exactly two triangles once the vertices are welded by position
/// rounded to f32 (what a GLB stores and an importer welds), leaving out triangles that collapse
/// in that weld (two corners within f32 rounding). Welded by identity a shell can be closed while
/// two of its sheets meet at one place in space (a face refined onto its own boundary), which
/// importers and manifold checks see as non-manifold.
pub fn closure_by_position(positions: &[nurbs::Vec3], triangles: &[[u32; 3]]) -> usize {
    let mut id: std::collections::HashMap<[u32; 3], u32> = std::collections::HashMap::new();
    let welded: Vec<u32> = positions
        .iter()
        .map(|p| {
            let next = id.len() as u32;
            *id.entry([p.x as f32, p.y as f32, p.z as f32].map(f32::to_bits)).or_insert(next)
        })
        .collect();
    let mut count: std::collections::HashMap<(u32, u32), usize> = std::collections::HashMap::new();
    for t in triangles {
        let w = t.map(|i| welded[i as usize]);
        if w[0] == w[1] || w[1] == w[2] || w[0] == w[2] {
            continue;
        }
        for k in 0..3 {
            let (a, b) = (w[k], w[(k + 1) % 3]);
            *count.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    count.values().filter(|&&c| c != 2).count()
}

/// Per triangle its chart in a written atlas: connected components through corners at the same
/// (u,v), to within 1e-7 (a ten-thousandth of a texel at 1024²; f32 rounding and an unwrap's
/// nudges of degenerate triangles move corners by less). Charts are kept at least a gutter
/// apart, so corners that close are in one chart.
pub fn uv_charts(triangles: &[[u32; 3]], corner_uvs: &[[[f64; 2]; 3]]) -> Vec<u32> {
    const SNAP: f64 = 1e-7;
    let mut corner_id: std::collections::HashMap<[i64; 2], usize> = std::collections::HashMap::new();
    let mut parent: Vec<usize> = Vec::new();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    let mut first: Vec<usize> = Vec::with_capacity(triangles.len());
    for uv in corner_uvs.iter().take(triangles.len()) {
        let ids: Vec<usize> = (0..3)
            .map(|k| {
                let next = parent.len();
                let id = *corner_id.entry(uv[k].map(|x| (x / SNAP).round() as i64)).or_insert(next);
                if id == next {
                    parent.push(next);
                }
                id
            })
            .collect();
        let a = find(&mut parent, ids[0]);
        for &v in &ids[1..] {
            let b = find(&mut parent, v);
            parent[b] = a;
        }
        first.push(ids[0]);
    }
    let mut id = std::collections::BTreeMap::new();
    first
        .into_iter()
        .map(|c| {
            let r = find(&mut parent, c);
            let next = id.len() as u32;
            *id.entry(r).or_insert(next)
        })
        .collect()
}

/// A written mesh's atlas: its primitives' positions, triangles and per-corner (u,v), merged
/// (a part's atlas spans all its primitives); `None` when a primitive has no UVs.
#[allow(clippy::type_complexity)]
pub fn mesh_atlas(mesh: &export::Mesh) -> Option<(Vec<[f64; 3]>, Vec<[u32; 3]>, Vec<[[f64; 2]; 3]>)> {
    let (mut positions, mut tris, mut corner_uvs) = (Vec::new(), Vec::new(), Vec::new());
    for p in &mesh.primitives {
        let uvs = p.uvs.as_ref()?;
        let base = positions.len() as u32;
        positions.extend(p.positions.iter().copied());
        for t in &p.triangles {
            corner_uvs.push(t.map(|i| uvs[i as usize].map(f64::from)));
            tris.push(t.map(|i| i + base));
        }
    }
    Some((positions, tris, corner_uvs))
}

/// A STEP file of one part, `part`, in millimetres and radians: `data` holds its geometry (ids
/// below #900) and `items` the shape representation's items (`"#26"`).
pub fn one_part_step(data: &str, items: &str) -> Vec<u8> {
    format!(
        "ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION((''),'2;1');\n\
FILE_NAME('part.stp','2026-12-17T00:00:00',(''),(''),'','','');\nFILE_SCHEMA(('AUTOMOTIVE_DESIGN'));\nENDSEC;\nDATA;\n\
#900=(GEOMETRIC_REPRESENTATION_CONTEXT(3) GLOBAL_UNIT_ASSIGNED_CONTEXT((#901,#902)) REPRESENTATION_CONTEXT('',''));\n\
#901=(LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT(.MILLI.,.METRE.));\n\
#902=(NAMED_UNIT(*) PLANE_ANGLE_UNIT() SI_UNIT($,.RADIAN.));\n\
{data}\
#910=PRODUCT('part','part','',(#911));\n#911=PRODUCT_CONTEXT('',#912,'mechanical');\n\
#912=APPLICATION_CONTEXT('design');\n#913=PRODUCT_DEFINITION_FORMATION('','',#910);\n\
#914=PRODUCT_DEFINITION('design','',#913,#915);\n#915=PRODUCT_DEFINITION_CONTEXT('part definition',#912,'design');\n\
#916=PRODUCT_DEFINITION_SHAPE('','',#914);\n#917=SHAPE_DEFINITION_REPRESENTATION(#916,#918);\n\
#918=SHAPE_REPRESENTATION('part',({items}),#900);\nENDSEC;\nEND-ISO-10303-21;\n"
    )
    .into_bytes()
}

/// A STEP file of one part, a solid ball: one spherical face of radius `radius` (a STEP real,
/// `"10."`) about the origin, bounded by a vertex loop at its south pole.
pub fn ball_step(radius: &str) -> Vec<u8> {
    let data = format!(
        "#1=CARTESIAN_POINT('',(0.,0.,0.));\n#2=DIRECTION('',(0.,0.,1.));\n#3=AXIS2_PLACEMENT_3D('',#1,#2,$);\n\
#4=SPHERICAL_SURFACE('',#3,{radius});\n#5=CARTESIAN_POINT('',(0.,0.,-{radius}));\n#6=VERTEX_POINT('',#5);\n\
#7=VERTEX_LOOP('',#6);\n#8=FACE_BOUND('',#7,.T.);\n#9=ADVANCED_FACE('',(#8),#4,.T.);\n\
#10=CLOSED_SHELL('',(#9));\n#11=MANIFOLD_SOLID_BREP('',#10);\n"
    );
    one_part_step(&data, "#11")
}

/// The summed area of triangles over `positions`.
pub fn mesh_area(positions: &[nurbs::Vec3], triangles: &[[u32; 3]]) -> f64 {
    triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| positions[i as usize]);
            (b - a).cross(c - a).length() / 2.0
        })
        .sum()
}
