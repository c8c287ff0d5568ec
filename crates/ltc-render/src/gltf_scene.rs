//! glTF 2.0 loading: meshes, metallic-roughness materials (+ `KHR_materials_emissive_strength`),
//! textures, cameras, and polygon lights from
//! * the draft `EXT_lights_area` extension (KhronosGroup/glTF PR 2525), read from the raw
//!   extension JSON: `rect` (width = scale·size·aspect along local X, height = scale·size along
//!   local Y) and `disk` (diameter scale·size), emitting towards local −Z, radiance =
//!   `color × intensity` (nits), scale = the largest |component| of the node's world scale.
//!   A disk is a true disk light ([`ltc_core::Disk`], an ellipse under non-uniform scale),
//!   or with [`GltfOptions::disk_segments`] the regular polygon with the disk's area
//!   ([`crate::scene::disk_polygon`]; the octagon's error against the true disk is in
//!   docs/ACCURACY.md). ltc also reads two types the draft lacks: `sphere` (diameter
//!   scale·size, at the node's origin) and `tube` (a capsule along local X of length
//!   scale·size between its end centres, radius scale·`tube.radius`, default 0.05·size);
//! * emissive planar primitives: a primitive whose material emits (a positive emissive factor ×
//!   strength) becomes one polygon light if it is planar and its boundary is one loop of ≤ 16
//!   vertices (after dropping collinear ones), else one light per coplanar triangle pair (quad)
//!   or triangle. The light emits from the triangles' front faces (two-sided if the material is
//!   double-sided) with the emissive colour × strength; the geometry still draws itself.
//!   An `emissiveTexture` makes such a light a **textured light** (Heitz et al. 2016 §5.3; its
//!   sRGB texels decoded to linear multiply the radiance): the primitive's `TEXCOORD_0` at the
//!   light's vertices define its [`TextureFrame`] by a least-squares affine fit in the light's
//!   plane, exact when the UVs are affine in the position (any triangle; quads and n-gons
//!   mapped without perspective). Non-affine UVs (a projective quad, seams with two UVs at one
//!   corner) get that best affine fit — the light's emission then differs from the drawn
//!   geometry by the fit's residual; UVs without an invertible fit (no `TEXCOORD_0`, all equal)
//!   fall back to [`TextureFrame::for_quad`] / [`TextureFrame::for_polygon`]. The fetch clamps
//!   uv to [0, 1]² (no sampler wrap modes).
//!
//! Every failure is a [`SceneError`] naming the file; nothing panics on a broken file.

use crate::SceneError;
use crate::scene::{AreaLight, Camera, Instance, Mesh, PbrMaterial, Projection, Scene, Texture, disk_polygon};
use crate::scene::{LightImage, LightTextureRef};
use glam::{Mat4, Vec2, Vec3, Vec4};
use ltc_core::texture::TextureFrame;
use ltc_core::{Polygon, PolygonLight};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Sides of the polygon a disk light becomes: an octagon with the disk's area (vertices 5.5%
/// outside the circle, edge midpoints 2.6% inside). 8, not 16, because polygon buffers are sized
/// by the largest light of a scene (see `shaders::compose_for`) and cost grows with them;
/// [`Scene::add_disk_light`] takes any count.
pub const DISK_SEGMENTS: usize = 8;

/// How [`Scene::load_gltf_with`] reads a file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub struct GltfOptions {
    /// `EXT_lights_area` disks as regular polygons of this many sides (3..=16, with the disk's
    /// area) instead of true disks; `None` (the default): true disks.
    pub disk_segments: Option<usize>,
}

impl GltfOptions {
    /// Disks as `segments`-gons (the polygon path: exact horizon clipping, the polygon's shape).
    #[must_use]
    pub fn disks_as_polygons(segments: usize) -> Self {
        Self { disk_segments: Some(segments) }
    }
}

fn invalid(path: &Path, reason: impl Into<String>) -> SceneError {
    SceneError::Invalid { path: path.to_owned(), reason: reason.into() }
}

impl Scene {
    /// Loads a `.gltf` (with external or embedded buffers) or `.glb` file.
    ///
    /// # Errors
    /// [`SceneError::Gltf`] for an unreadable or malformed file,
    /// [`SceneError::MissingBuffer`] for a buffer that cannot be read or is too short (naming it),
    /// [`SceneError::MissingTexture`] for an image that cannot be read or decoded,
    /// [`SceneError::Invalid`] for bad content (accessor types, light parameters).
    pub fn load_gltf(path: &Path) -> Result<Scene, SceneError> {
        Self::load_gltf_with(path, GltfOptions::default())
    }

    /// [`Scene::load_gltf`] with `options`.
    ///
    /// # Errors
    /// As [`Scene::load_gltf`].
    pub fn load_gltf_with(path: &Path, options: GltfOptions) -> Result<Scene, SceneError> {
        let gltf_err = |reason: String| SceneError::Gltf { path: path.to_owned(), reason };
        let bytes = std::fs::read(path).map_err(|e| gltf_err(e.to_string()))?;
        let gltf::Gltf { document, blob } =
            gltf::Gltf::from_slice_without_validation(&bytes).map_err(|e| gltf_err(e.to_string()))?;
        check_what_gltf_assumes(document.as_json()).map_err(gltf_err)?;
        let document = gltf::Document::from_json(document.into_json()).map_err(|e| gltf_err(e.to_string()))?;
        let base = path.parent().unwrap_or_else(|| Path::new("."));
        let buffers = load_buffers(path, &document, base, blob)?;
        let mut textures = Vec::new();
        for image in document.images() {
            let uri = match image.source() {
                gltf::image::Source::Uri { uri, .. } => {
                    if uri.starts_with("data:") {
                        "<data uri>".to_owned()
                    } else {
                        uri.to_owned()
                    }
                }
                gltf::image::Source::View { .. } => "<buffer view>".to_owned(),
            };
            let data = gltf::image::Data::from_source(image.source(), Some(base), &buffers).map_err(|e| {
                SceneError::MissingTexture {
                    path: path.to_owned(),
                    image: image.index(),
                    uri: uri.clone(),
                    reason: e.to_string(),
                }
            })?;
            textures.push(to_rgba8(&data, &uri).ok_or_else(|| SceneError::MissingTexture {
                path: path.to_owned(),
                image: image.index(),
                uri: uri.clone(),
                reason: format!("unsupported pixel format {:?}", data.format),
            })?);
        }
        let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let mut scene = Scene::new(&name);
        scene.textures = textures;
        // glTF textures reference images; our materials reference images directly.
        let tex_image = |t: gltf::texture::Texture<'_>| t.source().index();
        for m in document.materials() {
            let pbr = m.pbr_metallic_roughness();
            let strength = m.emissive_strength().unwrap_or(1.0);
            scene.materials.push(PbrMaterial {
                name: m.name().unwrap_or("").to_owned(),
                base_color: Vec4::from_array(pbr.base_color_factor()),
                base_color_texture: pbr.base_color_texture().map(|t| tex_image(t.texture())),
                metallic: pbr.metallic_factor(),
                roughness: pbr.roughness_factor(),
                metallic_roughness_texture: pbr.metallic_roughness_texture().map(|t| tex_image(t.texture())),
                normal_texture: m.normal_texture().map(|t| tex_image(t.texture())),
                normal_scale: m.normal_texture().map_or(1.0, |t| t.scale()),
                emissive: Vec3::from_array(m.emissive_factor()) * strength,
                emissive_texture: m.emissive_texture().map(|t| tex_image(t.texture())),
                double_sided: m.double_sided(),
                dielectric_f0: 0.04,
            });
        }
        let default_material = scene.materials.len();
        scene.materials.push(PbrMaterial { name: "glTF default".into(), ..PbrMaterial::default() });

        // Meshes: one scene mesh per primitive.
        let mut prim_mesh: HashMap<(usize, usize), (usize, usize)> = HashMap::new();
        for mesh in document.meshes() {
            for prim in mesh.primitives() {
                if prim.mode() != gltf::mesh::Mode::Triangles {
                    continue; // points, lines and strips are not shaded
                }
                check_accessor_types(&prim)
                    .map_err(|e| invalid(path, format!("mesh {} primitive {}: {e}", mesh.index(), prim.index())))?;
                let reader = prim.reader(|b| buffers.get(b.index()).map(|d| d.0.as_slice()));
                let positions: Vec<Vec3> = reader
                    .read_positions()
                    .ok_or_else(|| {
                        invalid(path, format!("mesh {} primitive {}: no POSITION", mesh.index(), prim.index()))
                    })?
                    .map(Vec3::from_array)
                    .collect();
                let n = positions.len();
                let indices: Vec<u32> = match reader.read_indices() {
                    Some(i) => i.into_u32().collect(),
                    None => (0..n as u32).collect(),
                };
                if let Some(bad) = indices.iter().find(|i| **i as usize >= n) {
                    return Err(invalid(path, format!("mesh {}: index {bad} ≥ {n} vertices", mesh.index())));
                }
                let uvs: Vec<Vec2> = reader
                    .read_tex_coords(0)
                    .map_or_else(|| vec![Vec2::ZERO; n], |t| t.into_f32().map(Vec2::from_array).collect());
                let tangents = reader.read_tangents().map(|t| t.map(Vec4::from_array).collect::<Vec<_>>());
                let mut m = Mesh { positions, normals: Vec::new(), uvs, tangents, indices };
                match reader.read_normals() {
                    Some(nr) => m.normals = nr.map(|v| Vec3::from_array(v).normalize_or_zero()).collect(),
                    None => m.compute_normals(),
                }
                if m.uvs.len() != n || m.normals.len() != n || m.tangents.as_ref().is_some_and(|t| t.len() != n) {
                    return Err(invalid(path, format!("mesh {}: attribute counts differ", mesh.index())));
                }
                let material = prim.material().index().unwrap_or(default_material);
                scene.meshes.push(m);
                prim_mesh.insert((mesh.index(), prim.index()), (scene.meshes.len() - 1, material));
            }
        }

        // Area lights defined at the root.
        let area_defs: Vec<serde_json::Value> = document
            .extension_value("EXT_lights_area")
            .and_then(|v| v.get("lights"))
            .and_then(|v| v.as_array())
            .cloned()
            .unwrap_or_default();

        // Nodes of the default (or first) scene.
        let gscene = document.default_scene().or_else(|| document.scenes().next());
        let mut stack: Vec<(gltf::Node<'_>, Mat4)> =
            gscene.map(|s| s.nodes().map(|n| (n, Mat4::IDENTITY)).collect()).unwrap_or_default();
        let mut emissive_instances = Vec::new();
        while let Some((node, parent)) = stack.pop() {
            let local = Mat4::from_cols_array_2d(&node.transform().matrix());
            let world = parent * local;
            if !world.is_finite() {
                return Err(invalid(path, format!("node {}: non-finite transform", node.index())));
            }
            if let Some(mesh) = node.mesh() {
                for prim in mesh.primitives() {
                    if let Some(&(mi, mat)) = prim_mesh.get(&(mesh.index(), prim.index())) {
                        scene.instances.push(Instance { mesh: mi, material: mat, transform: world });
                        if scene.materials[mat].emissive.max_element() > 0.0 {
                            emissive_instances.push(scene.instances.len() - 1);
                        }
                    }
                }
            }
            if let Some(cam) = node.camera()
                && scene.camera.is_none()
            {
                let projection = match cam.projection() {
                    gltf::camera::Projection::Perspective(p) => {
                        Projection::Perspective { yfov: p.yfov(), znear: p.znear(), zfar: p.zfar() }
                    }
                    gltf::camera::Projection::Orthographic(o) => {
                        Projection::Orthographic { xmag: o.xmag(), ymag: o.ymag(), znear: o.znear(), zfar: o.zfar() }
                    }
                };
                // Cameras ignore scale (glTF: the camera transform should be rigid).
                let (_, rot, pos) = world.to_scale_rotation_translation();
                scene.camera =
                    Some(Camera { world_from_camera: Mat4::from_rotation_translation(rot, pos), projection });
            }
            if let Some(ext) = node.extension_value("EXT_lights_area")
                && let Some(idx) = ext.get("light").and_then(serde_json::Value::as_u64)
            {
                let def = area_defs.get(idx as usize).ok_or_else(|| {
                    invalid(path, format!("node {}: EXT_lights_area light {idx} is not defined", node.index()))
                })?;
                scene.lights.push(area_light(path, def, world, idx as usize, options)?);
            }
            for child in node.children() {
                stack.push((child, world));
            }
        }
        // Emissive textures become light images (one per texture, shared by its lights).
        let mut light_image_of: HashMap<usize, usize> = HashMap::new();
        for k in emissive_instances {
            let inst = scene.instances[k];
            let mat = scene.materials[inst.material].clone();
            let mesh = &scene.meshes[inst.mesh];
            let lights = emissive_lights(mesh, inst.transform, mat.emissive, mat.double_sided);
            let frames: Vec<TextureFrame> = lights
                .iter()
                .map(|l| uv_frame(mesh, inst.transform, &l.polygon).unwrap_or_else(|| default_frame(&l.polygon)))
                .collect();
            let image = mat.emissive_texture.map(|t| {
                *light_image_of.entry(t).or_insert_with(|| {
                    let tex = &scene.textures[t];
                    scene.light_images.push(LightImage::from_srgb8(tex.width, tex.height, &tex.rgba8, &tex.name));
                    scene.light_images.len() - 1
                })
            });
            for (i, (l, frame)) in lights.into_iter().zip(frames).enumerate() {
                scene.lights.push(AreaLight {
                    visible: false,
                    name: format!("{} (emissive {i})", mat.name),
                    texture: image.map(|image| LightTextureRef { image, frame }),
                    ..AreaLight::new(l)
                });
            }
        }
        scene.validate().map_err(|e| match e {
            SceneError::Invalid { reason, .. } => invalid(path, reason),
            other => other,
        })?;
        Ok(scene)
    }
}

fn to_rgba8(d: &gltf::image::Data, name: &str) -> Option<Texture> {
    use gltf::image::Format as F;
    let px = (d.width * d.height) as usize;
    let rgba8 = match d.format {
        F::R8G8B8A8 => d.pixels.clone(),
        F::R8G8B8 => d.pixels.chunks_exact(3).flat_map(|c| [c[0], c[1], c[2], 255]).collect(),
        F::R8 => d.pixels.iter().flat_map(|&c| [c, c, c, 255]).collect(),
        F::R8G8 => d.pixels.chunks_exact(2).flat_map(|c| [c[0], c[1], 0, 255]).collect(),
        F::R16G16B16A16 => d.pixels.chunks_exact(2).map(|c| c[1]).collect(),
        F::R16G16B16 => d.pixels.chunks_exact(6).flat_map(|c| [c[1], c[3], c[5], 255]).collect(),
        _ => return None,
    };
    (rgba8.len() == px * 4).then(|| Texture { width: d.width, height: d.height, rgba8, name: name.to_owned() })
}

/// One `EXT_lights_area` light placed by `world`.
fn area_light(
    path: &Path,
    def: &serde_json::Value,
    world: Mat4,
    idx: usize,
    options: GltfOptions,
) -> Result<AreaLight, SceneError> {
    let num =
        |v: Option<&serde_json::Value>, default: f64| v.and_then(serde_json::Value::as_f64).unwrap_or(default) as f32;
    let color = match def.get("color").and_then(|c| c.as_array()) {
        Some(c) if c.len() == 3 => Vec3::new(num(c.first(), 1.0), num(c.get(1), 1.0), num(c.get(2), 1.0)),
        Some(_) => return Err(invalid(path, format!("EXT_lights_area light {idx}: color needs 3 numbers"))),
        None => Vec3::ONE,
    };
    let intensity = num(def.get("intensity"), 1000.0);
    let size = num(def.get("size"), 1.0);
    if !(intensity >= 0.0 && size > 0.0 && color.is_finite() && color.min_element() >= 0.0) {
        return Err(invalid(
            path,
            format!("EXT_lights_area light {idx}: intensity {intensity}, size {size}, color {color}"),
        ));
    }
    let (scale, rot, pos) = world.to_scale_rotation_translation();
    let s = scale.abs().max_element() * size;
    let ax = rot * Vec3::X;
    let ay = rot * Vec3::Y;
    let front = -(rot * Vec3::Z); // emits towards local −Z
    let kind = def.get("type").and_then(|t| t.as_str()).unwrap_or("rect");
    let name = def.get("name").and_then(|n| n.as_str()).unwrap_or("").to_owned();
    let radiance = color * intensity;
    let shape_err = |e: ltc_core::LtcError| invalid(path, format!("EXT_lights_area light {idx}: {e}"));
    let shape = match kind {
        "disk" if options.disk_segments.is_none() => {
            // The node's full transform: a non-uniform scale makes an ellipse. Its half-axes
            // (local X, Y scaled) are ordered so that u × v is the emitting −Z side.
            let u = world.transform_vector3(Vec3::X * 0.5 * size);
            let v = world.transform_vector3(Vec3::Y * 0.5 * size);
            let (u, v) = if u.cross(v).dot(front) < 0.0 { (v, u) } else { (u, v) };
            Some(ltc_core::Shape::Disk(ltc_core::Disk::try_new(pos, u, v).map_err(shape_err)?))
        }
        "sphere" => Some(ltc_core::Shape::Sphere(ltc_core::Sphere::try_new(pos, 0.5 * s).map_err(shape_err)?)),
        "tube" => {
            let radius =
                num(def.get("tube").and_then(|t| t.get("radius")), f64::from(0.05 * size)) * scale.abs().max_element();
            let half = ax * 0.5 * s;
            Some(ltc_core::Shape::Tube(ltc_core::Tube::try_new(pos - half, pos + half, radius).map_err(shape_err)?))
        }
        _ => None,
    };
    if let Some(shape) = shape {
        let light = ltc_core::ShapeLight { shape, radiance, two_sided: false };
        return Ok(AreaLight { name, ..AreaLight::from_shape(light) });
    }
    let vertices = match kind {
        "rect" => {
            let aspect = num(def.get("rect").and_then(|r| r.get("aspect")), 1.0);
            let (hw, hh) = (0.5 * s * aspect, 0.5 * s);
            // Counter-clockwise seen from −Z: Y × X = −Z.
            let (a, b) = (ay * hh, ax * hw);
            vec![pos - a - b, pos + a - b, pos + a + b, pos - a + b]
        }
        "disk" => disk_polygon(pos, front, 0.5 * s, options.disk_segments.unwrap_or(DISK_SEGMENTS)),
        other => return Err(invalid(path, format!("EXT_lights_area light {idx}: unknown type {other:?}"))),
    };
    let polygon =
        Polygon::try_new(&vertices).map_err(|e| invalid(path, format!("EXT_lights_area light {idx}: {e}")))?;
    // A mirroring node transform (negative determinant) reverses the winding: the light still
    // emits towards the node's −Z (found by the mutation fuzz, which tripped an assertion here).
    let polygon = if polygon.normal().dot(front) < 0.0 { polygon.reversed() } else { polygon };
    Ok(AreaLight { name, ..AreaLight::new(PolygonLight { polygon, radiance, two_sided: false }) })
}

fn default_frame(p: &Polygon) -> TextureFrame {
    if p.len() == 4 { TextureFrame::for_quad(p) } else { TextureFrame::for_polygon(p) }
}

/// The texture frame of a light made from `mesh` (placed by `world`): the least-squares affine
/// map `uv = c + J·q` (q = coordinates in the light's plane) through the mesh vertices at the
/// polygon's corners, inverted into a [`TextureFrame`]. `None` without ≥ 3 such vertices or
/// with a singular `J` (see the module docs).
#[must_use]
pub fn uv_frame(mesh: &Mesh, world: Mat4, polygon: &Polygon) -> Option<TextureFrame> {
    use glam::{DMat3, DVec2, DVec3};
    let v = polygon.vertices();
    let o = v[0];
    let e1 = (v[1] - v[0]).try_normalize()?;
    let e2 = polygon.normal().cross(e1);
    let extent = v.iter().map(|p| p.distance(o)).fold(0.0, f32::max);
    let mut pts: Vec<(DVec2, DVec2)> = Vec::new();
    for (p, uv) in mesh.positions.iter().zip(&mesh.uvs) {
        let w = world.transform_point3(*p);
        if v.iter().any(|c| c.distance(w) <= 1e-5 * extent) {
            let d = w - o;
            pts.push((DVec2::new(f64::from(d.dot(e1)), f64::from(d.dot(e2))), uv.as_dvec2()));
        }
    }
    if pts.len() < 3 {
        return None;
    }
    // Normal equations of [1, qx, qy] → u and → v (f64).
    let mut ata = DMat3::ZERO;
    let (mut atu, mut atv) = (DVec3::ZERO, DVec3::ZERO);
    for (q, uv) in &pts {
        let r = DVec3::new(1.0, q.x, q.y);
        ata += DMat3::from_cols(r * r.x, r * r.y, r * r.z);
        atu += r * uv.x;
        atv += r * uv.y;
    }
    if ata.determinant().abs() < 1e-12 * ata.x_axis.x.powi(3).max(1e-300) {
        return None;
    }
    let inv = ata.inverse();
    let (su, sv) = (inv * atu, inv * atv);
    // uv = c + J q with J = [[su.y, su.z], [sv.y, sv.z]] (rows).
    let c = DVec2::new(su.x, sv.x);
    let j = glam::DMat2::from_cols(DVec2::new(su.y, sv.y), DVec2::new(su.z, sv.z));
    let det = j.determinant();
    if !det.is_finite() || det.abs() <= 1e-12 {
        return None;
    }
    let ji = j.inverse();
    let q0 = ji * -c;
    let to_world = |q: DVec2| e1 * q.x as f32 + e2 * q.y as f32;
    Some(TextureFrame { origin: o + to_world(q0), u_axis: to_world(ji.x_axis), v_axis: to_world(ji.y_axis) })
}

/// Polygon lights from an emissive primitive (see the module docs).
#[must_use]
pub fn emissive_lights(mesh: &Mesh, world: Mat4, radiance: Vec3, two_sided: bool) -> Vec<PolygonLight> {
    let p: Vec<Vec3> = mesh.positions.iter().map(|v| world.transform_point3(*v)).collect();
    let tris: Vec<[u32; 3]> = mesh.indices.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect();
    let make = |v: &[Vec3]| Polygon::try_new(v).ok().map(|polygon| PolygonLight { polygon, radiance, two_sided });
    if let Some(loop_) = planar_boundary(&p, &tris)
        && let Some(l) = make(&loop_)
    {
        return vec![l];
    }
    // Fallback: pair triangles sharing an edge into convex coplanar quads, else single triangles.
    let mut used = vec![false; tris.len()];
    let mut out = Vec::new();
    for i in 0..tris.len() {
        if used[i] {
            continue;
        }
        used[i] = true;
        let t = tris[i];
        let mut merged = None;
        for j in i + 1..tris.len() {
            if used[j] {
                continue;
            }
            if let Some(q) = quad_of(&p, t, tris[j]) {
                merged = Some((j, q));
                break;
            }
        }
        match merged {
            Some((j, q)) => {
                used[j] = true;
                out.extend(make(&q));
            }
            None => out.extend(make(&[p[t[0] as usize], p[t[1] as usize], p[t[2] as usize]])),
        }
    }
    out
}

/// The single boundary loop of a planar triangle set, counter-clockwise about its normal,
/// without collinear vertices, if it has ≤ 16 vertices.
fn planar_boundary(p: &[Vec3], tris: &[[u32; 3]]) -> Option<Vec<Vec3>> {
    if tris.is_empty() {
        return None;
    }
    // Weld by position so that split vertices (different normals/uvs) join.
    let key = |v: Vec3| (v.x.to_bits(), v.y.to_bits(), v.z.to_bits());
    let mut ids: HashMap<(u32, u32, u32), usize> = HashMap::new();
    let mut pos = Vec::new();
    let mut id = |v: Vec3| {
        let n = ids.len();
        *ids.entry(key(v)).or_insert_with(|| {
            pos.push(v);
            n
        })
    };
    let welded: Vec<[usize; 3]> = tris.iter().map(|t| t.map(|i| id(p[i as usize]))).collect();
    // Plane.
    let mut area = Vec3::ZERO;
    for t in &welded {
        area += (pos[t[1]] - pos[t[0]]).cross(pos[t[2]] - pos[t[0]]);
    }
    let n = area.try_normalize()?;
    let extent = pos.iter().map(|v| v.distance(pos[0])).fold(0.0, f32::max);
    if pos.iter().any(|v| (*v - pos[0]).dot(n).abs() > 1e-4 * extent) {
        return None;
    }
    // Boundary edges: directed edges whose reverse is absent.
    let mut edges: HashMap<(usize, usize), usize> = HashMap::new();
    for t in &welded {
        for k in 0..3 {
            *edges.entry((t[k], t[(k + 1) % 3])).or_insert(0) += 1;
        }
    }
    let boundary: Vec<(usize, usize)> = edges.keys().filter(|(a, b)| !edges.contains_key(&(*b, *a))).copied().collect();
    let mut next: HashMap<usize, usize> = HashMap::new();
    for (a, b) in &boundary {
        if next.insert(*a, *b).is_some() {
            return None; // a vertex with two outgoing boundary edges: not one simple loop
        }
    }
    // The smallest vertex index starts the loop: the HashMap's order changes from process to
    // process, and with it would the polygon's first vertex (and its f32 rounding everywhere).
    let start = boundary.iter().map(|(a, _)| *a).min()?;
    let mut loop_ = vec![start];
    let mut cur = start;
    loop {
        cur = *next.get(&cur)?;
        if cur == start {
            break;
        }
        loop_.push(cur);
        if loop_.len() > boundary.len() {
            return None;
        }
    }
    if loop_.len() != boundary.len() {
        return None; // more than one loop (holes, several islands)
    }
    // Drop collinear vertices.
    let v: Vec<Vec3> = loop_.iter().map(|i| pos[*i]).collect();
    let m = v.len();
    let kept: Vec<Vec3> = (0..m)
        .filter(|&i| {
            let (a, b, c) = (v[(i + m - 1) % m], v[i], v[(i + 1) % m]);
            (b - a).cross(c - b).length() > 1e-6 * (b - a).length() * (c - b).length()
        })
        .map(|i| v[i])
        .collect();
    (3..=ltc_core::MAX_VERTICES).contains(&kept.len()).then_some(kept)
}

/// Two triangles sharing an edge (in opposite directions) that form a convex coplanar quad.
fn quad_of(p: &[Vec3], a: [u32; 3], b: [u32; 3]) -> Option<Vec<Vec3>> {
    for i in 0..3 {
        let (e0, e1) = (a[i], a[(i + 1) % 3]);
        for j in 0..3 {
            if b[j] == e1 && b[(j + 1) % 3] == e0 {
                let opp_a = a[(i + 2) % 3];
                let opp_b = b[(j + 2) % 3];
                let q = [p[e0 as usize], p[opp_b as usize], p[e1 as usize], p[opp_a as usize]];
                let n = (q[1] - q[0]).cross(q[2] - q[0]) + (q[2] - q[0]).cross(q[3] - q[0]);
                let convex =
                    (0..4).all(|k| (q[(k + 1) % 4] - q[k]).cross(q[(k + 2) % 4] - q[(k + 1) % 4]).dot(n) > 0.0);
                let planar = n.try_normalize().is_some_and(|nn| {
                    (q[3] - q[0]).dot(nn).abs() <= 1e-4 * (q[2] - q[0]).length()
                        && (q[1] - q[0]).dot(nn).abs() <= 1e-4 * (q[2] - q[0]).length()
                });
                return (convex && planar).then(|| q.to_vec());
            }
        }
    }
    None
}

/// The path a scene built in code reports in errors.
#[must_use]
pub fn code_path(name: &str) -> PathBuf {
    PathBuf::from(format!("<scene {name}>"))
}

/// What gltf 1.4.1 assumes of a document and panics on when it is false, found by the mutation
/// fuzz in `tests/scene.rs` (its validation does not check these): a primitive's POSITION
/// accessor index exists (gltf-json `mesh.rs:151` indexes unchecked), and an image has a `uri`
/// or a `bufferView` with a `mimeType` (`image.rs:124-128` unwrap). Refused as typed errors first.
fn check_what_gltf_assumes(root: &gltf::json::Root) -> Result<(), String> {
    for (i, image) in root.images.iter().enumerate() {
        let ok = match (&image.uri, &image.buffer_view) {
            (Some(_), None) => true,
            (None, Some(_)) => image.mime_type.is_some(),
            _ => false,
        };
        if !ok {
            return Err(format!("image {i}: needs a uri, or a bufferView with a mimeType"));
        }
    }
    use gltf::json::mesh::Semantic;
    use gltf::json::validation::Checked;
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (k, prim) in mesh.primitives.iter().enumerate() {
            if let Some(a) = prim.attributes.get(&Checked::Valid(Semantic::Positions))
                && a.value() >= root.accessors.len()
            {
                return Err(format!(
                    "mesh {m} primitive {k}: POSITION accessor {} does not exist ({} accessors)",
                    a.value(),
                    root.accessors.len()
                ));
            }
        }
    }
    Ok(())
}

/// The accessor types glTF 2.0 allows for what ltc reads; gltf 1.4.1's readers hit
/// `unreachable!()` on others (e.g. float indices), and its validation lets them through.
fn check_accessor_types(prim: &gltf::Primitive<'_>) -> Result<(), String> {
    use gltf::accessor::{DataType as T, Dimensions as D};
    use gltf::mesh::Semantic;
    let check = |what: &str, a: Option<gltf::Accessor<'_>>, types: &[T], dims: D| match a {
        Some(a) if !types.contains(&a.data_type()) || a.dimensions() != dims => Err(format!(
            "{what} accessor {} is {:?} {:?}, glTF allows {types:?} {dims:?}",
            a.index(),
            a.data_type(),
            a.dimensions()
        )),
        _ => Ok(()),
    };
    check("POSITION", prim.get(&Semantic::Positions), &[T::F32], D::Vec3)?;
    check("NORMAL", prim.get(&Semantic::Normals), &[T::F32], D::Vec3)?;
    check("TANGENT", prim.get(&Semantic::Tangents), &[T::F32], D::Vec4)?;
    check("TEXCOORD_0", prim.get(&Semantic::TexCoords(0)), &[T::F32, T::U8, T::U16], D::Vec2)?;
    check("indices", prim.indices(), &[T::U8, T::U16, T::U32], D::Scalar)
}

/// Every buffer of `document` (as `gltf::import_buffers`, one at a time so that an error names
/// the buffer and the file it refers to, not only the .gltf).
fn load_buffers(
    path: &Path,
    document: &gltf::Document,
    base: &Path,
    mut blob: Option<Vec<u8>>,
) -> Result<Vec<gltf::buffer::Data>, SceneError> {
    let mut buffers = Vec::new();
    for buffer in document.buffers() {
        let uri = match buffer.source() {
            gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => "<data uri>".to_owned(),
            gltf::buffer::Source::Uri(uri) => base.join(uri).display().to_string(),
            gltf::buffer::Source::Bin => "<GLB binary chunk>".to_owned(),
        };
        let fail = |reason: String| SceneError::MissingBuffer {
            path: path.to_owned(),
            buffer: buffer.index(),
            uri: uri.clone(),
            reason,
        };
        let data = gltf::buffer::Data::from_source_and_blob(buffer.source(), Some(base), &mut blob)
            .map_err(|e| fail(e.to_string()))?;
        if data.len() < buffer.length() {
            return Err(fail(format!("{} bytes, the document declares {}", data.len(), buffer.length())));
        }
        buffers.push(data);
    }
    Ok(buffers)
}
