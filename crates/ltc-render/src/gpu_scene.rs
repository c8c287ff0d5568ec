//! A scene uploaded for one [`crate::Renderer`] ([`crate::Renderer::prepare`]) and what
//! prepare and [`crate::Renderer::update`] compute from a [`Scene`]: the packed lights, the
//! per-draw light lists (CPU culling) and the pipeline-key bits the scene implies.

use crate::culling::{DrawBounds, light_may_reach};
use crate::gpu::{DRAW_STRIDE, GpuDraw, GpuLight, LIGHT_HIDDEN};
use crate::light_texture::PrefilterJob;
use crate::scene::{Camera, Scene};
use crate::shaders::PipelineKey;

pub(crate) struct GpuMesh {
    pub(crate) vertices: wgpu::Buffer,
    pub(crate) indices: wgpu::Buffer,
    pub(crate) index_count: u32,
}

pub(crate) struct DrawItem {
    pub(crate) mesh: usize,
    pub(crate) material: usize,
    pub(crate) offset: u32,
    pub(crate) double_sided: bool,
}

/// A scene uploaded for one [`crate::Renderer`] ([`crate::Renderer::prepare`]).
pub struct GpuScene {
    pub(crate) meshes: Vec<GpuMesh>,
    pub(crate) materials: Vec<wgpu::BindGroup>,
    pub(crate) draws: Vec<DrawItem>,
    pub(crate) draw_buffer: wgpu::Buffer,
    pub(crate) draw_bind_group: wgpu::BindGroup,
    pub(crate) lights: wgpu::Buffer,
    pub(crate) light_indices: wgpu::Buffer,
    pub(crate) point_lights: wgpu::Buffer,
    pub(crate) light_count: usize,
    pub(crate) visible_light_count: usize,
    pub(crate) point_light_count: usize,
    pub(crate) features: PipelineKey,
    pub(crate) camera: Camera,
    pub(crate) mean_lights_per_draw: f32,
    pub(crate) light_textures: wgpu::Buffer,
    pub(crate) light_texels: wgpu::Buffer,
    pub(crate) textured: Vec<TexturedLight>,
}

/// The GPU side of one textured light: its source texels, mask and prefilter job.
pub(crate) struct TexturedLight {
    pub(crate) light: usize,
    pub(crate) texels: usize,
    /// The light's polygon in its texture's uv space when its mask was made.
    pub(crate) uv: Vec<glam::Vec2>,
    pub(crate) source: wgpu::Buffer,
    pub(crate) _mask: wgpu::Buffer,
    pub(crate) job: PrefilterJob,
}

impl GpuScene {
    /// The camera used when the settings give none.
    #[must_use]
    pub fn camera(&self) -> Camera {
        self.camera
    }
    /// The key bits the scene itself implies (lights, sidedness).
    #[must_use]
    pub fn features(&self) -> PipelineKey {
        self.features
    }
    /// Polygon lights.
    #[must_use]
    pub fn light_count(&self) -> usize {
        self.light_count
    }
    /// Indices (into [`Scene::lights`]) of the textured lights, whose textures
    /// [`crate::Renderer::update_light_texture`] can replace.
    #[must_use]
    pub fn textured_lights(&self) -> Vec<usize> {
        self.textured.iter().map(|t| t.light).collect()
    }
}

/// The scene's lights as the shaders store them (without the textured flags: [`crate::Renderer::prepare`]
/// and [`crate::Renderer::update`] add those).
pub(crate) fn pack_lights(scene: &Scene) -> Vec<GpuLight> {
    scene
        .lights
        .iter()
        .map(|l| {
            let mut g = GpuLight::new(&l.light, l.range);
            if !l.visible {
                g.flags |= LIGHT_HIDDEN;
            }
            g
        })
        .collect()
}

/// A textured light's polygon in its texture's uv space (what its prefilter mask depends on).
pub(crate) fn texture_uv(light: &crate::scene::AreaLight) -> Vec<glam::Vec2> {
    light
        .texture
        .as_ref()
        .map_or_else(Vec::new, |t| light.light.polygon.vertices().iter().map(|v| t.frame.uv(*v)).collect())
}

/// The per-draw light lists (CPU culling): the indices, the draws, their uniforms (one
/// [`DRAW_STRIDE`] slot each) and the mean list length.
pub(crate) fn light_lists(scene: &Scene) -> (Vec<u32>, Vec<DrawItem>, Vec<u8>, f32) {
    let mut indices: Vec<u32> = Vec::new();
    let mut draws = Vec::with_capacity(scene.instances.len());
    let mut draw_data = Vec::with_capacity(scene.instances.len() * DRAW_STRIDE as usize);
    for (k, inst) in scene.instances.iter().enumerate() {
        let mesh = &scene.meshes[inst.mesh];
        let mat = &scene.materials[inst.material];
        let bounds = DrawBounds::new(&mesh.positions, &mesh.normals, inst.transform, !mat.double_sided);
        let offset = indices.len() as u32;
        for (i, l) in scene.lights.iter().enumerate() {
            if light_may_reach(&l.light, l.range, &bounds) {
                indices.push(i as u32);
            }
        }
        let count = indices.len() as u32 - offset;
        let d = GpuDraw::new(inst.transform, offset, count);
        let mut bytes = bytemuck::bytes_of(&d).to_vec();
        bytes.resize(DRAW_STRIDE as usize, 0);
        draw_data.extend_from_slice(&bytes);
        draws.push(DrawItem {
            mesh: inst.mesh,
            material: inst.material,
            offset: (k as u64 * DRAW_STRIDE) as u32,
            double_sided: mat.double_sided,
        });
    }
    let mean_lights_per_draw = if draws.is_empty() { 0.0 } else { indices.len() as f32 / draws.len() as f32 };
    if draw_data.is_empty() {
        draw_data.resize(DRAW_STRIDE as usize, 0);
    }
    (indices, draws, draw_data, mean_lights_per_draw)
}

/// The key bits a scene implies: which lights, which light classes, sidedness, vertex class.
pub(crate) fn scene_features(scene: &Scene) -> PipelineKey {
    let mut features = PipelineKey::empty();
    if scene.has_textured_lights() {
        features |= PipelineKey::TEXTURED;
    }
    if !scene.lights.is_empty() {
        features |= PipelineKey::AREA_LIGHTS;
    }
    if !scene.point_lights.is_empty() {
        features |= PipelineKey::POINT_LIGHTS;
    }
    if scene.has_two_sided_lights() {
        features |= PipelineKey::TWO_SIDED;
    }
    // Light classes: untextured convex triangles and quads take the register-resident path,
    // every other light the general one; each path is compiled in only if some light needs it.
    let quad_path = |l: &crate::scene::AreaLight| l.texture.is_none() && crate::gpu::is_convex_quad(&l.light.polygon);
    if scene.lights.iter().any(quad_path) {
        features |= PipelineKey::CONVEX_QUADS;
    }
    if scene.lights.iter().any(|l| !quad_path(l)) {
        features |= PipelineKey::GENERAL_LIGHTS;
    }
    let max_vertices = scene.lights.iter().filter(|l| !quad_path(l)).map(|l| l.light.polygon.len()).max().unwrap_or(0);
    features |= PipelineKey::from_max_vertices(max_vertices);
    features
}
