//! Writes the shipped scenes reproducibly:
//!
//! ```text
//! cargo run -p ltc-examples --example make_default_scene [-- --out DIR]
//! ```
//!
//! The files are the same bytes on every run; `tests/shipped_scenes.rs` checks that the
//! committed ones are what this script writes.
//!
//! * `assets/scenes/default.gltf` (+ `default.bin`, `showcase_roughness.png`, `screen.png`), the
//!   showcase and the main job's scene: a glossy dark-grey floor whose roughness runs from 0.02
//!   (left) to 0.7 (right, quadratic: [`showcase_roughness`]) in its metallic-roughness texture, a matte
//!   backdrop, and a row of lights standing at the back and facing the camera, so that their
//!   reflections run down the floor and stretch and blur with the roughness under them — a tall
//!   panel standing through the floor (it straddles the floor's horizon), a two-sided triangle, a
//!   textured 16:9 "screen" (an emissive quad whose `emissiveTexture` is a 128² test card) and a
//!   hexagon. An `EXT_lights_area` wall washer lights the backdrop and a long overhead light
//!   (4 m × 1 m, 2.6 m up) over the chrome, gold and red-plastic spheres lights the floor under
//!   them, so that with shadows on they cast soft shadows onto it (the floor's diffuse albedo,
//!   0.2, is there for those shadows: its specular is the same F0 = 0.04 dielectric either way);
//!   a ceramic box stands to the right.
//! * `assets/scenes/shapes.gltf` (the same document, its default scene the second one): the
//!   showcase's room without its polygon lights, lit by the wall washer, the overhead light, a true
//!   disk light, a sphere light resting on the floor and a hanging tube light (ltc's `sphere`
//!   and `tube` types of `EXT_lights_area`). Not the main job's scene: shape lights on the GPU
//!   cost several times a quad today (docs/BENCHMARKS.md).
//! * `assets/scenes/classic.gltf` (+ `classic.bin`, `roughness_gradient.png`), the first default
//!   scene, kept for its goldens: a floor whose roughness runs from 0.05 to 1, four spheres (rough
//!   and smooth, metal and dielectric) and a box, lit by an `EXT_lights_area` rectangle and disk, an
//!   emissive triangle (double-sided, so a two-sided light), an emissive pentagon, and a rectangle
//!   standing through the floor.
//! * `assets/scenes/textured.gltf` (+ `textured.bin`, `screen.png`, `rosette.png`): a 16:9 screen
//!   and a hexagonal "rosette" (an emissive n-gon, 64² stained-glass texture) light a glossy floor
//!   and three spheres, with a dim untextured overhead rectangle; the UVs of both emissive
//!   primitives are affine, so they define the lights' texture frames exactly.

use serde_json::{Value, json};
use std::f32::consts::{PI, TAU};
use std::path::PathBuf;

#[derive(Default)]
struct Builder {
    bin: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Builder {
    fn push(&mut self, bytes: &[u8], target: u32) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.views.push(json!({"buffer": 0, "byteOffset": offset, "byteLength": bytes.len(), "target": target}));
        self.views.len() - 1
    }

    fn vec_accessor(&mut self, data: &[f32], comps: usize, minmax: bool) -> usize {
        let bytes: Vec<u8> = data.iter().flat_map(|f| f.to_le_bytes()).collect();
        let view = self.push(&bytes, 34962);
        let ty = match comps {
            2 => "VEC2",
            3 => "VEC3",
            _ => "VEC4",
        };
        let mut a = json!({"bufferView": view, "componentType": 5126, "count": data.len() / comps, "type": ty});
        if minmax {
            let mut lo = vec![f32::INFINITY; comps];
            let mut hi = vec![f32::NEG_INFINITY; comps];
            for c in data.chunks_exact(comps) {
                for k in 0..comps {
                    lo[k] = lo[k].min(c[k]);
                    hi[k] = hi[k].max(c[k]);
                }
            }
            a["min"] = json!(lo);
            a["max"] = json!(hi);
        }
        self.accessors.push(a);
        self.accessors.len() - 1
    }

    fn index_accessor(&mut self, idx: &[u32]) -> usize {
        let bytes: Vec<u8> = idx.iter().flat_map(|i| i.to_le_bytes()).collect();
        let view = self.push(&bytes, 34963);
        self.accessors.push(json!({"bufferView": view, "componentType": 5125, "count": idx.len(), "type": "SCALAR"}));
        self.accessors.len() - 1
    }

    /// Positions, normals, uvs, indices → primitive attributes JSON (without material).
    fn geometry(&mut self, p: &[[f32; 3]], n: &[[f32; 3]], uv: &[[f32; 2]], idx: &[u32]) -> Value {
        let pa = self.vec_accessor(&p.concat(), 3, true);
        let na = self.vec_accessor(&n.concat(), 3, false);
        let ua = self.vec_accessor(&uv.concat(), 2, false);
        let ia = self.index_accessor(idx);
        json!({"attributes": {"POSITION": pa, "NORMAL": na, "TEXCOORD_0": ua}, "indices": ia})
    }
}

type Geo = (Vec<[f32; 3]>, Vec<[f32; 3]>, Vec<[f32; 2]>, Vec<u32>);

fn sphere(rings: u32, segs: u32) -> Geo {
    let (mut p, mut n, mut uv, mut idx) = (vec![], vec![], vec![], vec![]);
    for r in 0..=rings {
        let th = PI * r as f32 / rings as f32;
        for s in 0..=segs {
            let ph = TAU * s as f32 / segs as f32;
            let v = [th.sin() * ph.cos(), th.cos(), -th.sin() * ph.sin()];
            p.push(v);
            n.push(v);
            uv.push([s as f32 / segs as f32, r as f32 / rings as f32]);
        }
    }
    for r in 0..rings {
        for s in 0..segs {
            let a = r * (segs + 1) + s;
            let b = a + segs + 1;
            idx.extend_from_slice(&[a, b, a + 1, a + 1, b, b + 1]);
        }
    }
    (p, n, uv, idx)
}

fn cube() -> Geo {
    let (mut p, mut n, mut uv, mut idx) = (vec![], vec![], vec![], vec![]);
    let axes = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for (k, ax) in axes.iter().enumerate() {
        for sgn in [1.0f32, -1.0] {
            let nn = ax.map(|c| c * sgn);
            let u = axes[(k + 1) % 3].map(|c| c * sgn);
            let v = axes[(k + 2) % 3];
            let base = p.len() as u32;
            for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                p.push([0, 1, 2].map(|i| nn[i] + a * u[i] + b * v[i]));
                n.push(nn);
                uv.push([(a + 1.0) / 2.0, (b + 1.0) / 2.0]);
            }
            idx.extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
        }
    }
    (p, n, uv, idx)
}

/// A flat polygon (fan) in the XY plane, CCW seen from +Z.
fn ngon(points: &[[f32; 2]]) -> Geo {
    let p: Vec<[f32; 3]> = points.iter().map(|q| [q[0], q[1], 0.0]).collect();
    let n = vec![[0.0, 0.0, 1.0]; p.len()];
    // uv ∈ [0, 1]² over the points' bounding box (±1 for the floor).
    let uv = points.iter().map(|q| [(q[0] + 1.0) * 0.5, (1.0 - q[1]) * 0.5]).collect();
    let mut idx = vec![];
    for k in 1..points.len() as u32 - 1 {
        idx.extend_from_slice(&[0, k, k + 1]);
    }
    (p, n, uv, idx)
}

#[derive(clap::Parser, Debug)]
#[command(about = "Write the shipped glTF scenes (default = the showcase, classic, textured)")]
struct Args {
    /// Output directory; default: the workspace's assets/scenes.
    #[arg(long)]
    out: Option<PathBuf>,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = <Args as clap::Parser>::parse();
    let dir = args.out.unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets/scenes"));
    std::fs::create_dir_all(&dir)?;
    showcase_scene(&dir)?;
    classic_scene(&dir)?;
    textured_scene(&dir)
}

/// Quaternion `[x, y, z, w]` for a rotation of `deg` degrees about `axis`.
fn q(axis: [f32; 3], deg: f32) -> [f32; 4] {
    let (s, c) = (deg.to_radians() * 0.5).sin_cos();
    [axis[0] * s, axis[1] * s, axis[2] * s, c]
}

/// `prim` with material `m`.
fn with_material(prim: &Value, m: usize) -> Value {
    let mut p = prim.clone();
    p["material"] = json!(m);
    p
}

/// The showcase floor's roughness at `t` ∈ [0, 1] across it (left to right): quadratic, so the
/// left half runs through the near-mirror range where the reflections' shapes stay sharp.
fn showcase_roughness(t: f32) -> f32 {
    0.02 + 0.68 * t * t
}

/// `assets/scenes/default.gltf` (see the module docs): the showcase.
fn showcase_scene(dir: &std::path::Path) -> Result<(), Box<dyn std::error::Error>> {
    let mut b = Builder::default();
    let square = ngon(&[[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]);
    let square_prim = b.geometry(&square.0, &square.1, &square.2, &square.3);
    let sph = sphere(32, 56);
    let sphere_prim = b.geometry(&sph.0, &sph.1, &sph.2, &sph.3);
    let cb = cube();
    let cube_prim = b.geometry(&cb.0, &cb.1, &cb.2, &cb.3);
    let tri = ngon(&[[-0.5, -0.45], [0.5, -0.45], [0.0, 0.55]]);
    let tri_prim = b.geometry(&tri.0, &tri.1, &tri.2, &tri.3);
    let hex: Vec<[f32; 2]> = (0..6).map(|i| (TAU * i as f32 / 6.0 + PI / 2.0).sin_cos()).map(|(s, c)| [c, s]).collect();
    let hex_geo = ngon(&hex);
    let hex_prim = b.geometry(&hex_geo.0, &hex_geo.1, &hex_geo.2, &hex_geo.3);

    // Floor roughness across u (G channel, linear), metallic 0 (B).
    let (tw, th) = (256u32, 4u32);
    let mut px = Vec::with_capacity((tw * th * 4) as usize);
    for _ in 0..th {
        for x in 0..tw {
            let r = showcase_roughness(x as f32 / (tw - 1) as f32);
            px.extend_from_slice(&[0, (r * 255.0).round() as u8, 0, 255]);
        }
    }
    ltc_render::write_png(
        &dir.join("showcase_roughness.png"),
        &ltc_render::Image { width: tw, height: th, rgba8: px },
    )?;
    ltc_render::write_png(&dir.join("screen.png"), &screen_texture())?;

    let materials = json!([
        {"name": "floor, glossy dark grey (roughness 0.02 left → 0.7 right)", "pbrMetallicRoughness": {
            "baseColorFactor": [0.2, 0.2, 0.21, 1.0], "metallicFactor": 1.0, "roughnessFactor": 1.0,
            "metallicRoughnessTexture": {"index": 0}}},
        {"name": "backdrop, matte", "pbrMetallicRoughness": {"baseColorFactor": [0.55, 0.55, 0.58, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.85}},
        {"name": "chrome, mirror-like", "pbrMetallicRoughness": {"baseColorFactor": [0.95, 0.95, 0.95, 1.0], "metallicFactor": 1.0, "roughnessFactor": 0.04}},
        {"name": "gold, brushed", "pbrMetallicRoughness": {"baseColorFactor": [1.0, 0.78, 0.34, 1.0], "metallicFactor": 1.0, "roughnessFactor": 0.3}},
        {"name": "red plastic, glossy", "pbrMetallicRoughness": {"baseColorFactor": [0.7, 0.06, 0.05, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.12}},
        {"name": "white ceramic box", "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.8, 0.78, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.35}},
        {"name": "panel light (through the floor)", "emissiveFactor": [1.0, 0.93, 0.82],
            "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 9.0}},
            "pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 0.0, 1.0], "metallicFactor": 0.0}},
        {"name": "triangle light (two-sided)", "doubleSided": true, "emissiveFactor": [0.25, 0.85, 1.0],
            "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 7.0}},
            "pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 0.0, 1.0], "metallicFactor": 0.0}},
        {"name": "screen (textured light)", "emissiveFactor": [1.0, 1.0, 1.0], "emissiveTexture": {"index": 1},
            "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 5.0}},
            "pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 0.0, 1.0], "metallicFactor": 0.0}},
        {"name": "hexagon light", "emissiveFactor": [1.0, 0.3, 0.6],
            "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 7.0}},
            "pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 0.0, 1.0], "metallicFactor": 0.0}}
    ]);
    let meshes = json!([
        {"name": "floor", "primitives": [with_material(&square_prim, 0)]},
        {"name": "backdrop", "primitives": [with_material(&square_prim, 1)]},
        {"name": "sphere chrome", "primitives": [with_material(&sphere_prim, 2)]},
        {"name": "sphere gold", "primitives": [with_material(&sphere_prim, 3)]},
        {"name": "sphere plastic", "primitives": [with_material(&sphere_prim, 4)]},
        {"name": "box", "primitives": [with_material(&cube_prim, 5)]},
        {"name": "panel light", "primitives": [with_material(&square_prim, 6)]},
        {"name": "triangle light", "primitives": [with_material(&tri_prim, 7)]},
        {"name": "screen light", "primitives": [with_material(&square_prim, 8)]},
        {"name": "hexagon light", "primitives": [with_material(&hex_prim, 9)]}
    ]);
    // The lights stand in a row at z = −2.4 facing the camera, so their reflections run down the
    // floor towards it, each over a different roughness: sharp on the left, blurred on the right.
    let nodes = json!([
        {"name": "floor", "mesh": 0, "rotation": q([1.0, 0.0, 0.0], -90.0), "translation": [0.0, 0.0, -0.5], "scale": [5.5, 4.5, 1.0]},
        {"name": "backdrop", "mesh": 1, "translation": [0.0, 1.6, -4.0], "scale": [5.5, 1.6, 1.0]},
        {"name": "chrome sphere", "mesh": 2, "translation": [-1.9, 0.42, -0.6], "scale": [0.42, 0.42, 0.42]},
        {"name": "gold sphere", "mesh": 3, "translation": [1.75, 0.42, -0.4], "scale": [0.42, 0.42, 0.42]},
        {"name": "plastic sphere", "mesh": 4, "translation": [-0.15, 0.32, 0.3], "scale": [0.32, 0.32, 0.32]},
        {"name": "box", "mesh": 5, "translation": [3.3, 0.3, -1.2], "rotation": q([0.0, 1.0, 0.0], 25.0), "scale": [0.3, 0.3, 0.3]},
        {"name": "panel light (straddles the floor's horizon)", "mesh": 6, "translation": [-3.4, 0.8, -2.4],
            "rotation": q([0.0, 1.0, 0.0], 20.0), "scale": [0.22, 1.0, 1.0]},
        {"name": "triangle light (two-sided)", "mesh": 7, "translation": [-1.6, 0.85, -2.6], "scale": [0.9, 0.9, 0.9]},
        {"name": "screen light (textured quad)", "mesh": 8, "translation": [0.45, 0.8, -2.6], "scale": [0.9, 0.50625, 1.0]},
        {"name": "hexagon light", "mesh": 9, "translation": [2.6, 0.9, -2.4], "rotation": q([0.0, 1.0, 0.0], -15.0), "scale": [0.45, 0.45, 0.45]},
        {"name": "wall washer", "translation": [0.0, 3.4, -3.3], "rotation": q([1.0, 0.0, 0.0], -130.0),
            "extensions": {"EXT_lights_area": {"light": 0}}},
        {"name": "overhead light (over the spheres)", "translation": [0.0, 2.6, -0.4], "rotation": q([1.0, 0.0, 0.0], -90.0),
            "extensions": {"EXT_lights_area": {"light": 1}}},
        {"name": "disk light (true disk)", "translation": [2.3, 2.0, 0.4], "rotation": q([1.0, 0.0, 0.0], -110.0),
            "extensions": {"EXT_lights_area": {"light": 2}}},
        {"name": "sphere light (on the floor)", "translation": [0.95, 0.16, 0.85],
            "extensions": {"EXT_lights_area": {"light": 3}}},
        {"name": "tube light (hanging)", "translation": [-0.9, 2.0, -1.3], "rotation": q([0.0, 1.0, 0.0], 20.0),
            "extensions": {"EXT_lights_area": {"light": 4}}},
        {"name": "camera", "translation": [0.0, 1.25, 5.2], "rotation": q([1.0, 0.0, 0.0], -9.0), "camera": 0}
    ]);
    let doc = json!({
        "asset": {"version": "2.0", "generator": "ltc make_default_scene"},
        "extensionsUsed": ["EXT_lights_area", "KHR_materials_emissive_strength"],
        "extensions": {"EXT_lights_area": {"lights": [
            {"name": "wall washer", "type": "rect", "color": [1.0, 0.96, 0.9], "intensity": 3.0, "size": 0.6, "rect": {"aspect": 6.0}},
            {"name": "overhead", "type": "rect", "color": [1.0, 1.0, 1.0], "intensity": 4.0, "size": 1.0, "rect": {"aspect": 4.0}},
            {"name": "disk", "type": "disk", "color": [0.6, 0.75, 1.0], "intensity": 6.0, "size": 0.5},
            {"name": "sphere", "type": "sphere", "color": [1.0, 0.55, 0.2], "intensity": 12.0, "size": 0.24},
            {"name": "tube", "type": "tube", "color": [0.85, 1.0, 0.9], "intensity": 10.0, "size": 1.4, "tube": {"radius": 0.03}}
        ]}},
        "scene": 0,
        // Scene 0, the showcase: everything but the shape lights (nodes 12–14). Scene 1, the
        // default scene of shapes.gltf: the room, the wall washer, the overhead light and the shape
        // lights.
        "scenes": [
            {"nodes": (0..12).chain([15]).collect::<Vec<_>>()},
            {"nodes": (0..6).chain(10..16).collect::<Vec<_>>()}
        ],
        "nodes": nodes,
        "meshes": meshes,
        "materials": materials,
        "textures": [{"source": 0, "sampler": 0}, {"source": 1, "sampler": 0}],
        "samplers": [{"magFilter": 9729, "minFilter": 9987, "wrapS": 33071, "wrapT": 33071}],
        "images": [{"uri": "showcase_roughness.png"}, {"uri": "screen.png"}],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.72, "znear": 0.05}}],
        "buffers": [{"uri": "default.bin", "byteLength": b.bin.len()}],
        "bufferViews": b.views,
        "accessors": b.accessors,
    });
    std::fs::write(dir.join("default.bin"), &b.bin)?;
    std::fs::write(dir.join("default.gltf"), serde_json::to_string_pretty(&doc)?)?;
    println!("wrote {} ({} bytes of geometry)", dir.join("default.gltf").display(), b.bin.len());
    // shapes.gltf: the same document (geometry, images) with scene 1 as its default.
    let mut shapes = doc;
    shapes["scene"] = json!(1);
    std::fs::write(dir.join("shapes.gltf"), serde_json::to_string_pretty(&shapes)?)?;
    println!("wrote {} (the showcase's room lit by shape lights)", dir.join("shapes.gltf").display());
    Ok(())
}

/// `assets/scenes/classic.gltf` (see the module docs): the first default scene, kept for its
/// goldens and tests.
fn classic_scene(dir: &std::path::Path) -> Result<(), Box<dyn std::error::Error>> {
    let mut b = Builder::default();

    // Geometry.
    let floor = ngon(&[[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]);
    let floor_prim = b.geometry(&floor.0, &floor.1, &floor.2, &floor.3);
    let sph = sphere(24, 40);
    let sphere_prim = b.geometry(&sph.0, &sph.1, &sph.2, &sph.3);
    let cb = cube();
    let cube_prim = b.geometry(&cb.0, &cb.1, &cb.2, &cb.3);
    let tri = ngon(&[[-0.5, -0.4], [0.5, -0.4], [0.0, 0.5]]);
    let tri_prim = b.geometry(&tri.0, &tri.1, &tri.2, &tri.3);
    let pent: Vec<[f32; 2]> =
        (0..5).map(|i| (TAU * i as f32 / 5.0 + PI / 2.0).sin_cos()).map(|(s, c)| [c * 0.35, s * 0.35]).collect();
    let pent_geo = ngon(&pent);
    let pent_prim = b.geometry(&pent_geo.0, &pent_geo.1, &pent_geo.2, &pent_geo.3);

    // Roughness gradient: G = roughness (0.05 → 1 across u), B = metallic 0.
    let (tw, th) = (64u32, 4u32);
    let mut px = Vec::with_capacity((tw * th * 4) as usize);
    for _ in 0..th {
        for x in 0..tw {
            let r = 0.05 + 0.95 * x as f32 / (tw - 1) as f32;
            px.extend_from_slice(&[0, (r * 255.0).round() as u8, 0, 255]);
        }
    }
    ltc_render::write_png(
        &dir.join("roughness_gradient.png"),
        &ltc_render::Image { width: tw, height: th, rgba8: px },
    )?;

    let materials = json!([
        {"name": "floor (roughness gradient)", "pbrMetallicRoughness": {"baseColorFactor": [0.6, 0.6, 0.62, 1.0],
            "metallicFactor": 1.0, "roughnessFactor": 1.0, "metallicRoughnessTexture": {"index": 0}}},
        {"name": "gold, smooth", "pbrMetallicRoughness": {"baseColorFactor": [1.0, 0.78, 0.34, 1.0], "metallicFactor": 1.0, "roughnessFactor": 0.15}},
        {"name": "plastic, rough", "pbrMetallicRoughness": {"baseColorFactor": [0.15, 0.35, 0.8, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.6}},
        {"name": "chrome, mirror-like", "pbrMetallicRoughness": {"baseColorFactor": [0.95, 0.95, 0.95, 1.0], "metallicFactor": 1.0, "roughnessFactor": 0.05}},
        {"name": "copper, medium", "pbrMetallicRoughness": {"baseColorFactor": [0.95, 0.64, 0.54, 1.0], "metallicFactor": 1.0, "roughnessFactor": 0.35}},
        {"name": "box, matte white", "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.8, 0.8, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.9}},
        {"name": "emissive triangle", "doubleSided": true, "emissiveFactor": [1.0, 0.45, 0.1],
            "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 6.0}},
            "pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 0.0, 1.0], "metallicFactor": 0.0}},
        {"name": "emissive pentagon", "emissiveFactor": [0.3, 1.0, 0.45],
            "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 5.0}},
            "pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 0.0, 1.0], "metallicFactor": 0.0}}
    ]);
    let meshes = json!([
        {"name": "floor", "primitives": [with_material(&floor_prim, 0)]},
        {"name": "sphere gold", "primitives": [with_material(&sphere_prim, 1)]},
        {"name": "sphere plastic", "primitives": [with_material(&sphere_prim, 2)]},
        {"name": "sphere chrome", "primitives": [with_material(&sphere_prim, 3)]},
        {"name": "sphere copper", "primitives": [with_material(&sphere_prim, 4)]},
        {"name": "box", "primitives": [with_material(&cube_prim, 5)]},
        {"name": "triangle light", "primitives": [with_material(&tri_prim, 6)]},
        {"name": "pentagon light", "primitives": [with_material(&pent_prim, 7)]}
    ]);
    let nodes = json!([
        {"name": "floor", "mesh": 0, "rotation": q([1.0, 0.0, 0.0], -90.0), "scale": [4.0, 3.0, 1.0]},
        {"name": "gold sphere", "mesh": 1, "translation": [-1.5, 0.45, 0.3], "scale": [0.45, 0.45, 0.45]},
        {"name": "plastic sphere", "mesh": 2, "translation": [-0.45, 0.45, 0.6], "scale": [0.45, 0.45, 0.45]},
        {"name": "chrome sphere", "mesh": 3, "translation": [0.6, 0.45, 0.3], "scale": [0.45, 0.45, 0.45]},
        {"name": "copper sphere", "mesh": 4, "translation": [1.65, 0.45, 0.6], "scale": [0.45, 0.45, 0.45]},
        {"name": "box", "mesh": 5, "translation": [0.1, 0.3, -1.2], "rotation": q([0.0, 1.0, 0.0], 30.0), "scale": [0.3, 0.3, 0.3]},
        {"name": "triangle light (two-sided)", "mesh": 6, "translation": [-2.4, 0.9, -0.9], "rotation": q([0.0, 1.0, 0.0], 40.0)},
        {"name": "pentagon light", "mesh": 7, "translation": [2.3, 1.0, -1.0], "rotation": q([0.0, 1.0, 0.0], -45.0)},
        {"name": "rect light (overhead)", "translation": [0.0, 2.2, 0.4], "rotation": q([1.0, 0.0, 0.0], -90.0),
            "extensions": {"EXT_lights_area": {"light": 0}}},
        {"name": "disk light", "translation": [-1.0, 1.6, -1.9], "rotation": q([1.0, 0.0, 0.0], -145.0),
            "extensions": {"EXT_lights_area": {"light": 1}}},
        {"name": "rect light through the floor (straddles its horizon)", "translation": [1.0, 0.15, -2.0],
            "rotation": q([0.0, 1.0, 0.0], 180.0),
            "extensions": {"EXT_lights_area": {"light": 2}}},
        {"name": "camera", "translation": [0.0, 2.4, 5.2], "rotation": q([1.0, 0.0, 0.0], -22.0), "camera": 0}
    ]);
    let doc = json!({
        "asset": {"version": "2.0", "generator": "ltc make_default_scene"},
        "extensionsUsed": ["EXT_lights_area", "KHR_materials_emissive_strength"],
        "extensions": {"EXT_lights_area": {"lights": [
            {"name": "overhead", "type": "rect", "color": [1.0, 0.95, 0.88], "intensity": 5.0, "size": 0.5, "rect": {"aspect": 3.0}},
            {"name": "disk", "type": "disk", "color": [0.55, 0.7, 1.0], "intensity": 8.0, "size": 0.7},
            {"name": "through the floor", "type": "rect", "color": [1.0, 0.25, 0.3], "intensity": 4.0, "size": 0.9, "rect": {"aspect": 0.5}}
        ]}},
        "scene": 0,
        "scenes": [{"nodes": (0..12).collect::<Vec<_>>()}],
        "nodes": nodes,
        "meshes": meshes,
        "materials": materials,
        "textures": [{"source": 0, "sampler": 0}],
        "samplers": [{"magFilter": 9729, "minFilter": 9987, "wrapS": 33071, "wrapT": 33071}],
        "images": [{"uri": "roughness_gradient.png"}],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.75, "znear": 0.05}}],
        "buffers": [{"uri": "classic.bin", "byteLength": b.bin.len()}],
        "bufferViews": b.views,
        "accessors": b.accessors,
    });
    std::fs::write(dir.join("classic.bin"), &b.bin)?;
    std::fs::write(dir.join("classic.gltf"), serde_json::to_string_pretty(&doc)?)?;
    println!("wrote {} ({} bytes of geometry)", dir.join("classic.gltf").display(), b.bin.len());
    Ok(())
}

/// A 128² test card: seven colour bars over a grey ramp and a checker strip (sRGB bytes).
fn screen_texture() -> ltc_render::Image {
    let n = 128u32;
    let bars: [[u8; 3]; 7] =
        [[235, 235, 235], [235, 235, 16], [16, 235, 235], [16, 235, 16], [235, 16, 235], [235, 16, 16], [16, 16, 235]];
    let mut px = Vec::with_capacity((n * n * 4) as usize);
    for y in 0..n {
        for x in 0..n {
            let c = if y < 80 {
                bars[(x * 7 / n) as usize]
            } else if y < 104 {
                let g = (x * 255 / (n - 1)) as u8;
                [g, g, g]
            } else if ((x / 8) + (y / 8)) % 2 == 0 {
                [235, 235, 235]
            } else {
                [16, 16, 16]
            };
            px.extend_from_slice(&[c[0], c[1], c[2], 255]);
        }
    }
    ltc_render::Image { width: n, height: n, rgba8: px }
}

/// A 64² stained-glass rosette: coloured sectors and rings, dark leading between them.
fn rosette_texture() -> ltc_render::Image {
    let n = 64u32;
    let colors: [[u8; 3]; 6] =
        [[230, 60, 40], [250, 190, 40], [60, 180, 80], [40, 120, 230], [150, 60, 200], [240, 240, 220]];
    let mut px = Vec::with_capacity((n * n * 4) as usize);
    for y in 0..n {
        for x in 0..n {
            let (u, v) = ((x as f32 + 0.5) / n as f32 * 2.0 - 1.0, (y as f32 + 0.5) / n as f32 * 2.0 - 1.0);
            let r = u.hypot(v);
            let sector = (((v.atan2(u) + PI) / TAU * 6.0) as usize).min(5);
            let ring = (r * 3.0) as usize;
            let lead = (r * 3.0).fract() < 0.12 || ((v.atan2(u) + PI) / TAU * 6.0).fract() < 0.06;
            let c = if lead { [20, 20, 20] } else { colors[(sector + ring) % 6] };
            px.extend_from_slice(&[c[0], c[1], c[2], 255]);
        }
    }
    ltc_render::Image { width: n, height: n, rgba8: px }
}

/// `assets/scenes/textured.gltf` (see the module docs).
fn textured_scene(dir: &std::path::Path) -> Result<(), Box<dyn std::error::Error>> {
    let mut b = Builder::default();
    let square = ngon(&[[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]);
    let square_prim = b.geometry(&square.0, &square.1, &square.2, &square.3);
    let sph = sphere(24, 40);
    let sphere_prim = b.geometry(&sph.0, &sph.1, &sph.2, &sph.3);
    let hex: Vec<[f32; 2]> = (0..6).map(|i| (TAU * i as f32 / 6.0).sin_cos()).map(|(s, c)| [c, s]).collect();
    let hex_geo = ngon(&hex);
    let hex_prim = b.geometry(&hex_geo.0, &hex_geo.1, &hex_geo.2, &hex_geo.3);
    ltc_render::write_png(&dir.join("screen.png"), &screen_texture())?;
    ltc_render::write_png(&dir.join("rosette.png"), &rosette_texture())?;
    let materials = json!([
        {"name": "floor, glossy", "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.52, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.25}},
        {"name": "chrome", "pbrMetallicRoughness": {"baseColorFactor": [0.95, 0.95, 0.95, 1.0], "metallicFactor": 1.0, "roughnessFactor": 0.08}},
        {"name": "plastic, rough", "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.8, 0.8, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.7}},
        {"name": "gold, medium", "pbrMetallicRoughness": {"baseColorFactor": [1.0, 0.78, 0.34, 1.0], "metallicFactor": 1.0, "roughnessFactor": 0.3}},
        {"name": "screen (textured light)", "emissiveFactor": [1.0, 1.0, 1.0], "emissiveTexture": {"index": 0},
            "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 4.0}},
            "pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 0.0, 1.0], "metallicFactor": 0.0}},
        {"name": "rosette (textured light)", "emissiveFactor": [1.0, 1.0, 1.0], "emissiveTexture": {"index": 1},
            "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 5.0}},
            "pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 0.0, 1.0], "metallicFactor": 0.0}}
    ]);
    let meshes = json!([
        {"name": "floor", "primitives": [with_material(&square_prim, 0)]},
        {"name": "sphere chrome", "primitives": [with_material(&sphere_prim, 1)]},
        {"name": "sphere plastic", "primitives": [with_material(&sphere_prim, 2)]},
        {"name": "sphere gold", "primitives": [with_material(&sphere_prim, 3)]},
        {"name": "screen", "primitives": [with_material(&square_prim, 4)]},
        {"name": "rosette", "primitives": [with_material(&hex_prim, 5)]}
    ]);
    let nodes = json!([
        {"name": "floor", "mesh": 0, "rotation": q([1.0, 0.0, 0.0], -90.0), "scale": [4.0, 3.0, 1.0]},
        {"name": "chrome sphere", "mesh": 1, "translation": [-0.9, 0.4, 0.2], "scale": [0.4, 0.4, 0.4]},
        {"name": "plastic sphere", "mesh": 2, "translation": [0.3, 0.4, 0.6], "scale": [0.4, 0.4, 0.4]},
        {"name": "gold sphere", "mesh": 3, "translation": [1.5, 0.4, 0.1], "scale": [0.4, 0.4, 0.4]},
        {"name": "screen light (textured quad)", "mesh": 4, "translation": [0.0, 0.75, -1.6], "scale": [1.0, 0.5625, 1.0]},
        {"name": "rosette light (textured hexagon)", "mesh": 5, "translation": [-2.3, 1.3, -0.4],
            "rotation": q([0.0, 1.0, 0.0], 50.0), "scale": [0.45, 0.45, 0.45]},
        {"name": "overhead fill", "translation": [0.5, 2.6, 1.0], "rotation": q([1.0, 0.0, 0.0], -90.0),
            "extensions": {"EXT_lights_area": {"light": 0}}},
        {"name": "camera", "translation": [0.0, 1.9, 4.6], "rotation": q([1.0, 0.0, 0.0], -16.0), "camera": 0}
    ]);
    let doc = json!({
        "asset": {"version": "2.0", "generator": "ltc make_default_scene"},
        "extensionsUsed": ["EXT_lights_area", "KHR_materials_emissive_strength"],
        "extensions": {"EXT_lights_area": {"lights": [
            {"name": "fill", "type": "rect", "color": [1.0, 0.97, 0.92], "intensity": 1.5, "size": 0.8, "rect": {"aspect": 1.5}}
        ]}},
        "scene": 0,
        "scenes": [{"nodes": (0..8).collect::<Vec<_>>()}],
        "nodes": nodes,
        "meshes": meshes,
        "materials": materials,
        "textures": [{"source": 0, "sampler": 0}, {"source": 1, "sampler": 0}],
        "samplers": [{"magFilter": 9729, "minFilter": 9987, "wrapS": 33071, "wrapT": 33071}],
        "images": [{"uri": "screen.png"}, {"uri": "rosette.png"}],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.05}}],
        "buffers": [{"uri": "textured.bin", "byteLength": b.bin.len()}],
        "bufferViews": b.views,
        "accessors": b.accessors,
    });
    std::fs::write(dir.join("textured.bin"), &b.bin)?;
    std::fs::write(dir.join("textured.gltf"), serde_json::to_string_pretty(&doc)?)?;
    println!("wrote {} ({} bytes of geometry)", dir.join("textured.gltf").display(), b.bin.len());
    Ok(())
}
