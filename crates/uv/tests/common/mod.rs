//! Shared test utilities: generated meshes and the hard gates every atlas must pass.
#![allow(dead_code, missing_docs)]

use std::f64::consts::PI;

use uv::{metrics, Atlas, UvError, UvInput, UvOptions};

/// A generated mesh with optional groups and native (u,v).
#[derive(Debug, Clone, Default)]
pub struct Mesh {
    pub positions: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
    pub groups: Option<Vec<u32>>,
    pub native_uv: Option<Vec<[[f64; 2]; 3]>>,
}

impl Mesh {
    pub fn input(&self) -> UvInput<'_> {
        UvInput {
            positions: &self.positions,
            triangles: &self.triangles,
            groups: self.groups.as_deref(),
            native_uv: self.native_uv.as_deref(),
        }
    }
}

/// Small seeded generator (xorshift64*), so tests are reproducible without a dependency.
pub struct Rng(u64);
impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed.max(1))
    }
    /// Uniform in [0, 1).
    pub fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A grid over (u,v) ∈ [0,1]² with `nu`×`nv` cells mapped by `f`; `wrap_u`/`wrap_v`
/// identify the opposite sides (periodic surfaces). Diagonals are chosen by `rng` when
/// given, else alternate. Native (u,v) per corner is the grid parameter (unscaled).
pub fn param_grid(
    nu: usize,
    nv: usize,
    wrap_u: bool,
    wrap_v: bool,
    rng: Option<&mut Rng>,
    f: &dyn Fn(f64, f64) -> [f64; 3],
) -> Mesh {
    let cu = if wrap_u { nu } else { nu + 1 };
    let cv = if wrap_v { nv } else { nv + 1 };
    let mut positions = Vec::new();
    for j in 0..cv {
        for i in 0..cu {
            positions.push(f(i as f64 / nu as f64, j as f64 / nv as f64));
        }
    }
    let id = |i: usize, j: usize| ((j % cv) * cu + (i % cu)) as u32;
    let mut triangles = Vec::new();
    let mut native = Vec::new();
    let mut rng = rng;
    for j in 0..nv {
        for i in 0..nu {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            let uv = |di: usize, dj: usize| [(i + di) as f64 / nu as f64, (j + dj) as f64 / nv as f64];
            let flip = match rng.as_deref_mut() {
                Some(r) => r.next() < 0.5,
                None => (i + j) % 2 == 0,
            };
            if flip {
                triangles.push([a, b, c]);
                native.push([uv(0, 0), uv(1, 0), uv(1, 1)]);
                triangles.push([a, c, d]);
                native.push([uv(0, 0), uv(1, 1), uv(0, 1)]);
            } else {
                triangles.push([a, b, d]);
                native.push([uv(0, 0), uv(1, 0), uv(0, 1)]);
                triangles.push([b, c, d]);
                native.push([uv(1, 0), uv(1, 1), uv(0, 1)]);
            }
        }
    }
    Mesh { positions, triangles, groups: None, native_uv: Some(native) }
}

/// Drops the triangles for which `remove(centroid)` holds (makes holes).
pub fn remove_triangles(m: &Mesh, remove: &dyn Fn([f64; 3]) -> bool) -> Mesh {
    let mut out = Mesh { positions: m.positions.clone(), ..Default::default() };
    let mut native = Vec::new();
    let mut groups = Vec::new();
    for (i, t) in m.triangles.iter().enumerate() {
        let c = [0, 1, 2].map(|d| t.iter().map(|&v| m.positions[v as usize][d]).sum::<f64>() / 3.0);
        if !remove(c) {
            out.triangles.push(*t);
            if let Some(n) = &m.native_uv {
                native.push(n[i]);
            }
            if let Some(g) = &m.groups {
                groups.push(g[i]);
            }
        }
    }
    out.native_uv = m.native_uv.as_ref().map(|_| native);
    out.groups = m.groups.as_ref().map(|_| groups);
    out
}

/// Planar disk of radius 1 from a jittered grid (irregular points, random diagonals).
pub fn planar_disk(n: usize, seed: u64) -> Mesh {
    let mut rng = Rng::new(seed);
    let mut jit = Rng::new(seed ^ 0x9e37);
    let mut m = param_grid(n, n, false, false, Some(&mut rng), &|u, v| [2.0 * u - 1.0, 2.0 * v - 1.0, 0.0]);
    let h = 0.3 * 2.0 / n as f64;
    for p in &mut m.positions {
        let interior = p[0].abs() < 1.0 - 1e-9 && p[1].abs() < 1.0 - 1e-9;
        if interior {
            p[0] += h * (jit.next() - 0.5);
            p[1] += h * (jit.next() - 0.5);
        }
        // Square → disk.
        let (x, y) = (p[0], p[1]);
        *p = [x * (1.0 - 0.5 * y * y).sqrt(), y * (1.0 - 0.5 * x * x).sqrt(), 0.0];
    }
    m.native_uv = None;
    m
}

/// Rings of `nu` vertices at polar angles from `theta0` to `theta1` plus, when `theta0 == 0`,
/// a pole vertex; when `theta1 == π`, a south pole. Unit sphere.
pub fn sphere_band(nu: usize, nv: usize, theta0: f64, theta1: f64) -> Mesh {
    let north = theta0 == 0.0;
    let south = theta1 == PI;
    let j0 = if north { 1 } else { 0 };
    let j1 = if south { nv - 1 } else { nv };
    let mut positions = Vec::new();
    let ring = |j: usize| theta0 + (theta1 - theta0) * j as f64 / nv as f64;
    for j in j0..=j1 {
        let th = ring(j);
        for i in 0..nu {
            let ph = 2.0 * PI * i as f64 / nu as f64;
            positions.push([th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()]);
        }
    }
    let rid = |j: usize, i: usize| ((j - j0) * nu + i % nu) as u32;
    let mut triangles = Vec::new();
    for j in j0..j1 {
        for i in 0..nu {
            let (a, b, c, d) = (rid(j, i), rid(j, i + 1), rid(j + 1, i + 1), rid(j + 1, i));
            // Outward normals: rings go down in z, angle increases counter-clockwise.
            triangles.push([a, d, c]);
            triangles.push([a, c, b]);
        }
    }
    if north {
        let p = positions.len() as u32;
        positions.push([0.0, 0.0, 1.0]);
        for i in 0..nu {
            triangles.push([p, rid(j0, i), rid(j0, i + 1)]);
        }
    }
    if south {
        let p = positions.len() as u32;
        positions.push([0.0, 0.0, -1.0]);
        for i in 0..nu {
            triangles.push([p, rid(j1, i + 1), rid(j1, i)]);
        }
    }
    Mesh { positions, triangles, groups: None, native_uv: None }
}

pub fn cylinder(nu: usize, nv: usize, radius: f64, length: f64, rng: Option<&mut Rng>) -> Mesh {
    param_grid(nu, nv, true, false, rng, &|u, v| {
        let a = 2.0 * PI * u;
        [radius * a.cos(), radius * a.sin(), length * v]
    })
}

pub fn cone_frustum(nu: usize, nv: usize) -> Mesh {
    param_grid(nu, nv, true, false, None, &|u, v| {
        let a = 2.0 * PI * u;
        let r = 1.0 - 0.6 * v;
        [r * a.cos(), r * a.sin(), 1.2 * v]
    })
}

/// A cone of radius `radius` and height `height` up to its apex: the grid's top row is the
/// apex (`nu + 1` bit-identical copies), as a CAD mesher makes it; native (u,v) is the
/// (angle, height) parameter, which is not conformal near the apex.
pub fn cone_with_apex(nu: usize, nv: usize, radius: f64, height: f64) -> Mesh {
    param_grid(nu, nv, true, false, None, &|u, v| {
        if v >= 1.0 {
            return [0.0, 0.0, height];
        }
        let a = 2.0 * PI * u;
        let r = radius * (1.0 - v);
        [r * a.cos(), r * a.sin(), height * v]
    })
}

pub fn annulus(nu: usize, nv: usize) -> Mesh {
    param_grid(nu, nv, true, false, None, &|u, v| {
        let a = 2.0 * PI * u;
        let r = 0.4 + 0.6 * v;
        [r * a.cos(), r * a.sin(), 0.0]
    })
}

pub fn torus(nu: usize, nv: usize) -> Mesh {
    let mut m = param_grid(nu, nv, true, true, None, &|u, v| {
        let (a, b) = (2.0 * PI * u, 2.0 * PI * v);
        let r = 1.0 + 0.35 * b.cos();
        [r * a.cos(), r * a.sin(), 0.35 * b.sin()]
    });
    m.native_uv = None;
    m
}

/// A plate, fillet, wall, fillet, plate profile extruded along y; one group per segment.
pub fn fillet_chain(n_flat: usize, n_fillet: usize, nv: usize) -> Mesh {
    // Profile in (x, z): segments of lengths and kinds.
    let r = 0.3;
    let mut pts: Vec<([f64; 2], u32)> = Vec::new();
    let mut push = |p: [f64; 2], g: u32| pts.push((p, g));
    for i in 0..n_flat {
        push([-1.0 + i as f64 / n_flat as f64, 0.0], 0);
    }
    for i in 0..n_fillet {
        let a = -PI / 2.0 + (PI / 2.0) * i as f64 / n_fillet as f64;
        push([r * a.cos(), r + r * a.sin()], 1);
    }
    for i in 0..n_flat {
        push([r, r + i as f64 / n_flat as f64], 2);
    }
    for i in 0..n_fillet {
        let a = PI + (-PI / 2.0) * i as f64 / n_fillet as f64;
        push([2.0 * r + r * a.cos(), 1.0 + r + r * a.sin()], 3);
    }
    for i in 0..=n_flat {
        push([2.0 * r + i as f64 / n_flat as f64, 1.0 + 2.0 * r], 4);
    }
    let nu = pts.len() - 1;
    let mut positions = Vec::new();
    for j in 0..=nv {
        for (p, _) in &pts {
            positions.push([p[0], j as f64 / nv as f64 * 1.5, p[1]]);
        }
    }
    let id = |i: usize, j: usize| (j * (nu + 1) + i) as u32;
    let mut triangles = Vec::new();
    let mut groups = Vec::new();
    for j in 0..nv {
        for i in 0..nu {
            let g = pts[i].1;
            triangles.push([id(i, j), id(i, j + 1), id(i + 1, j + 1)]);
            triangles.push([id(i, j), id(i + 1, j + 1), id(i + 1, j)]);
            groups.extend([g, g]);
        }
    }
    Mesh { positions, triangles, groups: Some(groups), native_uv: None }
}

/// Closed box of n×n cells per side on an integer lattice (exact shared vertices), one
/// group per side.
pub fn boxed(n: usize, size: [f64; 3]) -> Mesh {
    use std::collections::HashMap;
    let mut index: HashMap<[i64; 3], u32> = HashMap::new();
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    let mut groups = Vec::new();
    let n = n as i64;
    let mut vid = |p: [i64; 3], positions: &mut Vec<[f64; 3]>| {
        *index.entry(p).or_insert_with(|| {
            positions.push([0, 1, 2].map(|d| size[d] * p[d] as f64 / n as f64));
            (positions.len() - 1) as u32
        })
    };
    // For each axis and side: (normal axis, tangent axes a, b in right-handed order).
    let sides = [(0usize, 1usize, 2usize), (1, 2, 0), (2, 0, 1)];
    for (g0, &(ax, a, b)) in sides.iter().enumerate() {
        for side in 0..2 {
            for i in 0..n {
                for j in 0..n {
                    let corner = |di: i64, dj: i64| {
                        let mut p = [0i64; 3];
                        p[ax] = side * n;
                        p[a] = i + di;
                        p[b] = j + dj;
                        p
                    };
                    let q = [corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)].map(|p| vid(p, &mut positions));
                    if side == 1 {
                        triangles.push([q[0], q[1], q[2]]);
                        triangles.push([q[0], q[2], q[3]]);
                    } else {
                        triangles.push([q[0], q[2], q[1]]);
                        triangles.push([q[0], q[3], q[2]]);
                    }
                    groups.extend([(2 * g0 + side as usize) as u32; 2]);
                }
            }
        }
    }
    Mesh { positions, triangles, groups: Some(groups), native_uv: None }
}

/// A closed, smooth, bumpy sphere (no sharp edges).
pub fn smooth_blob(nu: usize, nv: usize) -> Mesh {
    let mut m = sphere_band(nu, nv, 0.0, PI);
    for p in &mut m.positions {
        let (th, ph) = (p[2].clamp(-1.0, 1.0).acos(), p[1].atan2(p[0]));
        let r = 1.0 + 0.15 * (3.0 * ph).sin() * (2.0 * th).sin() + 0.1 * (th * 3.0).cos();
        *p = p.map(|c| c * r);
        p[2] *= 1.4;
    }
    m
}

/// The hard gates: 0 flips, 0 overlapping texels at 1024² and 512², all corners inside
/// [0,1]², gap ≥ 4 texels at 1024² between charts, every triangle in a chart, and bit-
/// identical output on a second run. Returns the atlas and its report at 1024².
pub fn check_gates(name: &str, mesh: &Mesh, options: &UvOptions) -> Result<(Atlas, metrics::AtlasReport), UvError> {
    let input = mesh.input();
    let atlas = uv::unwrap(&input, options)?;
    let again = uv::unwrap(&input, options)?;
    let bits = |a: &Atlas| a.corner_uvs.iter().flatten().flatten().map(|x| x.to_bits()).collect::<Vec<u64>>();
    assert_eq!(bits(&atlas), bits(&again), "{name}: not deterministic");
    assert_eq!(atlas.chart_of_triangle, again.chart_of_triangle, "{name}: charts not deterministic");
    assert_eq!(atlas.corner_uvs.len(), mesh.triangles.len(), "{name}: a triangle lacks UVs");
    assert!(atlas.chart_of_triangle.iter().all(|&c| (c as usize) < atlas.charts.len()), "{name}: bad chart id");
    let report = metrics::report(&input, &atlas, 1024);
    assert_eq!(report.flipped, 0, "{name}: flipped triangles");
    assert_eq!(report.outside, 0, "{name}: corners outside [0,1]²");
    assert_eq!(report.overlap_texels, 0, "{name}: overlap at 1024²");
    assert_eq!(metrics::overlap_texels(&atlas.corner_uvs, 512), 0, "{name}: overlap at 512²");
    assert!(report.min_gap_texels >= 4.0, "{name}: gap {} texels < 4 at 1024²", report.min_gap_texels);
    let gap256 = metrics::min_gap_texels(&atlas.corner_uvs, &atlas.chart_of_triangle, 256, 4.0);
    assert!(gap256 >= 0.99, "{name}: gap {gap256} texels at 256²");
    assert!(report.density_spread <= 1.05, "{name}: density spread {}", report.density_spread);
    Ok((atlas, report))
}

/// Triangles' per-chart OBB fill for the charts made of the triangles of `group`.
pub fn chart_obb_fill(atlas: &Atlas, chart: u32) -> f64 {
    let uv: Vec<[[f64; 2]; 3]> =
        atlas.corner_uvs.iter().zip(&atlas.chart_of_triangle).filter(|(_, &c)| c == chart).map(|(q, _)| *q).collect();
    metrics::obb_fill(&uv)
}

pub fn describe(name: &str, atlas: &Atlas, r: &metrics::AtlasReport) -> String {
    let mut cands: Vec<String> = atlas.charts.iter().map(|c| format!("{:?}", c.candidate)).collect();
    cands.sort();
    cands.dedup_by(|a, b| a == b);
    format!(
        "{name:<22} charts {:>3} [{}] qc {:.4} area {:.4} util {:.3} gap {:.2} spread {:.4}",
        atlas.charts.len(),
        cands.join(","),
        r.qc_mean,
        r.area_distortion,
        r.utilisation,
        r.min_gap_texels,
        r.density_spread
    )
}

/// `n` CAD-like parts side by side, one group per face: a box, a cylinder tube, a fillet
/// chain and a closed sphere each.
pub fn cad_like(n: usize) -> Mesh {
    let mut cad = Mesh { groups: Some(Vec::new()), ..Default::default() };
    let mut group = 0u32;
    let mut append = |m: Mesh, offset: [f64; 3], cad: &mut Mesh| {
        let base = cad.positions.len() as u32;
        cad.positions.extend(m.positions.iter().map(|p| [p[0] + offset[0], p[1] + offset[1], p[2] + offset[2]]));
        cad.triangles.extend(m.triangles.iter().map(|t| t.map(|v| v + base)));
        let groups = cad.groups.get_or_insert_with(Vec::new);
        match &m.groups {
            Some(g) => groups.extend(g.iter().map(|x| x + group)),
            None => groups.extend(std::iter::repeat_n(group, m.triangles.len())),
        }
        group += 1 + m.groups.as_ref().and_then(|g| g.iter().max().copied()).unwrap_or(0);
    };
    for k in 0..n {
        let o = [(k % 8) as f64 * 3.0, (k / 8) as f64 * 3.0, 0.0];
        append(boxed(12, [1.0, 1.5, 0.7]), o, &mut cad);
        let mut c = cylinder(48, 8, 0.3, 1.0, None);
        c.native_uv = None;
        append(c, [o[0] + 2.0, o[1], 0.0], &mut cad);
        append(fillet_chain(6, 8, 6), [o[0], o[1] + 2.0, 0.0], &mut cad);
        append(sphere_band(24, 12, 0.0, PI), [o[0] + 2.0, o[1] + 2.0, 0.0], &mut cad);
    }
    cad
}
