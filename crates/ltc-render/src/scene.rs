//! The scene description: plain Rust data, no GPU types. Build one in code, or load glTF with
//! [`Scene::load_gltf`]. [`crate::Renderer::prepare`] packs it for the GPU.
//!
//! Units and conventions are ltc-core's: right-handed world, metres, linear RGB radiance
//! (W·sr⁻¹·m⁻² or nits, consistently); a polygon light emits from its front (counter-clockwise
//! seen from the front).

use crate::SceneError;
use glam::{Mat4, Vec2, Vec3, Vec4};
use ltc_core::shapes::{Shape, ShapeLight};
use ltc_core::texture::TextureFrame;
use ltc_core::{LtcError, Polygon, PolygonLight};
use std::path::PathBuf;

/// A triangle mesh (one glTF primitive). Attributes are per vertex; `indices` are triangles.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Object-space positions.
    pub positions: Vec<Vec3>,
    /// Unit normals (computed from the faces when a file has none).
    pub normals: Vec<Vec3>,
    /// Texture coordinates (zeros when absent).
    pub uvs: Vec<Vec2>,
    /// Tangents with the bitangent sign in w (computed from the UVs when absent and needed).
    pub tangents: Option<Vec<Vec4>>,
    /// Triangle list.
    pub indices: Vec<u32>,
}

impl Mesh {
    /// The square `[−half, half]²` of the plane y = 0, facing +Y (two triangles, uv 0): the
    /// floor of the benches, the tests and the examples' built scenes.
    #[must_use]
    pub fn floor(half: f32) -> Self {
        Self {
            positions: vec![
                Vec3::new(-half, 0.0, half),
                Vec3::new(half, 0.0, half),
                Vec3::new(half, 0.0, -half),
                Vec3::new(-half, 0.0, -half),
            ],
            normals: vec![Vec3::Y; 4],
            uvs: vec![Vec2::ZERO; 4],
            tangents: None,
            indices: vec![0, 1, 2, 0, 2, 3],
        }
    }

    /// Object-space bounds `(min, max)`.
    #[must_use]
    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.positions
            .iter()
            .fold((Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)), |(lo, hi), p| (lo.min(*p), hi.max(*p)))
    }

    /// Fills `normals` with area-weighted face normals.
    pub fn compute_normals(&mut self) {
        let mut n = vec![Vec3::ZERO; self.positions.len()];
        for t in self.indices.chunks_exact(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| self.positions[i as usize]);
            let f = (b - a).cross(c - a);
            for i in t {
                n[*i as usize] += f;
            }
        }
        self.normals = n.into_iter().map(|v| v.try_normalize().unwrap_or(Vec3::Y)).collect();
    }

    /// Fills `tangents` from the UV gradients (per-triangle accumulation, Lengyel 2001; not
    /// MikkTSpace, so normal maps baked with MikkTSpace may show small seams).
    pub fn compute_tangents(&mut self) {
        let count = self.positions.len();
        let mut t = vec![Vec3::ZERO; count];
        let mut b = vec![Vec3::ZERO; count];
        for tri in self.indices.chunks_exact(3) {
            let [i0, i1, i2] = [tri[0], tri[1], tri[2]].map(|i| i as usize);
            let (p0, p1, p2) = (self.positions[i0], self.positions[i1], self.positions[i2]);
            let (w0, w1, w2) = (self.uvs[i0], self.uvs[i1], self.uvs[i2]);
            let (e1, e2) = (p1 - p0, p2 - p0);
            let (d1, d2) = (w1 - w0, w2 - w0);
            let det = d1.x * d2.y - d2.x * d1.y;
            if det.abs() < 1e-20 {
                continue;
            }
            let r = 1.0 / det;
            let sdir = (e1 * d2.y - e2 * d1.y) * r;
            let tdir = (e2 * d1.x - e1 * d2.x) * r;
            for i in [i0, i1, i2] {
                t[i] += sdir;
                b[i] += tdir;
            }
        }
        let tangents = (0..count)
            .map(|i| {
                let n = self.normals[i];
                let tt = (t[i] - n * n.dot(t[i])).try_normalize().unwrap_or_else(|| n.any_orthonormal_vector());
                let w = if n.cross(tt).dot(b[i]) < 0.0 { -1.0 } else { 1.0 };
                tt.extend(w)
            })
            .collect();
        self.tangents = Some(tangents);
    }
}

/// An RGBA8 image (straight alpha). Its colour space is decided by its use: base-colour and
/// emissive textures are sRGB-encoded, metallic-roughness and normal textures linear (glTF 2.0).
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width × height × 4` bytes, rows top to bottom.
    pub rgba8: Vec<u8>,
    /// Name or URI, for messages.
    pub name: String,
}

/// A metallic-roughness PBR material (glTF 2.0 core + `KHR_materials_emissive_strength`).
#[derive(Clone, Debug, PartialEq)]
pub struct PbrMaterial {
    /// Name, for messages.
    pub name: String,
    /// Linear base colour factor (rgba).
    pub base_color: Vec4,
    /// Base-colour texture (sRGB), multiplied with the factor.
    pub base_color_texture: Option<usize>,
    /// Metallic factor.
    pub metallic: f32,
    /// Perceptual roughness factor `√α`.
    pub roughness: f32,
    /// Metallic (B) and roughness (G) texture, linear.
    pub metallic_roughness_texture: Option<usize>,
    /// Tangent-space normal map, linear.
    pub normal_texture: Option<usize>,
    /// Normal-map scale.
    pub normal_scale: f32,
    /// Emissive factor × strength, linear RGB.
    pub emissive: Vec3,
    /// Emissive texture (sRGB).
    pub emissive_texture: Option<usize>,
    /// Both faces are rendered (and an emissive one becomes a two-sided light).
    pub double_sided: bool,
    /// Dielectric F0 (0.04 = IOR 1.5).
    pub dielectric_f0: f32,
}

impl Default for PbrMaterial {
    fn default() -> Self {
        Self {
            name: String::new(),
            base_color: Vec4::ONE,
            base_color_texture: None,
            metallic: 1.0,
            roughness: 1.0,
            metallic_roughness_texture: None,
            normal_texture: None,
            normal_scale: 1.0,
            emissive: Vec3::ZERO,
            emissive_texture: None,
            double_sided: false,
            dielectric_f0: 0.04,
        }
    }
}

impl PbrMaterial {
    /// A plain material without textures.
    #[must_use]
    pub fn new(base_color: Vec3, metallic: f32, roughness: f32) -> Self {
        Self { base_color: base_color.extend(1.0), metallic, roughness, ..Self::default() }
    }

    /// The untextured ltc-core material (what the CPU shades when no texture is sampled).
    #[must_use]
    pub fn core(&self) -> ltc_core::Material {
        ltc_core::Material {
            base_color: self.base_color.truncate(),
            metallic: self.metallic.clamp(0.0, 1.0),
            roughness: self.roughness.clamp(0.0, 1.0),
            dielectric_f0: self.dielectric_f0,
        }
    }
}

/// A mesh placed in the world with a material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Instance {
    /// Index into [`Scene::meshes`].
    pub mesh: usize,
    /// Index into [`Scene::materials`].
    pub material: usize,
    /// Object → world.
    pub transform: Mat4,
}

pub use crate::light_image::LightImage;

/// How a light uses a [`LightImage`]: its emitted radiance at a point is
/// `light.radiance × image(uv)`, `uv` from `frame` (an affine map of the light's plane,
/// [`TextureFrame::for_quad`] / [`TextureFrame::for_polygon`] or one fitted to a mesh's UVs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightTextureRef {
    /// Index into [`Scene::light_images`].
    pub image: usize,
    /// World-space texture frame of the light's plane.
    pub frame: TextureFrame,
}

/// A polygon light — or a disk, sphere, line or tube light — with its renderer-side options.
#[derive(Clone, Debug, PartialEq)]
pub struct AreaLight {
    /// Shape, radiance, sidedness (ltc-core's description). For a [`Self::shape`] light the
    /// polygon is the shape's outline ([`shape_outline`]): what culling bounds and what the
    /// light's own drawing use; it is not what shades.
    pub light: PolygonLight,
    /// A disk, ellipse, sphere, line or tube light (ltc-core's [`Shape`], shaded by
    /// [`ltc_core::shapes::shade_shape`] and its WGSL twin) instead of the polygon; `None` for a
    /// polygon light. Made by [`AreaLight::from_shape`].
    pub shape: Option<Shape>,
    /// Optional culling range: points farther than this from the light's bounding sphere get
    /// no light from it (a hard cut, for performance; `None` = unlimited, physically correct).
    pub range: Option<f32>,
    /// Draw the light's polygon (its radiance) into the image. Lights made from emissive
    /// geometry set this to false: the geometry draws itself.
    pub visible: bool,
    /// Name, for messages.
    pub name: String,
    /// A light texture modulating the radiance (Heitz et al. 2016 §5.3); `None` = constant.
    pub texture: Option<LightTextureRef>,
}

impl AreaLight {
    /// A visible, untextured light without range.
    #[must_use]
    pub fn new(light: PolygonLight) -> Self {
        Self { light, shape: None, range: None, visible: true, name: String::new(), texture: None }
    }

    /// A visible, untextured light of `shape` (ltc-core's [`ShapeLight`]): its outline polygon
    /// ([`shape_outline`]) bounds it; spheres, lines and tubes emit all around, so their outline
    /// is two-sided.
    #[must_use]
    pub fn from_shape(light: ShapeLight) -> Self {
        let two_sided = match light.shape {
            Shape::Disk(_) => light.two_sided,
            Shape::Sphere(_) | Shape::Line(_) | Shape::Tube(_) => true,
        };
        let polygon = Polygon::new(&shape_outline(&light.shape));
        Self { shape: Some(light.shape), ..Self::new(PolygonLight { polygon, radiance: light.radiance, two_sided }) }
    }

    /// ltc-core's description of a [`Self::shape`] light.
    #[must_use]
    pub fn shape_light(&self) -> Option<ShapeLight> {
        self.shape.map(|shape| ShapeLight { shape, radiance: self.light.radiance, two_sided: self.light.two_sided })
    }

    /// The same light textured by `image` (an index into [`Scene::light_images`]) with the
    /// default frame of its polygon: [`TextureFrame::for_quad`] for 4 vertices (vertex 0 →
    /// uv (0,0), 1 → (1,0), 3 → (0,1)), else [`TextureFrame::for_polygon`].
    #[must_use]
    pub fn with_texture(self, image: usize) -> Self {
        let p = &self.light.polygon;
        let frame = if p.len() == 4 { TextureFrame::for_quad(p) } else { TextureFrame::for_polygon(p) };
        Self { texture: Some(LightTextureRef { image, frame }), ..self }
    }
}

/// A point light (the benchmark's floor; also usable in scenes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointLight {
    /// World position.
    pub position: Vec3,
    /// Radiant intensity, linear RGB (W/sr per channel).
    pub intensity: Vec3,
}

/// Camera projection (glTF 2.0 camera model).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Perspective with vertical field of view `yfov` (radians).
    Perspective {
        /// Vertical field of view, radians.
        yfov: f32,
        /// Near plane.
        znear: f32,
        /// Far plane (`None` = infinite).
        zfar: Option<f32>,
    },
    /// Orthographic with half extents.
    Orthographic {
        /// Half width.
        xmag: f32,
        /// Half height.
        ymag: f32,
        /// Near plane.
        znear: f32,
        /// Far plane.
        zfar: f32,
    },
}

/// A camera: `world_from_camera` places it (it looks down its −Z with +Y up, as glTF's).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Camera → world (rigid).
    pub world_from_camera: Mat4,
    /// The projection.
    pub projection: Projection,
}

impl Camera {
    /// A perspective camera at `eye` looking at `target`.
    #[must_use]
    pub fn look_at(eye: Vec3, target: Vec3, up: Vec3, yfov: f32) -> Self {
        Self {
            world_from_camera: Mat4::look_at_rh(eye, target, up).inverse(),
            projection: Projection::Perspective { yfov, znear: 0.05, zfar: None },
        }
    }

    /// Eye position.
    #[must_use]
    pub fn position(&self) -> Vec3 {
        self.world_from_camera.w_axis.truncate()
    }

    /// World → view.
    #[must_use]
    pub fn view(&self) -> Mat4 {
        self.world_from_camera.inverse()
    }

    /// View → clip (wgpu depth range 0..1) for an aspect ratio width/height.
    #[must_use]
    pub fn projection(&self, aspect: f32) -> Mat4 {
        match self.projection {
            Projection::Perspective { yfov, znear, zfar: None } => Mat4::perspective_infinite_rh(yfov, aspect, znear),
            Projection::Perspective { yfov, znear, zfar: Some(f) } => Mat4::perspective_rh(yfov, aspect, znear, f),
            Projection::Orthographic { xmag: _, ymag, znear, zfar } => {
                // glTF's xmag is advisory; the aspect of the target wins (no stretching).
                let x = ymag * aspect;
                Mat4::orthographic_rh(-x, x, -ymag, ymag, znear, zfar)
            }
        }
    }

    /// World → clip.
    #[must_use]
    pub fn view_proj(&self, aspect: f32) -> Mat4 {
        self.projection(aspect) * self.view()
    }

    /// The primary ray through a pixel position (pixel units, y down, centres at +0.5) of a
    /// `width × height` image: origin and unit direction. The CPU fallback and the tests use it
    /// to find the points the GPU shades.
    #[must_use]
    pub fn ray(&self, px: Vec2, width: u32, height: u32) -> (Vec3, Vec3) {
        let ndc = Vec2::new(px.x / width as f32 * 2.0 - 1.0, 1.0 - px.y / height as f32 * 2.0);
        let inv = self.view_proj(width as f32 / height as f32).inverse();
        // glam's projections map the near plane to depth 0 (the infinite one: far to 1).
        let near = inv.project_point3(ndc.extend(0.0));
        let far = inv.project_point3(ndc.extend(0.5));
        match self.projection {
            Projection::Perspective { .. } => {
                let o = self.position();
                (o, (far - o).normalize())
            }
            Projection::Orthographic { .. } => (near, (far - near).normalize()),
        }
    }
}

/// A whole scene.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scene {
    /// Name (file stem or given).
    pub name: String,
    /// Meshes.
    pub meshes: Vec<Mesh>,
    /// Materials.
    pub materials: Vec<PbrMaterial>,
    /// Textures.
    pub textures: Vec<Texture>,
    /// Placed meshes.
    pub instances: Vec<Instance>,
    /// Polygon lights.
    pub lights: Vec<AreaLight>,
    /// Light textures ([`AreaLight::texture`] refers to them).
    pub light_images: Vec<LightImage>,
    /// Point lights.
    pub point_lights: Vec<PointLight>,
    /// The scene's camera, if it has one ([`Scene::camera_or_default`] frames the scene).
    pub camera: Option<Camera>,
}

impl Scene {
    /// An empty scene.
    #[must_use]
    pub fn new(name: &str) -> Self {
        Self { name: name.to_owned(), ..Self::default() }
    }

    /// Adds a mesh, returns its index.
    pub fn add_mesh(&mut self, mesh: Mesh) -> usize {
        self.meshes.push(mesh);
        self.meshes.len() - 1
    }

    /// Adds a material, returns its index.
    pub fn add_material(&mut self, material: PbrMaterial) -> usize {
        self.materials.push(material);
        self.materials.len() - 1
    }

    /// Places a mesh.
    pub fn add_instance(&mut self, mesh: usize, material: usize, transform: Mat4) {
        self.instances.push(Instance { mesh, material, transform });
    }

    /// Adds a light.
    pub fn add_light(&mut self, light: AreaLight) {
        self.lights.push(light);
    }

    /// Adds a light texture, returns its index (for [`AreaLight::with_texture`]).
    pub fn add_light_image(&mut self, image: LightImage) -> usize {
        self.light_images.push(image);
        self.light_images.len() - 1
    }

    /// Whether some light is textured (selects [`crate::PipelineKey::TEXTURED`]).
    #[must_use]
    pub fn has_textured_lights(&self) -> bool {
        self.lights.iter().any(|l| l.texture.is_some())
    }

    /// Adds a polygon light from world-space vertices (counter-clockwise seen from the side it
    /// emits to, unless `two_sided`).
    ///
    /// # Errors
    /// The polygon's [`LtcError`] (vertex count, planarity, degeneracy, non-finite).
    pub fn add_polygon_light(&mut self, vertices: &[Vec3], radiance: Vec3, two_sided: bool) -> Result<(), LtcError> {
        let polygon = Polygon::try_new(vertices)?;
        self.add_light(AreaLight::new(PolygonLight { polygon, radiance, two_sided }));
        Ok(())
    }

    /// Adds a rectangle `center ± half_x ± half_y` emitting towards `half_x × half_y`.
    ///
    /// # Errors
    /// As [`Scene::add_polygon_light`].
    pub fn add_rect_light(
        &mut self,
        center: Vec3,
        half_x: Vec3,
        half_y: Vec3,
        radiance: Vec3,
        two_sided: bool,
    ) -> Result<(), LtcError> {
        let v =
            [center - half_x - half_y, center + half_x - half_y, center + half_x + half_y, center - half_x + half_y];
        self.add_polygon_light(&v, radiance, two_sided)
    }

    /// Adds a disk of `radius` facing `normal`, approximated by a regular `segments`-gon with
    /// the disk's area (circumradius `r·√(2π / (n·sin(2π/n)))`), see [`disk_polygon`].
    ///
    /// # Errors
    /// As [`Scene::add_polygon_light`].
    pub fn add_disk_light(
        &mut self,
        center: Vec3,
        normal: Vec3,
        radius: f32,
        segments: usize,
        radiance: Vec3,
        two_sided: bool,
    ) -> Result<(), LtcError> {
        let v = disk_polygon(center, normal, radius, segments);
        self.add_polygon_light(&v, radiance, two_sided)
    }

    /// Adds a point light.
    pub fn add_point_light(&mut self, position: Vec3, intensity: Vec3) {
        self.point_lights.push(PointLight { position, intensity });
    }

    /// World-space bounds of all instances and lights.
    #[must_use]
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for inst in &self.instances {
            if let Some(m) = self.meshes.get(inst.mesh) {
                for p in &m.positions {
                    let w = inst.transform.transform_point3(*p);
                    lo = lo.min(w);
                    hi = hi.max(w);
                }
            }
        }
        for l in &self.lights {
            for v in l.light.polygon.vertices() {
                lo = lo.min(*v);
                hi = hi.max(*v);
            }
        }
        if lo.x > hi.x { (Vec3::splat(-1.0), Vec3::splat(1.0)) } else { (lo, hi) }
    }

    /// The scene's camera, or one framing [`Scene::bounds`] from the front and above.
    #[must_use]
    pub fn camera_or_default(&self) -> Camera {
        self.camera.unwrap_or_else(|| {
            let (lo, hi) = self.bounds();
            let c = 0.5 * (lo + hi);
            let r = 0.5 * (hi - lo).length().max(1e-3);
            let eye = c + Vec3::new(0.0, 0.5, 1.0).normalize() * r * 2.2;
            Camera::look_at(eye, c, Vec3::Y, 45f32.to_radians())
        })
    }

    /// Checks references and attribute lengths.
    ///
    /// # Errors
    /// [`SceneError::Invalid`] naming the first problem.
    pub fn validate(&self) -> Result<(), SceneError> {
        let bad =
            |reason: String| Err(SceneError::Invalid { path: PathBuf::from(format!("<scene {}>", self.name)), reason });
        for (i, m) in self.meshes.iter().enumerate() {
            let n = m.positions.len();
            if m.normals.len() != n || m.uvs.len() != n || m.tangents.as_ref().is_some_and(|t| t.len() != n) {
                return bad(format!("mesh {i}: attribute lengths differ from {n} positions"));
            }
            if m.indices.len() % 3 != 0 {
                return bad(format!("mesh {i}: {} indices is not a triangle list", m.indices.len()));
            }
            if let Some(k) = m.indices.iter().find(|k| **k as usize >= n) {
                return bad(format!("mesh {i}: index {k} out of range ({n} vertices)"));
            }
            if m.positions.iter().any(|p| !p.is_finite()) {
                return bad(format!("mesh {i}: non-finite position"));
            }
        }
        for (i, inst) in self.instances.iter().enumerate() {
            if inst.mesh >= self.meshes.len() || inst.material >= self.materials.len() {
                return bad(format!("instance {i}: mesh {} / material {} out of range", inst.mesh, inst.material));
            }
        }
        for (i, m) in self.materials.iter().enumerate() {
            for t in [m.base_color_texture, m.metallic_roughness_texture, m.normal_texture, m.emissive_texture]
                .into_iter()
                .flatten()
            {
                if t >= self.textures.len() {
                    return bad(format!("material {i} ({}): texture {t} out of range", m.name));
                }
            }
        }
        for (i, t) in self.textures.iter().enumerate() {
            if t.rgba8.len() as u64 != u64::from(t.width) * u64::from(t.height) * 4 || t.width == 0 || t.height == 0 {
                return bad(format!("texture {i} ({}): {} bytes for {}×{}", t.name, t.rgba8.len(), t.width, t.height));
            }
        }
        validate_lights(&self.name, &self.lights, self.light_images.len())?;
        validate_images(&self.name, &self.light_images)?;
        Ok(())
    }

    /// Features of the scene that select shader variants.
    #[must_use]
    pub fn has_two_sided_lights(&self) -> bool {
        self.lights.iter().any(|l| l.light.two_sided)
    }
}

/// The lights' and light images' part of [`Scene::validate`] (also `LtcLighting`'s check):
/// finite, non-negative radiance, untextured shape lights, texture references in range,
/// non-degenerate texture frames.
pub(crate) fn validate_lights(name: &str, lights: &[AreaLight], images: usize) -> Result<(), SceneError> {
    let bad = |reason: String| Err(SceneError::Invalid { path: PathBuf::from(format!("<scene {name}>")), reason });
    for (i, l) in lights.iter().enumerate() {
        if !l.light.radiance.is_finite() || l.light.radiance.min_element() < 0.0 {
            return bad(format!("light {i} ({}): radiance {} must be finite and ≥ 0", l.name, l.light.radiance));
        }
        if l.shape.is_some() && l.texture.is_some() {
            return bad(format!("light {i} ({}): disk, sphere, line and tube lights are not textured", l.name));
        }
        if let Some(t) = &l.texture {
            if t.image >= images {
                return bad(format!("light {i} ({}): light image {} out of range", l.name, t.image));
            }
            let f = t.frame;
            let det = f.u_axis.cross(f.v_axis).length_squared();
            if !(f.origin.is_finite() && f.u_axis.is_finite() && f.v_axis.is_finite() && det > 0.0) {
                return bad(format!("light {i} ({}): degenerate texture frame {f:?}", l.name));
            }
        }
    }
    Ok(())
}

/// The light images' texels are finite and ≥ 0 (O(texels): checked when a pyramid is built from
/// them, not on every light move).
pub(crate) fn validate_images(name: &str, images: &[LightImage]) -> Result<(), SceneError> {
    let bad = |reason: String| Err(SceneError::Invalid { path: PathBuf::from(format!("<scene {name}>")), reason });
    for (i, im) in images.iter().enumerate() {
        if let Err(e) = crate::light_image::check_image(im) {
            return bad(format!("light image {i} ({}): {e}", im.name));
        }
    }
    Ok(())
}

/// Vertices of a shape light's outline: what bounds it (its bounding sphere contains the shape)
/// and what draws it where a polygon is drawn. A disk: 12 points on its ellipse, counter-clockwise
/// seen from its front. A sphere: 12 points of a great circle. A line or tube: the capsule's
/// outline in a plane through its axis (6 points on each end's half circle). The GPU's light pass
/// draws spheres, lines and tubes facing the camera instead (`lights.wgsl`).
#[must_use]
pub fn shape_outline(shape: &Shape) -> Vec<Vec3> {
    const N: usize = 12;
    let circle = |c: Vec3, u: Vec3, v: Vec3| -> Vec<Vec3> {
        (0..N)
            .map(|k| {
                let t = std::f32::consts::TAU * k as f32 / N as f32;
                c + u * t.cos() + v * t.sin()
            })
            .collect()
    };
    match shape {
        Shape::Disk(d) => circle(d.center(), d.axis_u(), d.axis_v()),
        Shape::Sphere(s) => circle(s.center(), Vec3::X * s.radius(), Vec3::Z * s.radius()),
        Shape::Line(l) => capsule_outline(l.ends(), l.radius()),
        Shape::Tube(t) => capsule_outline(t.ends(), t.radius()),
    }
}

/// The outline a sphere, line or tube light is drawn with, seen from `eye` (`None` for a disk,
/// drawn as its [`shape_outline`]): a sphere's silhouette circle, placed through its centre
/// (radius `R·d/√(d² − R²)` at distance `d`: the tangent cone's section there); a capsule's
/// outline (two half circles of 6 points) in the plane through its axis that faces the eye.
/// Twin: `facing_outline` in `lights.wgsl`.
#[must_use]
pub fn facing_outline(shape: &Shape, eye: Vec3) -> Option<Vec<Vec3>> {
    const N: usize = 12;
    match shape {
        Shape::Disk(_) => None,
        Shape::Sphere(s) => {
            let d = s.center() - eye;
            let dist = d.length();
            let (e1, e2) = ltc_core::numerics::orthonormal_basis(d / dist);
            let r = s.radius();
            let big = r * dist / (dist * dist - r * r).max(1e-12).sqrt();
            Some(
                (0..N)
                    .map(|k| {
                        let t = std::f32::consts::TAU * k as f32 / N as f32;
                        s.center() + (e1 * t.cos() + e2 * t.sin()) * big
                    })
                    .collect(),
            )
        }
        Shape::Line(l) => Some(facing_capsule(l.ends(), l.radius(), eye)),
        Shape::Tube(t) => Some(facing_capsule(t.ends(), t.radius(), eye)),
    }
}

/// [`capsule_outline`] in the plane through the axis facing `eye`.
fn facing_capsule((a, b): (Vec3, Vec3), r: f32, eye: Vec3) -> Vec<Vec3> {
    let axis = (b - a).normalize();
    let mut side = axis.cross(0.5 * (a + b) - eye);
    if side.length() < 1e-6 {
        side = ltc_core::numerics::orthonormal_basis(axis).0; // seen end-on
    }
    capsule_points(a, b, side.normalize() * r, axis * r)
}

/// A capsule's outline in a plane through its axis: half circles of 6 points around each end.
fn capsule_outline((a, b): (Vec3, Vec3), r: f32) -> Vec<Vec3> {
    let axis = (b - a).normalize();
    capsule_points(a, b, ltc_core::numerics::orthonormal_basis(axis).0 * r, axis * r)
}

/// Half circles of 6 points around `b` (from `+side` over `+along`) and `a` (from `−side` over
/// `−along`): a convex, counter-clockwise capsule outline.
fn capsule_points(a: Vec3, b: Vec3, side: Vec3, along: Vec3) -> Vec<Vec3> {
    let half = |c: Vec3, start: Vec3, dir: Vec3| -> Vec<Vec3> {
        (0..6)
            .map(|k| {
                let t = std::f32::consts::PI * k as f32 / 5.0;
                c + start * t.cos() + dir * t.sin()
            })
            .collect()
    };
    let mut v = half(b, side, along);
    v.extend(half(a, -side, -along));
    v
}

/// Vertices of the regular `segments`-gon (3..=16) with the area of the disk of `radius`,
/// counter-clockwise seen from `normal` (so it emits towards `normal`).
///
/// # Panics
/// If `normal` is zero.
#[must_use]
pub fn disk_polygon(center: Vec3, normal: Vec3, radius: f32, segments: usize) -> Vec<Vec3> {
    let n = segments.clamp(3, ltc_core::MAX_VERTICES);
    let nrm = normal.normalize();
    let (ax, ay) = nrm.any_orthonormal_pair();
    // (ax, ay, nrm) must be right-handed for counter-clockwise about nrm.
    let ay = if ax.cross(ay).dot(nrm) < 0.0 { -ay } else { ay };
    let k = n as f32;
    let r = radius * (std::f32::consts::TAU / (k * (std::f32::consts::TAU / k).sin())).sqrt();
    (0..n)
        .map(|i| {
            let phi = std::f32::consts::TAU * i as f32 / k;
            center + r * (phi.cos() * ax + phi.sin() * ay)
        })
        .collect()
}
