//! A scene uploaded for one [`crate::Renderer`] ([`crate::Renderer::prepare`]) and what
//! prepare and [`crate::Renderer::update`] compute from a [`Scene`]: the meshes and materials on
//! the GPU, the per-draw light lists (CPU culling) and the pipeline-key bits the scene implies.
//! The lights, tables and light textures are the scene's [`LtcLighting`] layer's.

use crate::LtcLighting;
use crate::culling::{DrawBounds, light_may_reach};
use crate::gpu::{DRAW_STRIDE, GpuDraw, GpuMaterial, GpuVertex, MATERIAL_DOUBLE_SIDED, MATERIAL_NORMAL_MAP, v4};
use crate::scene::{Camera, Scene};
use crate::shaders::PipelineKey;
use std::collections::HashMap;
use wgpu::util::DeviceExt;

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
    /// The lights, their textures and the tables: group 0 of every pass.
    pub(crate) lighting: LtcLighting,
    pub(crate) light_indices: wgpu::Buffer,
    pub(crate) point_lights: wgpu::Buffer,
    /// The scene's BVH for shadow rays (`gpu::pack_bvh`), or a header-only placeholder (no
    /// nodes: nothing occludes) until [`crate::Renderer::prepare_shadows`].
    pub(crate) shadow_bvh: wgpu::Buffer,
    /// Whether `shadow_bvh` holds the scene's BVH.
    pub(crate) shadows_prepared: bool,
    /// The shadowed (convex polygon) lights: denoised shadows' slots.
    pub(crate) shadow_slots: u32,
    pub(crate) light_count: usize,
    pub(crate) visible_light_count: usize,
    pub(crate) point_light_count: usize,
    pub(crate) features: PipelineKey,
    pub(crate) camera: Camera,
    pub(crate) mean_lights_per_draw: f32,
    /// Changes whenever what the shadow rays see may have changed (made, updated, BVH
    /// uploaded; unique per process): temporal accumulation starts again.
    pub(crate) generation: u64,
}

/// A new [`GpuScene::generation`].
pub(crate) fn next_generation() -> u64 {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
    NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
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
    /// Whether [`crate::Renderer::prepare_shadows`] uploaded the scene's BVH.
    #[must_use]
    pub fn has_shadows(&self) -> bool {
        self.shadows_prepared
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
        self.lighting.textured_lights()
    }
    /// The scene's lighting layer (its lights, light textures and tables).
    #[must_use]
    pub fn lighting(&self) -> &LtcLighting {
        &self.lighting
    }
}

/// 1×1 textures standing in for a material's missing ones.
pub(crate) struct DefaultTextures {
    pub(crate) white_srgb: wgpu::TextureView,
    pub(crate) white_linear: wgpu::TextureView,
    pub(crate) flat_normal: wgpu::TextureView,
}

impl DefaultTextures {
    pub(crate) fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Self {
        let one = |rgba: [u8; 4], srgb: bool| {
            let t = upload_rgba8(device, queue, 1, 1, &rgba, srgb, "ltc default texture");
            t.create_view(&wgpu::TextureViewDescriptor::default())
        };
        Self {
            white_srgb: one([255; 4], true),
            white_linear: one([255; 4], false),
            flat_normal: one([128, 128, 255, 255], false),
        }
    }
}

/// The scene's meshes as vertex and index buffers (tangents computed where missing).
pub(crate) fn upload_meshes(device: &wgpu::Device, scene: &Scene) -> Vec<GpuMesh> {
    scene
        .meshes
        .iter()
        .map(|m| {
            let mut m = m.clone();
            if m.tangents.is_none() {
                m.compute_tangents();
            }
            let tangents = m.tangents.as_deref().unwrap_or_default();
            let verts: Vec<GpuVertex> = (0..m.positions.len())
                .map(|i| GpuVertex {
                    position: m.positions[i].to_array(),
                    normal: m.normals[i].to_array(),
                    uv: m.uvs[i].to_array(),
                    tangent: tangents[i].to_array(),
                })
                .collect();
            let indices = if m.indices.is_empty() { vec![0, 0, 0] } else { m.indices.clone() };
            GpuMesh {
                vertices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("ltc vertices"),
                    contents: if verts.is_empty() {
                        bytemuck::bytes_of(&[0u8; 48])
                    } else {
                        bytemuck::cast_slice(&verts)
                    },
                    usage: wgpu::BufferUsages::VERTEX,
                }),
                indices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("ltc indices"),
                    contents: bytemuck::cast_slice(&indices),
                    usage: wgpu::BufferUsages::INDEX,
                }),
                index_count: m.indices.len() as u32,
            }
        })
        .collect()
}

/// The scene's materials as bind groups of `layout` (uniform, four textures, `sampler`); each
/// texture uploaded once per encoding its materials read it with.
pub(crate) fn upload_materials(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    scene: &Scene,
    layout: &wgpu::BindGroupLayout,
    defaults: &DefaultTextures,
    sampler: &wgpu::Sampler,
) -> Vec<wgpu::BindGroup> {
    // Each texture is uploaded in the encoding(s) its materials read it with (sRGB for base
    // colour and emissive, linear otherwise) — no reinterpreting views, which GL lacks.
    let mut textures: HashMap<(usize, bool), wgpu::TextureView> = HashMap::new();
    for m in &scene.materials {
        for (t, srgb) in [
            (m.base_color_texture, true),
            (m.metallic_roughness_texture, false),
            (m.normal_texture, false),
            (m.emissive_texture, true),
        ] {
            if let Some(i) = t {
                textures.entry((i, srgb)).or_insert_with(|| {
                    let t = &scene.textures[i];
                    upload_rgba8(device, queue, t.width, t.height, &t.rgba8, srgb, &t.name)
                        .create_view(&wgpu::TextureViewDescriptor::default())
                });
            }
        }
    }
    scene
        .materials
        .iter()
        .map(|m| {
            let mut flags = 0;
            if m.normal_texture.is_some() {
                flags |= MATERIAL_NORMAL_MAP;
            }
            if m.double_sided {
                flags |= MATERIAL_DOUBLE_SIDED;
            }
            let u = GpuMaterial {
                base_color: m.base_color.to_array(),
                emissive: v4(m.emissive, 0.0),
                metallic: m.metallic,
                roughness: m.roughness,
                normal_scale: m.normal_scale,
                dielectric_f0: m.dielectric_f0,
                flags,
                _pad: [0; 3],
            };
            let ubuf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("ltc material"),
                contents: bytemuck::bytes_of(&u),
                usage: wgpu::BufferUsages::UNIFORM,
            });
            let tex = |i: Option<usize>, srgb: bool, default: &wgpu::TextureView| {
                i.map_or_else(|| default.clone(), |i| textures[&(i, srgb)].clone())
            };
            let base = tex(m.base_color_texture, true, &defaults.white_srgb);
            let mr = tex(m.metallic_roughness_texture, false, &defaults.white_linear);
            let normal = tex(m.normal_texture, false, &defaults.flat_normal);
            let emissive = tex(m.emissive_texture, true, &defaults.white_srgb);
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("ltc material"),
                layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: ubuf.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&base) },
                    wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(&mr) },
                    wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::TextureView(&normal) },
                    wgpu::BindGroupEntry { binding: 4, resource: wgpu::BindingResource::TextureView(&emissive) },
                    wgpu::BindGroupEntry { binding: 5, resource: wgpu::BindingResource::Sampler(sampler) },
                ],
            })
        })
        .collect()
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
    // Light classes: convex triangles and quads take the register-resident path (textured ones
    // its textured variant, with TEXTURED), disks, spheres, lines and tubes the shape path, every
    // other light the general one; each path is compiled in only if some light needs it.
    let polygon = |l: &&crate::scene::AreaLight| l.shape.is_none();
    let quad_path = |l: &&crate::scene::AreaLight| crate::gpu::is_convex_quad(&l.light.polygon);
    if scene.lights.iter().filter(polygon).any(|l| quad_path(&l)) {
        features |= PipelineKey::CONVEX_QUADS;
    }
    if scene.lights.iter().filter(polygon).any(|l| !quad_path(&l)) {
        features |= PipelineKey::GENERAL_LIGHTS;
    }
    if scene.lights.iter().filter(polygon).any(|l| l.texture.is_some() && !quad_path(&l)) {
        features |= PipelineKey::TEXTURED_GENERAL;
    }
    for l in &scene.lights {
        features |= match l.shape {
            None => PipelineKey::empty(),
            Some(s @ ltc_core::Shape::Disk(_)) if crate::gpu::needs_ellipses(&s) => {
                PipelineKey::DISKS | PipelineKey::ELLIPSES
            }
            Some(ltc_core::Shape::Disk(_)) => PipelineKey::DISKS,
            Some(ltc_core::Shape::Sphere(_)) => PipelineKey::SPHERES,
            Some(ltc_core::Shape::Line(_)) => PipelineKey::LINES,
            Some(ltc_core::Shape::Tube(_)) => PipelineKey::TUBES,
        };
    }
    // The shape path keeps its outlines in registers: only the general path's lights size the
    // polygon buffers.
    let max_vertices =
        scene.lights.iter().filter(polygon).filter(|l| !quad_path(l)).map(|l| l.light.polygon.len()).max().unwrap_or(0);
    features |= PipelineKey::from_max_vertices(max_vertices);
    features
}

/// Uploads an RGBA8 image as `Rgba8Unorm` (viewable as `Rgba8UnormSrgb`) with a full mip chain
/// made on the CPU by 2×2 box filtering of the stored (encoded) values.
fn upload_rgba8(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    w: u32,
    h: u32,
    rgba: &[u8],
    srgb: bool,
    label: &str,
) -> wgpu::Texture {
    let levels = 32 - w.max(h).leading_zeros();
    let tex = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        mip_level_count: levels,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: if srgb { wgpu::TextureFormat::Rgba8UnormSrgb } else { wgpu::TextureFormat::Rgba8Unorm },
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    let mut level = rgba.to_vec();
    let (mut lw, mut lh) = (w, h);
    for mip in 0..levels {
        queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &tex,
                mip_level: mip,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            &level,
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(lw * 4), rows_per_image: Some(lh) },
            wgpu::Extent3d { width: lw, height: lh, depth_or_array_layers: 1 },
        );
        let (nw, nh) = ((lw / 2).max(1), (lh / 2).max(1));
        let mut next = vec![0u8; (nw * nh * 4) as usize];
        for y in 0..nh {
            for x in 0..nw {
                for c in 0..4 {
                    let mut s = 0u32;
                    for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                        let sx = (2 * x + dx).min(lw - 1);
                        let sy = (2 * y + dy).min(lh - 1);
                        s += u32::from(level[((sy * lw + sx) * 4 + c) as usize]);
                    }
                    next[((y * nw + x) * 4 + c) as usize] = ((s + 2) / 4) as u8;
                }
            }
        }
        level = next;
        lw = nw;
        lh = nh;
    }
    tex
}
