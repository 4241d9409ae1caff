//! Wavefront OBJ with an MTL library: one object per placed mesh in world coordinates (OBJ has no
//! instancing), positions in the output unit, +Y up, normals, and one `usemtl` per primitive.

use crate::frame::OutputFrame;
use crate::scene::Scene;
use crate::stl::{apply, mirrors, placements};
use crate::ExportError;
use std::fmt::Write;

/// The scene as OBJ text referring to `mtl_name`, and the MTL text.
pub fn to_obj(scene: &Scene, mtl_name: &str, out_unit_in_metres: f64) -> Result<(String, String), ExportError> {
    scene.validate()?;
    let frame = OutputFrame::new(scene.unit_in_metres, scene.up, out_unit_in_metres);
    let mut obj = String::new();
    let mut mtl = String::new();
    let _ = writeln!(obj, "# {}\nmtllib {mtl_name}", scene.generator);
    for (i, m) in scene.materials.iter().enumerate() {
        let _ = writeln!(
            mtl,
            "newmtl m{i}_{}\nKd {:.6} {:.6} {:.6}\nd {:.6}\nillum 2\n",
            sanitize(&m.name),
            m.srgb[0],
            m.srgb[1],
            m.srgb[2],
            m.alpha
        );
    }
    let mut base = 1usize;
    for (k, (mi, world)) in placements(scene).into_iter().enumerate() {
        let mesh = &scene.meshes[mi];
        let _ = writeln!(obj, "o {}_{k}", sanitize(&mesh.name));
        for p in &mesh.primitives {
            for q in &p.positions {
                let w = frame.point(apply(&world, *q));
                let _ = writeln!(obj, "v {} {} {}", w[0] as f32, w[1] as f32, w[2] as f32);
            }
            for n in &p.normals {
                let r = [
                    world[0] * n[0] + world[4] * n[1] + world[8] * n[2],
                    world[1] * n[0] + world[5] * n[1] + world[9] * n[2],
                    world[2] * n[0] + world[6] * n[1] + world[10] * n[2],
                ];
                let r = frame.rotate(r);
                let l = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
                let r = if l > 0.0 { r.map(|x| x / l) } else { [0.0, 1.0, 0.0] };
                let _ = writeln!(obj, "vn {} {} {}", r[0] as f32, r[1] as f32, r[2] as f32);
            }
            let _ = writeln!(obj, "usemtl m{}_{}", p.material, sanitize(&scene.materials[p.material].name));
            let flip = mirrors(&world);
            for t in &p.triangles {
                let t = if flip { [t[0], t[2], t[1]] } else { *t };
                let [a, b, c] = t.map(|i| i as usize + base);
                let _ = writeln!(obj, "f {a}//{a} {b}//{b} {c}//{c}");
            }
            base += p.positions.len();
        }
    }
    Ok((obj, mtl))
}

fn sanitize(s: &str) -> String {
    let t: String = s.chars().map(|c| if c.is_alphanumeric() || c == '-' || c == '.' { c } else { '_' }).collect();
    if t.is_empty() {
        "unnamed".into()
    } else {
        t
    }
}
