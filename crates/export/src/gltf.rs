//! glTF 2.0 and GLB, through gltf-json: +Y up, metres, one buffer, one buffer view per accessor,
//! u16 indices where they fit, accessor bounds on positions, targets on every view.

use crate::frame::OutputFrame;
use crate::scene::{srgb_to_linear, Scene, IDENTITY};
use crate::ExportError;
use gltf_json as json;
use json::validation::{Checked::Valid, USize64};
use std::collections::BTreeMap;

/// Bytes of the binary buffer with the views already cut from it.
struct Bin {
    data: Vec<u8>,
}

impl Bin {
    fn view(
        &mut self,
        root: &mut json::Root,
        bytes: &[u8],
        target: json::buffer::Target,
    ) -> json::Index<json::buffer::View> {
        while self.data.len() % 4 != 0 {
            self.data.push(0);
        }
        let offset = self.data.len();
        self.data.extend_from_slice(bytes);
        root.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64(bytes.len() as u64),
            byte_offset: Some(USize64(offset as u64)),
            byte_stride: None,
            name: None,
            target: Some(Valid(target)),
            extensions: None,
            extras: Default::default(),
        })
    }
}

#[allow(clippy::too_many_arguments)]
fn accessor(
    root: &mut json::Root,
    view: json::Index<json::buffer::View>,
    count: usize,
    component: json::accessor::ComponentType,
    type_: json::accessor::Type,
    min: Option<json::Value>,
    max: Option<json::Value>,
) -> json::Index<json::Accessor> {
    root.push(json::Accessor {
        buffer_view: Some(view),
        byte_offset: None,
        count: USize64(count as u64),
        component_type: Valid(json::accessor::GenericComponentType(component)),
        extensions: None,
        extras: Default::default(),
        type_: Valid(type_),
        min,
        max,
        name: None,
        normalized: false,
        sparse: None,
    })
}

/// The glTF document and its binary buffer. `uri` names the buffer file for a `.gltf`; `None`
/// leaves it to a GLB's BIN chunk.
fn build(scene: &Scene, uri: Option<String>) -> Result<(json::Root, Vec<u8>), ExportError> {
    scene.validate()?;
    let frame = OutputFrame::new(scene.unit_in_metres, scene.up, 1.0);
    let mut root = json::Root {
        asset: json::Asset { generator: Some(scene.generator.clone()), version: "2.0".into(), ..Default::default() },
        ..Default::default()
    };
    let mut bin = Bin { data: Vec::new() };
    // Materials in first-use order; unused ones are not written.
    let mut material_index: BTreeMap<usize, json::Index<json::Material>> = BTreeMap::new();
    let mut mesh_index: Vec<Option<json::Index<json::Mesh>>> = vec![None; scene.meshes.len()];
    for (mi, mesh) in scene.meshes.iter().enumerate() {
        let mut primitives = Vec::new();
        for p in &mesh.primitives {
            if p.triangles.is_empty() {
                continue;
            }
            let material = match material_index.get(&p.material) {
                Some(m) => *m,
                None => {
                    let m = &scene.materials[p.material];
                    let lin = m.srgb.map(|c| srgb_to_linear(c) as f32);
                    let alpha = m.alpha.clamp(0.0, 1.0) as f32;
                    let idx = root.push(json::Material {
                        name: Some(m.name.clone()),
                        alpha_mode: Valid(if alpha < 1.0 {
                            json::material::AlphaMode::Blend
                        } else {
                            json::material::AlphaMode::Opaque
                        }),
                        double_sided: m.double_sided,
                        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
                            base_color_factor: json::material::PbrBaseColorFactor([lin[0], lin[1], lin[2], alpha]),
                            metallic_factor: json::material::StrengthFactor(0.0),
                            roughness_factor: json::material::StrengthFactor(0.5),
                            ..Default::default()
                        },
                        ..Default::default()
                    });
                    material_index.insert(p.material, idx);
                    idx
                }
            };
            let mut pos = Vec::with_capacity(p.positions.len() * 12);
            let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
            for q in &p.positions {
                let q = frame.point(*q).map(|x| x as f32);
                for k in 0..3 {
                    lo[k] = lo[k].min(q[k]);
                    hi[k] = hi[k].max(q[k]);
                    pos.extend_from_slice(&q[k].to_le_bytes());
                }
            }
            let mut nor = Vec::with_capacity(p.normals.len() * 12);
            for n in &p.normals {
                let r = frame.rotate(*n);
                let l = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
                let r = if l > 0.0 && l.is_finite() { r.map(|x| (x / l) as f32) } else { [0.0, 1.0, 0.0] };
                // Renormalise in f32 so that the validator's unit-length check holds.
                let l32 = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
                for x in r {
                    nor.extend_from_slice(&(x / l32).to_le_bytes());
                }
            }
            let n = p.positions.len();
            let vp = bin.view(&mut root, &pos, json::buffer::Target::ArrayBuffer);
            let vn = bin.view(&mut root, &nor, json::buffer::Target::ArrayBuffer);
            let ap = accessor(
                &mut root,
                vp,
                n,
                json::accessor::ComponentType::F32,
                json::accessor::Type::Vec3,
                Some(json::Value::from(lo.to_vec())),
                Some(json::Value::from(hi.to_vec())),
            );
            let an =
                accessor(&mut root, vn, n, json::accessor::ComponentType::F32, json::accessor::Type::Vec3, None, None);
            let mut attributes = BTreeMap::new();
            attributes.insert(Valid(json::mesh::Semantic::Positions), ap);
            attributes.insert(Valid(json::mesh::Semantic::Normals), an);
            if let Some(uvs) = &p.uvs {
                let mut b = Vec::with_capacity(uvs.len() * 8);
                for uv in uvs {
                    b.extend_from_slice(&uv[0].to_le_bytes());
                    b.extend_from_slice(&uv[1].to_le_bytes());
                }
                let vu = bin.view(&mut root, &b, json::buffer::Target::ArrayBuffer);
                let au = accessor(
                    &mut root,
                    vu,
                    n,
                    json::accessor::ComponentType::F32,
                    json::accessor::Type::Vec2,
                    None,
                    None,
                );
                attributes.insert(Valid(json::mesh::Semantic::TexCoords(0)), au);
            }
            // u16 indices when every index fits below the primitive-restart value 65535.
            let small = n < 65535;
            let mut idx = Vec::with_capacity(p.triangles.len() * if small { 6 } else { 12 });
            for t in &p.triangles {
                for &i in t {
                    if small {
                        idx.extend_from_slice(&(i as u16).to_le_bytes());
                    } else {
                        idx.extend_from_slice(&i.to_le_bytes());
                    }
                }
            }
            let vi = bin.view(&mut root, &idx, json::buffer::Target::ElementArrayBuffer);
            let component = if small { json::accessor::ComponentType::U16 } else { json::accessor::ComponentType::U32 };
            let ai =
                accessor(&mut root, vi, p.triangles.len() * 3, component, json::accessor::Type::Scalar, None, None);
            primitives.push(json::mesh::Primitive {
                attributes,
                extensions: None,
                extras: Default::default(),
                indices: Some(ai),
                material: Some(material),
                mode: Valid(json::mesh::Mode::Triangles),
                targets: None,
            });
        }
        if !primitives.is_empty() {
            mesh_index[mi] = Some(root.push(json::Mesh {
                extensions: None,
                extras: Default::default(),
                name: Some(mesh.name.clone()),
                primitives,
                weights: None,
            }));
        }
    }
    for n in &scene.nodes {
        let m = frame.matrix(&n.matrix);
        let matrix = if m == IDENTITY { None } else { Some(m.map(|x| x as f32)) };
        root.push(json::Node {
            camera: None,
            children: if n.children.is_empty() {
                None
            } else {
                Some(n.children.iter().map(|&c| json::Index::new(c as u32)).collect())
            },
            extensions: None,
            extras: Default::default(),
            matrix,
            mesh: n.mesh.and_then(|m| mesh_index[m]),
            name: Some(n.name.clone()),
            rotation: None,
            scale: None,
            translation: None,
            skin: None,
            weights: None,
        });
    }
    let sc = root.push(json::Scene {
        extensions: None,
        extras: Default::default(),
        name: None,
        nodes: scene.roots.iter().map(|&r| json::Index::new(r as u32)).collect(),
    });
    root.scene = Some(sc);
    while bin.data.len() % 4 != 0 {
        bin.data.push(0);
    }
    if !bin.data.is_empty() {
        root.push(json::Buffer {
            byte_length: USize64(bin.data.len() as u64),
            name: None,
            uri,
            extensions: None,
            extras: Default::default(),
        });
    }
    Ok((root, bin.data))
}

/// The scene as a GLB (binary glTF): header, JSON chunk, BIN chunk.
pub fn to_glb(scene: &Scene) -> Result<Vec<u8>, ExportError> {
    let (root, bin) = build(scene, None)?;
    let mut js = root.to_vec()?;
    while js.len() % 4 != 0 {
        js.push(b' ');
    }
    let total = 12 + 8 + js.len() + if bin.is_empty() { 0 } else { 8 + bin.len() };
    let total32 = u32::try_from(total).map_err(|_| ExportError::TooLarge(format!("{total} bytes in a GLB")))?;
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&total32.to_le_bytes());
    out.extend_from_slice(&(js.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&js);
    if !bin.is_empty() {
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&bin);
    }
    Ok(out)
}

/// The scene as `.gltf` JSON (pretty-printed) referring to `bin_name`, and that buffer's bytes.
pub fn to_gltf(scene: &Scene, bin_name: &str) -> Result<(Vec<u8>, Vec<u8>), ExportError> {
    let (root, bin) = build(scene, Some(bin_name.to_string()))?;
    Ok((root.to_vec_pretty()?, bin))
}
