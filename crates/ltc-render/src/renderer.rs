//! The renderer: "render this scene into this texture view".

use crate::RenderError;
use crate::bindings::{storage_entry, texture_entry, uniform_entry};
use crate::culling::{MAX_TILE_LIGHTS, TILE_SIZE, TILED_LIGHT_THRESHOLD};
use crate::gpu::{
    GpuDraw, GpuFrame, GpuLight, GpuMaterial, GpuPointLight, GpuPost, GpuVertex, LIGHT_TEXTURED, MATERIAL_DOUBLE_SIDED,
    MATERIAL_NORMAL_MAP, v4,
};
pub use crate::gpu_scene::GpuScene;
use crate::gpu_scene::{GpuMesh, TexturedLight, light_lists, pack_lights, scene_features, texture_uv};
use crate::light_texture::{GpuLightTexture, Prefilter, PrefilterPlan, source_bytes};
use crate::scene::Scene;
pub use crate::settings::{DebugView, DiffuseModel, HdrFormat, LightLists, RenderSettings};
use crate::shaders::{PipelineKey, TONEMAP_WGSL, capacity_for, cull_source, lights_source, scene_source};
use crate::tables::TableTextures;
use crate::timing::{GpuTimer, PassTimings};
use crate::tonemap::{Tonemap, exposure_scale};
use glam::Vec3;
use ltc_core::LtcTable;
use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};
use std::time::Instant;
use wgpu::util::DeviceExt;

/// What a frame did.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct FrameStats {
    /// The pipeline key used.
    pub key: PipelineKey,
    /// Draw calls of the shading pass.
    pub draws: usize,
    /// Polygon lights in the scene.
    pub lights: usize,
    /// Mean per-draw light-list length after CPU culling.
    pub mean_lights_per_draw: f32,
    /// GPU pass times (when requested and supported).
    pub gpu: Option<PassTimings>,
    /// CPU time to record and submit.
    pub cpu_ms: f64,
}

struct Targets {
    size: (u32, u32),
    hdr_format: HdrFormat,
    hdr: wgpu::Texture,
    hdr_view: wgpu::TextureView,
    depth_view: wgpu::TextureView,
    tiles: wgpu::Buffer,
    tile_capacity: u32,
    tiles_x: u32,
    tiles_y: u32,
}

type SceneId = (PipelineKey, u32, bool, HdrFormat);

/// The renderer. Holds the device, the uploaded tables and caches of specialized pipelines
/// (one per [`PipelineKey`], debug view, cull mode and HDR format) and targets.
pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    tables: TableTextures,
    frame_layout: wgpu::BindGroupLayout,
    cull_frame_layout: wgpu::BindGroupLayout,
    cull_io_layout: wgpu::BindGroupLayout,
    material_layout: wgpu::BindGroupLayout,
    draw_layout: wgpu::BindGroupLayout,
    tonemap_layout: wgpu::BindGroupLayout,
    scene_pipeline_layout: wgpu::PipelineLayout,
    tonemap_pipeline_layout: wgpu::PipelineLayout,
    scene_modules: Mutex<HashMap<usize, wgpu::ShaderModule>>,
    lights_module: wgpu::ShaderModule,
    tonemap_module: wgpu::ShaderModule,
    /// `None` on devices without compute shaders (GL ES 3.0 / WebGL2 class): no tile pass, the
    /// per-draw light lists serve every scene.
    cull_pipeline: Option<wgpu::ComputePipeline>,
    /// Can the device render to `Rgba32Float` ([`HdrFormat::F32`])?
    f32_targets: bool,
    scene_pipelines: Mutex<HashMap<SceneId, wgpu::RenderPipeline>>,
    depth_pipelines: Mutex<HashMap<bool, wgpu::RenderPipeline>>,
    light_pipelines: Mutex<HashMap<HdrFormat, wgpu::RenderPipeline>>,
    tonemap_pipelines: Mutex<HashMap<(wgpu::TextureFormat, Tonemap), wgpu::RenderPipeline>>,
    material_sampler: wgpu::Sampler,
    defaults: DefaultTextures,
    frame_buffer: wgpu::Buffer,
    post_buffer: wgpu::Buffer,
    targets: Mutex<Option<Targets>>,
    timer: Option<GpuTimer>,
    prefilter: OnceLock<Prefilter>,
    prefilter_timer: OnceLock<Option<GpuTimer>>,
}

struct DefaultTextures {
    white_srgb: wgpu::TextureView,
    white_linear: wgpu::TextureView,
    flat_normal: wgpu::TextureView,
}

/// Storage buffers the shading pass binds in its fragment stage (frame group bindings 1–6).
const FRAME_STORAGE_BUFFERS: u32 = 6;

/// Can the device run the compute passes (tile culling: 16×16 workgroups)?
pub(crate) fn has_compute(limits: &wgpu::Limits) -> bool {
    limits.max_compute_invocations_per_workgroup >= 256
        && limits.max_compute_workgroup_size_x >= TILE_SIZE
        && limits.max_compute_workgroup_size_y >= TILE_SIZE
        && limits.max_compute_workgroups_per_dimension > 0
}

/// Does an 8-bit target need the shader to encode sRGB (a non-sRGB unorm format)?
fn needs_srgb_encode(format: wgpu::TextureFormat) -> bool {
    use wgpu::TextureFormat as F;
    matches!(format, F::Rgba8Unorm | F::Bgra8Unorm | F::Rgb10a2Unorm)
}

impl Renderer {
    /// A renderer with ltc-core's default tables ([`ltc_core::defaults`]).
    ///
    /// # Errors
    /// As [`Renderer::with_tables`].
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Self, RenderError> {
        Self::with_tables(device, queue, ltc_core::defaults::ggx(), Some(ltc_core::defaults::disney_diffuse()))
    }

    /// A renderer with given tables (`diffuse` enables [`DiffuseModel::Disney`]).
    ///
    /// Works on every wgpu backend whose device has storage buffers in vertex and fragment
    /// shaders (Vulkan, Metal, DX12, desktop GL 4.3+ / GLES 3.1); without compute shaders the
    /// GPU tile culling pass is left out and per-draw light lists serve every scene.
    ///
    /// # Errors
    /// [`RenderError::Unsupported`] on a device without enough storage buffers per shader stage
    /// (WebGL2 / GLES 3.0 class: render with [`crate::cpu`] there);
    /// [`RenderError::Wgpu`] if wgpu rejects a shader or pipeline (never a panic).
    pub fn with_tables(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        ggx: &LtcTable,
        diffuse: Option<&LtcTable>,
    ) -> Result<Self, RenderError> {
        let limits = device.limits();
        if limits.max_storage_buffers_per_shader_stage < FRAME_STORAGE_BUFFERS {
            return Err(RenderError::Unsupported {
                what: format!(
                    "{FRAME_STORAGE_BUFFERS} storage buffers per shader stage (it has {}; WebGL2 / GLES 3.0 class)",
                    limits.max_storage_buffers_per_shader_stage
                ),
                backend: format!("{:?}", device.adapter_info().backend),
            });
        }
        let compute = has_compute(&limits);
        // Whether Rgba32Float can be a render target is a per-format capability the device does
        // not list: probe it (a failed probe is a captured error, not a panic).
        let f32_targets = crate::error::captured(device, "probing Rgba32Float targets", || {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some("ltc Rgba32Float probe"),
                size: wgpu::Extent3d { width: 1, height: 1, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: HdrFormat::F32.texture_format(),
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            })
        })
        .is_ok();
        let mut renderer = crate::error::captured(device, "creating the renderer", || {
            Self::create(device, queue, ggx, diffuse, compute)
        })?;
        renderer.f32_targets = f32_targets;
        Ok(renderer)
    }

    /// Can this device render with `format`? [`HdrFormat::F16`] always; [`HdrFormat::F32`] where
    /// `Rgba32Float` is renderable (not on wgpu's GL backend without `EXT_color_buffer_float`,
    /// e.g. llvmpipe's GL 4.5).
    #[must_use]
    pub fn supports_hdr_format(&self, format: HdrFormat) -> bool {
        format == HdrFormat::F16 || self.f32_targets
    }

    fn create(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        ggx: &LtcTable,
        diffuse: Option<&LtcTable>,
        compute: bool,
    ) -> Self {
        let tables = TableTextures::new(device, queue, ggx, diffuse);
        let fs = wgpu::ShaderStages::FRAGMENT;
        let vf = wgpu::ShaderStages::VERTEX_FRAGMENT;
        let cs = wgpu::ShaderStages::COMPUTE;
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("ltc frame"),
            entries: &[
                uniform_entry(0, vf | cs, false),
                storage_entry(1, vf, true),
                storage_entry(2, fs, true),
                storage_entry(3, fs, true),
                storage_entry(4, fs, true),
            ]
            .into_iter()
            // Textured lights (ltc-wgsl's light_texture.wgsl): descriptors and pyramid texels.
            .chain(crate::bindings::layout_entries(
                &ltc_wgsl::LIGHT_TEXTURE_BINDINGS,
                crate::shaders::LIGHT_TEXTURES,
                fs,
            ))
            .collect::<Vec<_>>(),
        });
        let cull_frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("ltc cull frame"),
            entries: &[uniform_entry(0, cs, false), storage_entry(1, cs, true)],
        });
        let cull_io_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("ltc cull io"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: cs,
                    // Depth read as an unfilterable float texture (`texture_2d<f32>`): GLSL has no
                    // texelFetch of depth textures, WebGPU allows this view of depth formats.
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: false },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                storage_entry(1, cs, false),
            ],
        });
        let material_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("ltc material"),
            entries: &[
                uniform_entry(0, fs, false),
                texture_entry(1, fs),
                texture_entry(2, fs),
                texture_entry(3, fs),
                texture_entry(4, fs),
                wgpu::BindGroupLayoutEntry {
                    binding: 5,
                    visibility: fs,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let draw_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("ltc draw"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: vf,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<GpuDraw>() as u64),
                },
                count: None,
            }],
        });
        let tonemap_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("ltc tonemap"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: fs,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: false },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                uniform_entry(1, fs, false),
            ],
        });
        let scene_pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("ltc scene"),
            bind_group_layouts: &[
                Some(tables.layout()),
                Some(&frame_layout),
                Some(&material_layout),
                Some(&draw_layout),
            ],
            immediate_size: 0,
        });
        let tonemap_pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("ltc tonemap"),
            bind_group_layouts: &[Some(&tonemap_layout)],
            immediate_size: 0,
        });
        let module = |label: &str, src: String| {
            device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(label),
                source: wgpu::ShaderSource::Wgsl(src.into()),
            })
        };
        let lights_module = module("ltc lights.wgsl", lights_source());
        let tonemap_module = module("ltc tonemap.wgsl", TONEMAP_WGSL.to_owned());
        let cull_pipeline = compute.then(|| {
            let cull_module = module("ltc cull.wgsl", cull_source());
            let cull_pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("ltc cull"),
                bind_group_layouts: &[Some(tables.layout()), Some(&cull_frame_layout), Some(&cull_io_layout)],
                immediate_size: 0,
            });
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("ltc cull tiles"),
                layout: Some(&cull_pipeline_layout),
                module: &cull_module,
                entry_point: Some("cull_tiles"),
                compilation_options: wgpu::PipelineCompilationOptions::default(),
                cache: None,
            })
        });
        let material_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("ltc material"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            address_mode_w: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            ..Default::default()
        });
        let one = |rgba: [u8; 4], srgb: bool| {
            let t = upload_rgba8(device, queue, 1, 1, &rgba, srgb, "ltc default texture");
            t.create_view(&wgpu::TextureViewDescriptor::default())
        };
        let defaults = DefaultTextures {
            white_srgb: one([255; 4], true),
            white_linear: one([255; 4], false),
            flat_normal: one([128, 128, 255, 255], false),
        };
        let frame_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("ltc frame"),
            size: std::mem::size_of::<GpuFrame>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let post_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("ltc post"),
            size: std::mem::size_of::<GpuPost>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let timer = GpuTimer::new(device, queue);
        Self {
            device: device.clone(),
            queue: queue.clone(),
            tables,
            frame_layout,
            cull_frame_layout,
            cull_io_layout,
            material_layout,
            draw_layout,
            tonemap_layout,
            scene_pipeline_layout,
            tonemap_pipeline_layout,
            scene_modules: Mutex::new(HashMap::new()),
            lights_module,
            tonemap_module,
            cull_pipeline,
            f32_targets: false,
            scene_pipelines: Mutex::new(HashMap::new()),
            depth_pipelines: Mutex::new(HashMap::new()),
            light_pipelines: Mutex::new(HashMap::new()),
            tonemap_pipelines: Mutex::new(HashMap::new()),
            material_sampler,
            defaults,
            frame_buffer,
            post_buffer,
            targets: Mutex::new(None),
            timer,
            prefilter: OnceLock::new(),
            prefilter_timer: OnceLock::new(),
        }
    }

    /// The device.
    #[must_use]
    pub fn device(&self) -> &wgpu::Device {
        &self.device
    }
    /// The queue.
    #[must_use]
    pub fn queue(&self) -> &wgpu::Queue {
        &self.queue
    }
    /// The uploaded tables.
    #[must_use]
    pub fn tables(&self) -> &TableTextures {
        &self.tables
    }
    /// Whether GPU timing is available (the adapter has timestamp queries).
    #[must_use]
    pub fn has_gpu_timing(&self) -> bool {
        self.timer.is_some()
    }
    /// Number of specialized scene pipelines built so far.
    #[must_use]
    pub fn cached_pipelines(&self) -> usize {
        self.scene_pipelines.lock().map(|m| m.len()).unwrap_or(0)
    }

    /// The pipeline key for a prepared scene and settings.
    #[must_use]
    pub fn key(&self, scene: &GpuScene, settings: &RenderSettings) -> PipelineKey {
        let mut key =
            scene.features | PipelineKey::from_horizon(settings.horizon) | PipelineKey::from_edge(settings.edge);
        if settings.diffuse == DiffuseModel::Disney && self.tables.has_diffuse() {
            key |= PipelineKey::DISNEY_DIFFUSE;
        }
        let tiled = match settings.light_lists {
            LightLists::Auto => scene.light_count >= TILED_LIGHT_THRESHOLD && self.cull_pipeline.is_some(),
            LightLists::PerDraw => false,
            LightLists::Tiled => scene.light_count > 0,
        };
        if tiled {
            key |= PipelineKey::TILED;
        }
        key
    }

    /// Uploads a scene: geometry, materials, textures (with CPU-made mipmaps), lights, and the
    /// per-draw light lists (CPU culling, see [`crate::culling`]).
    ///
    /// # Errors
    /// [`crate::SceneError::Invalid`] if [`Scene::validate`] fails; [`RenderError::Limit`] when
    /// the lights or a texture exceed the device's limits; [`RenderError::Unsupported`] for
    /// textured lights on a device without compute shaders (their prefilter is a compute pass);
    /// [`RenderError::Wgpu`] for anything else wgpu rejects.
    pub fn prepare(&self, scene: &Scene) -> Result<GpuScene, RenderError> {
        use crate::error::check_limit;
        scene.validate()?;
        let limits = self.device.limits();
        if scene.has_textured_lights() && !has_compute(&limits) {
            return Err(RenderError::Unsupported {
                what: "compute shaders (textured lights are prefiltered by a compute pass)".into(),
                backend: format!("{:?}", self.device.adapter_info().backend),
            });
        }
        let binding = limits.max_storage_buffer_binding_size;
        let light_bytes = (scene.lights.len() * std::mem::size_of::<GpuLight>()) as u64;
        check_limit("area light buffer (bytes)", light_bytes, binding, "max_storage_buffer_binding_size")?;
        let max_dim = u64::from(limits.max_texture_dimension_2d);
        for (i, t) in scene.textures.iter().enumerate() {
            check_limit(&format!("texture {i} width"), u64::from(t.width), max_dim, "max_texture_dimension_2d")?;
            check_limit(&format!("texture {i} height"), u64::from(t.height), max_dim, "max_texture_dimension_2d")?;
        }
        crate::error::captured(&self.device, "uploading the scene", || self.upload(scene))?
    }

    fn upload(&self, scene: &Scene) -> Result<GpuScene, RenderError> {
        let device = &self.device;
        let meshes = scene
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
            .collect::<Vec<_>>();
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
                        upload_rgba8(device, &self.queue, t.width, t.height, &t.rgba8, srgb, &t.name)
                            .create_view(&wgpu::TextureViewDescriptor::default())
                    });
                }
            }
        }
        let materials = scene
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
                let base = tex(m.base_color_texture, true, &self.defaults.white_srgb);
                let mr = tex(m.metallic_roughness_texture, false, &self.defaults.white_linear);
                let normal = tex(m.normal_texture, false, &self.defaults.flat_normal);
                let emissive = tex(m.emissive_texture, true, &self.defaults.white_srgb);
                device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("ltc material"),
                    layout: &self.material_layout,
                    entries: &[
                        wgpu::BindGroupEntry { binding: 0, resource: ubuf.as_entire_binding() },
                        wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&base) },
                        wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(&mr) },
                        wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::TextureView(&normal) },
                        wgpu::BindGroupEntry { binding: 4, resource: wgpu::BindingResource::TextureView(&emissive) },
                        wgpu::BindGroupEntry {
                            binding: 5,
                            resource: wgpu::BindingResource::Sampler(&self.material_sampler),
                        },
                    ],
                })
            })
            .collect();

        // Lights and per-draw lists.
        let mut gpu_lights = pack_lights(scene);
        // Textured lights: one pyramid per light, all in one buffer (light_texture.wgsl).
        let mut tex_descs: Vec<GpuLightTexture> = Vec::new();
        let mut planned = Vec::new();
        let mut pyramid_texels = 0usize;
        for (i, l) in scene.lights.iter().enumerate() {
            let Some(t) = &l.texture else { continue };
            let im = &scene.light_images[t.image];
            let plan = PrefilterPlan::new(im.width, im.height, pyramid_texels as u32);
            pyramid_texels += plan.pyramid_texels();
            gpu_lights[i].flags |= LIGHT_TEXTURED;
            gpu_lights[i].texture = tex_descs.len() as u32;
            tex_descs.push(plan.descriptor(&t.frame));
            // The light's own polygon in texture space: texels outside it never leak in.
            let mask =
                ltc_core::texture::polygon_mask(&l.light.polygon, &t.frame, im.width as usize, im.height as usize);
            planned.push((i, plan, mask, t.image));
        }
        let (indices, draws, draw_data, mean_lights_per_draw) = light_lists(scene);
        let draw_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("ltc draws"),
            contents: &draw_data,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        });
        let draw_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("ltc draws"),
            layout: &self.draw_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &draw_buffer,
                    offset: 0,
                    size: wgpu::BufferSize::new(std::mem::size_of::<GpuDraw>() as u64),
                }),
            }],
        });
        let storage = |label: &str, bytes: &[u8], min: usize| {
            let mut v = bytes.to_vec();
            if v.len() < min {
                v.resize(min, 0); // bindings may not be empty
            }
            // COPY_DST: Renderer::update rewrites them in place.
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: &v,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            })
        };
        let lights = storage("ltc lights", bytemuck::cast_slice(&gpu_lights), std::mem::size_of::<GpuLight>());
        let light_indices = storage("ltc light lists", bytemuck::cast_slice(&indices), 16);
        let points: Vec<GpuPointLight> = scene
            .point_lights
            .iter()
            .map(|p| GpuPointLight { position: v4(p.position, 1.0), intensity: v4(p.intensity, 0.0) })
            .collect();
        let point_lights =
            storage("ltc point lights", bytemuck::cast_slice(&points), std::mem::size_of::<GpuPointLight>());
        let light_textures =
            storage("ltc light textures", bytemuck::cast_slice(&tex_descs), std::mem::size_of::<GpuLightTexture>());
        let light_texels = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("ltc light texture pyramids"),
            size: (pyramid_texels.max(1) * 16) as u64,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        let mut textured = Vec::with_capacity(planned.len());
        if !planned.is_empty() {
            let prefilter = self.prefilter();
            let work_texels = planned.iter().map(|p| p.1.work_texels).max().unwrap_or(1);
            let work = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("ltc prefilter work"),
                size: (work_texels * 16) as u64,
                usage: wgpu::BufferUsages::STORAGE,
                mapped_at_creation: false,
            });
            for (light, plan, mask, image) in planned {
                let im = &scene.light_images[image];
                let source = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("ltc light texture source"),
                    contents: &source_bytes(&im.texels),
                    usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                });
                let mask = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("ltc light texture mask"),
                    contents: bytemuck::cast_slice(&mask),
                    usage: wgpu::BufferUsages::STORAGE,
                });
                let job = prefilter.job(device, plan, &source, &mask, &work, &light_texels);
                let uv = texture_uv(&scene.lights[light]);
                textured.push(TexturedLight { light, texels: im.texels.len(), uv, source, _mask: mask, job });
            }
            self.run_prefilter(textured.iter().collect(), false)?;
        }
        let features = scene_features(scene);
        Ok(GpuScene {
            meshes,
            materials,
            draws,
            draw_buffer,
            draw_bind_group,
            lights,
            light_indices,
            point_lights,
            light_count: scene.lights.len(),
            visible_light_count: scene.lights.iter().filter(|l| l.visible).count(),
            point_light_count: scene.point_lights.len(),
            features,
            camera: scene.camera_or_default(),
            mean_lights_per_draw,
            light_textures,
            light_texels,
            textured,
        })
    }

    /// Moves what moves without preparing the scene again: the lights (positions, shapes,
    /// radiance, texture frames) and the instances' transforms of `scene`, which must otherwise
    /// be the scene `prepared` was made from — the same meshes, materials, textures and light
    /// images, the same number of lights, instances and point lights, and the same lights
    /// textured. Rewrites the light buffer, the textured lights' descriptors, the per-draw light
    /// lists and the draw uniforms (culling bounds are recomputed: O(vertices)); meshes, material
    /// textures and light-texture pyramids stay. A textured light keeps its pyramid while its
    /// polygon stays put in its texture's uv space (it moves with its frame).
    ///
    /// # Errors
    /// [`RenderError::Settings`] when `scene` differs from the prepared one in more than that
    /// (prepare it again), [`RenderError::Scene`] for an invalid scene, [`RenderError::Wgpu`].
    pub fn update(&self, prepared: &mut GpuScene, scene: &Scene) -> Result<(), RenderError> {
        scene.validate()?;
        let textured: Vec<usize> = (0..scene.lights.len()).filter(|i| scene.lights[*i].texture.is_some()).collect();
        let differs = scene.lights.len() != prepared.light_count
            || scene.instances.len() != prepared.draws.len()
            || scene.point_lights.len() != prepared.point_light_count
            || textured != prepared.textured_lights()
            || prepared.textured.iter().any(|t| {
                let uv = texture_uv(&scene.lights[t.light]);
                uv.len() != t.uv.len() || uv.iter().zip(&t.uv).any(|(a, b)| (*a - *b).abs().max_element() > 1e-5)
            })
            || scene.instances.iter().zip(&prepared.draws).any(|(i, d)| i.mesh != d.mesh || i.material != d.material);
        if differs {
            return Err(RenderError::Settings(
                "Renderer::update moves lights and instances; this scene differs in more than that: prepare it".into(),
            ));
        }
        crate::error::captured(&self.device, "Renderer::update", || {
            let mut gpu_lights = pack_lights(scene);
            let mut descriptors = Vec::with_capacity(prepared.textured.len());
            for (k, t) in prepared.textured.iter().enumerate() {
                let Some(tex) = &scene.lights[t.light].texture else { continue };
                gpu_lights[t.light].flags |= LIGHT_TEXTURED;
                gpu_lights[t.light].texture = k as u32;
                descriptors.push(t.job.plan().descriptor(&tex.frame));
            }
            if !gpu_lights.is_empty() {
                self.queue.write_buffer(&prepared.lights, 0, bytemuck::cast_slice(&gpu_lights));
            }
            if !descriptors.is_empty() {
                self.queue.write_buffer(&prepared.light_textures, 0, bytemuck::cast_slice(&descriptors));
            }
            let (indices, draws, draw_data, mean) = light_lists(scene);
            let bytes: &[u8] = bytemuck::cast_slice(&indices);
            if bytes.len() as u64 > prepared.light_indices.size() {
                prepared.light_indices = self.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("ltc light lists"),
                    size: (bytes.len() as u64).next_power_of_two(),
                    usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
            }
            if !bytes.is_empty() {
                self.queue.write_buffer(&prepared.light_indices, 0, bytes);
            }
            self.queue.write_buffer(&prepared.draw_buffer, 0, &draw_data);
            prepared.draws = draws;
            prepared.mean_lights_per_draw = mean;
            prepared.visible_light_count = scene.lights.iter().filter(|l| l.visible).count();
            prepared.features = scene_features(scene);
        })
    }

    fn prefilter(&self) -> &Prefilter {
        self.prefilter.get_or_init(|| Prefilter::new(&self.device))
    }

    /// Prefilters `jobs` in one compute pass; with `timing`, returns its GPU time (ms) from
    /// timestamp queries when the adapter has them (and waits for it).
    fn run_prefilter(&self, jobs: Vec<&TexturedLight>, timing: bool) -> Result<Option<f64>, RenderError> {
        let timer = crate::error::captured(&self.device, "prefiltering light textures", || {
            self.record_prefilter(jobs, timing)
        })?;
        timer.map(|t| t.read_pass_ms(&self.device, 0)).transpose()
    }

    fn record_prefilter(&self, jobs: Vec<&TexturedLight>, timing: bool) -> Option<&GpuTimer> {
        let prefilter = self.prefilter();
        let timer = if timing {
            self.prefilter_timer.get_or_init(|| GpuTimer::new(&self.device, &self.queue)).as_ref()
        } else {
            None
        };
        let mut enc =
            self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("ltc prefilter") });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("ltc prefilter"),
                timestamp_writes: timer.map(|t| t.compute_writes(0)),
            });
            for j in jobs {
                prefilter.encode(&mut pass, &j.job);
            }
        }
        if let Some(t) = timer {
            t.resolve(&mut enc);
        }
        self.queue.submit([enc.finish()]);
        timer
    }

    /// Re-prefilters every textured light of `scene` from its current source texels (what
    /// [`Renderer::update_light_texture`] does for one). With `gpu_timing`, waits and returns
    /// the compute pass's GPU time in ms (`None` without timestamp queries).
    ///
    /// # Errors
    /// [`RenderError::Poll`] or [`RenderError::Map`] if the timing readback fails.
    pub fn prefilter_light_textures(&self, scene: &GpuScene, gpu_timing: bool) -> Result<Option<f64>, RenderError> {
        if scene.textured.is_empty() {
            return Ok(None);
        }
        self.run_prefilter(scene.textured.iter().collect(), gpu_timing)
    }

    /// Dynamic textures: replaces the texels of textured light `light` (an index into
    /// [`Scene::lights`]; same size as its [`crate::LightImage`], linear RGB, row 0 at v = 0)
    /// and prefilters them on the GPU; the next frame shows them. Cheap enough per frame
    /// (docs/BENCHMARKS.md, "Textured lights").
    ///
    /// # Errors
    /// [`RenderError::Settings`] if the light is not textured or the texel count differs;
    /// [`RenderError::Scene`] for NaN, infinite or negative texels.
    pub fn update_light_texture(&self, scene: &GpuScene, light: usize, texels: &[Vec3]) -> Result<(), RenderError> {
        let t = scene
            .textured
            .iter()
            .find(|t| t.light == light)
            .ok_or_else(|| RenderError::Settings(format!("light {light} is not textured")))?;
        if texels.len() != t.texels {
            return Err(RenderError::Settings(format!(
                "light {light}: {} texels given, its texture has {}",
                texels.len(),
                t.texels
            )));
        }
        if let Some(index) = texels.iter().position(|v| !v.is_finite() || v.min_element() < 0.0) {
            return Err(crate::SceneError::LightTexture {
                path: format!("<light {light} update>").into(),
                source: crate::LightImageError::Texel { index, value: texels[index] }.into(),
            }
            .into());
        }
        self.queue.write_buffer(&t.source, 0, &source_bytes(texels));
        self.run_prefilter(vec![t], false).map(|_| ())
    }

    /// `cache[key]`, made by `make` inside an error scope the first time; a failed `make` is
    /// returned as [`RenderError::Wgpu`] naming `label` and not cached.
    fn cached<K: Eq + std::hash::Hash, V: Clone>(
        &self,
        cache: &Mutex<HashMap<K, V>>,
        key: K,
        label: impl FnOnce() -> String,
        make: impl FnOnce() -> Result<V, RenderError>,
    ) -> Result<V, RenderError> {
        let mut cache = cache.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some(v) = cache.get(&key) {
            return Ok(v.clone());
        }
        let v = crate::error::captured(&self.device, &label(), make)??;
        cache.insert(key, v.clone());
        Ok(v)
    }

    fn scene_module(&self, max_vertices: usize) -> Result<wgpu::ShaderModule, RenderError> {
        let class = capacity_for(max_vertices).0;
        let label = format!("ltc scene.wgsl (≤ {class} vertices)");
        self.cached(
            &self.scene_modules,
            class,
            || label.clone(),
            || {
                Ok(self.device.create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some(&label),
                    source: wgpu::ShaderSource::Wgsl(scene_source(class).into()),
                }))
            },
        )
    }

    fn scene_pipeline(
        &self,
        key: PipelineKey,
        debug: u32,
        double_sided: bool,
        hdr: HdrFormat,
    ) -> Result<wgpu::RenderPipeline, RenderError> {
        let label = format!("ltc scene {key:?}");
        self.cached(
            &self.scene_pipelines,
            (key, debug, double_sided, hdr),
            || format!("pipeline '{label}'"),
            || {
                let constants = key.constants(debug);
                let module = self.scene_module(key.max_vertices())?;
                Ok(self.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                    label: Some(&label),
                    layout: Some(&self.scene_pipeline_layout),
                    vertex: wgpu::VertexState {
                        module: &module,
                        entry_point: Some("vs_main"),
                        compilation_options: wgpu::PipelineCompilationOptions {
                            constants: &constants,
                            ..Default::default()
                        },
                        buffers: &[Some(vertex_layout())],
                    },
                    primitive: primitive(double_sided),
                    depth_stencil: Some(depth_state(true)),
                    multisample: wgpu::MultisampleState::default(),
                    fragment: Some(wgpu::FragmentState {
                        module: &module,
                        entry_point: Some("fs_main"),
                        compilation_options: wgpu::PipelineCompilationOptions {
                            constants: &constants,
                            ..Default::default()
                        },
                        targets: &[Some(hdr.texture_format().into())],
                    }),
                    multiview_mask: None,
                    cache: None,
                }))
            },
        )
    }

    fn depth_pipeline(&self, double_sided: bool) -> Result<wgpu::RenderPipeline, RenderError> {
        self.cached(
            &self.depth_pipelines,
            double_sided,
            || "pipeline 'ltc depth prepass'".into(),
            || {
                let module = self.scene_module(4)?;
                Ok(self.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                    label: Some("ltc depth prepass"),
                    layout: Some(&self.scene_pipeline_layout),
                    vertex: wgpu::VertexState {
                        module: &module,
                        entry_point: Some("vs_main"),
                        compilation_options: wgpu::PipelineCompilationOptions::default(),
                        buffers: &[Some(vertex_layout())],
                    },
                    primitive: primitive(double_sided),
                    depth_stencil: Some(depth_state(true)),
                    multisample: wgpu::MultisampleState::default(),
                    fragment: None,
                    multiview_mask: None,
                    cache: None,
                }))
            },
        )
    }

    fn light_pipeline(&self, hdr: HdrFormat) -> Result<wgpu::RenderPipeline, RenderError> {
        self.cached(
            &self.light_pipelines,
            hdr,
            || "pipeline 'ltc lights'".into(),
            || {
                let layout = self.device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                    label: Some("ltc lights"),
                    bind_group_layouts: &[Some(self.tables.layout()), Some(&self.frame_layout)],
                    immediate_size: 0,
                });
                Ok(self.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                    label: Some("ltc lights"),
                    layout: Some(&layout),
                    vertex: wgpu::VertexState {
                        module: &self.lights_module,
                        entry_point: Some("vs_light"),
                        compilation_options: wgpu::PipelineCompilationOptions::default(),
                        buffers: &[],
                    },
                    primitive: primitive(true),
                    depth_stencil: Some(depth_state(true)),
                    multisample: wgpu::MultisampleState::default(),
                    fragment: Some(wgpu::FragmentState {
                        module: &self.lights_module,
                        entry_point: Some("fs_light"),
                        compilation_options: wgpu::PipelineCompilationOptions::default(),
                        targets: &[Some(hdr.texture_format().into())],
                    }),
                    multiview_mask: None,
                    cache: None,
                }))
            },
        )
    }

    fn tonemap_pipeline(
        &self,
        format: wgpu::TextureFormat,
        tonemap: Tonemap,
    ) -> Result<wgpu::RenderPipeline, RenderError> {
        self.cached(
            &self.tonemap_pipelines,
            (format, tonemap),
            || format!("pipeline 'ltc tonemap' for {format:?}"),
            || {
                let constants = [
                    ("TONEMAP", f64::from(tonemap.id())),
                    ("ENCODE_SRGB", if needs_srgb_encode(format) { 1.0 } else { 0.0 }),
                ];
                Ok(self.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                    label: Some("ltc tonemap"),
                    layout: Some(&self.tonemap_pipeline_layout),
                    vertex: wgpu::VertexState {
                        module: &self.tonemap_module,
                        entry_point: Some("vs_fullscreen"),
                        compilation_options: wgpu::PipelineCompilationOptions::default(),
                        buffers: &[],
                    },
                    primitive: wgpu::PrimitiveState::default(),
                    depth_stencil: None,
                    multisample: wgpu::MultisampleState::default(),
                    fragment: Some(wgpu::FragmentState {
                        module: &self.tonemap_module,
                        entry_point: Some("fs_tonemap"),
                        compilation_options: wgpu::PipelineCompilationOptions {
                            constants: &constants,
                            ..Default::default()
                        },
                        targets: &[Some(format.into())],
                    }),
                    multiview_mask: None,
                    cache: None,
                }))
            },
        )
    }

    /// Checks a render target size against the device's limits: the HDR and depth targets and
    /// the tile lists are created at this size.
    fn check_target_size(&self, size: (u32, u32), lights: usize) -> Result<(), RenderError> {
        use crate::error::check_limit;
        let limits = self.device.limits();
        let max = u64::from(limits.max_texture_dimension_2d);
        check_limit("render target width", u64::from(size.0), max, "max_texture_dimension_2d")?;
        check_limit("render target height", u64::from(size.1), max, "max_texture_dimension_2d")?;
        let capacity = lights.clamp(1, MAX_TILE_LIGHTS) as u64;
        let tiles = u64::from(size.0.div_ceil(TILE_SIZE)) * u64::from(size.1.div_ceil(TILE_SIZE));
        let bytes = tiles * (capacity + 1) * 4;
        check_limit("tile light-list buffer (bytes)", bytes, limits.max_buffer_size, "max_buffer_size")?;
        check_limit(
            "tile light-list binding (bytes)",
            bytes,
            limits.max_storage_buffer_binding_size,
            "max_storage_buffer_binding_size",
        )
    }

    fn ensure_targets(&self, size: (u32, u32), hdr_format: HdrFormat, lights: usize) -> Result<(), RenderError> {
        let mut t = self.targets.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        let capacity = lights.clamp(1, MAX_TILE_LIGHTS) as u32;
        if let Some(cur) = t.as_ref()
            && cur.size == size
            && cur.hdr_format == hdr_format
            && cur.tile_capacity >= capacity
        {
            return Ok(());
        }
        self.check_target_size(size, lights)?;
        let targets = crate::error::captured(&self.device, "creating the render targets", || {
            self.create_targets(size, hdr_format, capacity)
        })?;
        *t = Some(targets);
        Ok(())
    }

    fn create_targets(&self, size: (u32, u32), hdr_format: HdrFormat, capacity: u32) -> Targets {
        let extent = wgpu::Extent3d { width: size.0, height: size.1, depth_or_array_layers: 1 };
        let hdr = self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("ltc hdr"),
            size: extent,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: hdr_format.texture_format(),
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let depth = self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("ltc depth"),
            size: extent,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Depth32Float,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let tiles_x = size.0.div_ceil(TILE_SIZE);
        let tiles_y = size.1.div_ceil(TILE_SIZE);
        let tiles = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("ltc tile lists"),
            size: u64::from(tiles_x * tiles_y) * u64::from(capacity + 1) * 4,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        Targets {
            size,
            hdr_format,
            hdr_view: hdr.create_view(&wgpu::TextureViewDescriptor::default()),
            hdr,
            depth_view: depth.create_view(&wgpu::TextureViewDescriptor::default()),
            tiles,
            tile_capacity: capacity,
            tiles_x,
            tiles_y,
        }
    }

    /// Renders `scene` into `target` (a view of mip 0 of a 2D texture; its size and format
    /// are the texture's). The HDR image is exposed, tone mapped and written: 8-bit sRGB
    /// formats are encoded by the hardware, 8-bit unorm formats by the shader, float formats
    /// receive the tone-mapped linear value ([`Tonemap::None`] keeps radiance × 2^EV).
    ///
    /// # Errors
    /// [`RenderError::Settings`] for a zero-sized target; [`RenderError::Limit`] for a target
    /// larger than the device allows (checked before anything is created);
    /// [`RenderError::Unsupported`] for [`LightLists::Tiled`] on a device without compute
    /// shaders, or an [`HdrFormat`] the device cannot render to
    /// ([`Renderer::supports_hdr_format`]); [`RenderError::Wgpu`] for any error wgpu reports while recording the frame
    /// (e.g. a `target` format that cannot be rendered to); [`RenderError::Poll`] or [`RenderError::Map`] if timing
    /// readback fails.
    pub fn render(
        &self,
        scene: &GpuScene,
        target: &wgpu::TextureView,
        settings: &RenderSettings,
    ) -> Result<FrameStats, RenderError> {
        let tex = target.texture();
        self.render_with_format(scene, target, (tex.width(), tex.height()), tex.format(), settings)
    }

    /// [`Renderer::render`] with an explicit size and format (for views that reinterpret).
    ///
    /// # Errors
    /// As [`Renderer::render`].
    pub fn render_with_format(
        &self,
        scene: &GpuScene,
        target: &wgpu::TextureView,
        size: (u32, u32),
        format: wgpu::TextureFormat,
        settings: &RenderSettings,
    ) -> Result<FrameStats, RenderError> {
        let start = Instant::now();
        if size.0 == 0 || size.1 == 0 {
            return Err(RenderError::Settings(format!("target size {}×{}", size.0, size.1)));
        }
        let key = self.key(scene, settings);
        let tiled = key.contains(PipelineKey::TILED);
        let cull_pipeline = match (&self.cull_pipeline, tiled) {
            (Some(p), true) => Some(p),
            (None, true) => {
                return Err(RenderError::Unsupported {
                    what: "compute shaders (LightLists::Tiled needs the tile culling pass)".into(),
                    backend: format!("{:?}", self.device.adapter_info().backend),
                });
            }
            (_, false) => None,
        };
        if !self.supports_hdr_format(settings.hdr_format) {
            return Err(RenderError::Unsupported {
                what: "Rgba32Float render targets (HdrFormat::F32; HdrFormat::F16 works everywhere)".into(),
                backend: format!("{:?}", self.device.adapter_info().backend),
            });
        }
        self.ensure_targets(size, settings.hdr_format, scene.light_count)?;
        // Every pipeline the frame uses, made (or found) before recording.
        let mut pipelines = HashMap::new();
        for d in &scene.draws {
            if scene.meshes[d.mesh].index_count == 0 {
                continue;
            }
            if tiled && let std::collections::hash_map::Entry::Vacant(e) = pipelines.entry((d.double_sided, true)) {
                e.insert(self.depth_pipeline(d.double_sided)?);
            }
            if let std::collections::hash_map::Entry::Vacant(e) = pipelines.entry((d.double_sided, false)) {
                e.insert(self.scene_pipeline(key, settings.debug_view.id(), d.double_sided, settings.hdr_format)?);
            }
        }
        let light_pipeline = if settings.show_lights && scene.visible_light_count > 0 {
            Some(self.light_pipeline(settings.hdr_format)?)
        } else {
            None
        };
        let tonemap_pipeline = self.tonemap_pipeline(format, settings.tonemap)?;
        let timing = crate::error::captured(&self.device, "recording the frame", || {
            self.record_frame(
                scene,
                target,
                size,
                settings,
                cull_pipeline,
                &pipelines,
                light_pipeline.as_ref(),
                &tonemap_pipeline,
            )
        })??;
        let cpu_ms = start.elapsed().as_secs_f64() * 1e3;
        let gpu = match timing {
            Some(t) => Some(t.read(&self.device, tiled)?),
            None => None,
        };
        Ok(FrameStats {
            key,
            draws: scene.draws.len(),
            lights: scene.light_count,
            mean_lights_per_draw: scene.mean_lights_per_draw,
            gpu,
            cpu_ms,
        })
    }

    #[allow(clippy::too_many_arguments)]
    fn record_frame(
        &self,
        scene: &GpuScene,
        target: &wgpu::TextureView,
        size: (u32, u32),
        settings: &RenderSettings,
        cull_pipeline: Option<&wgpu::ComputePipeline>,
        pipelines: &HashMap<(bool, bool), wgpu::RenderPipeline>,
        light_pipeline: Option<&wgpu::RenderPipeline>,
        tonemap_pipeline: &wgpu::RenderPipeline,
    ) -> Result<Option<&GpuTimer>, RenderError> {
        let tiled = cull_pipeline.is_some();
        let guard = self.targets.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        let targets = guard.as_ref().ok_or(RenderError::Internal("render targets missing after ensure_targets"))?;
        let camera = settings.camera.unwrap_or(scene.camera);
        let aspect = size.0 as f32 / size.1 as f32;
        let vp = camera.view_proj(aspect);
        let frame = GpuFrame {
            view_proj: vp.to_cols_array_2d(),
            inv_view_proj: vp.inverse().to_cols_array_2d(),
            camera_position: v4(camera.position(), 1.0),
            viewport: [size.0 as f32, size.1 as f32, 1.0 / size.0 as f32, 1.0 / size.1 as f32],
            area_light_count: scene.light_count as u32,
            point_light_count: scene.point_light_count as u32,
            tile_size: TILE_SIZE,
            tiles_x: targets.tiles_x,
            tiles_y: targets.tiles_y,
            tile_capacity: targets.tile_capacity,
            _pad: [0; 2],
        };
        self.queue.write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(&frame));
        let post = GpuPost { exposure: exposure_scale(settings.exposure_ev), _pad: [0.0; 3] };
        self.queue.write_buffer(&self.post_buffer, 0, bytemuck::bytes_of(&post));

        let texture_binding =
            |name| crate::bindings::binding(&ltc_wgsl::LIGHT_TEXTURE_BINDINGS, crate::shaders::LIGHT_TEXTURES, name);
        let (light_textures, light_texels) =
            (texture_binding("ltc_light_textures"), texture_binding("ltc_light_texels"));
        let frame_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("ltc frame"),
            layout: &self.frame_layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: self.frame_buffer.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: scene.lights.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 2, resource: scene.light_indices.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 3, resource: targets.tiles.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 4, resource: scene.point_lights.as_entire_binding() },
                wgpu::BindGroupEntry { binding: light_textures, resource: scene.light_textures.as_entire_binding() },
                wgpu::BindGroupEntry { binding: light_texels, resource: scene.light_texels.as_entire_binding() },
            ],
        });
        let timing = if settings.gpu_timing { self.timer.as_ref() } else { None };
        let mut enc = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("ltc frame") });

        let draw_all = |pass: &mut wgpu::RenderPass<'_>, depth_only: bool| {
            pass.set_bind_group(0, self.tables.bind_group(), &[]);
            pass.set_bind_group(1, &frame_group, &[]);
            let mut current: Option<(bool, bool)> = None;
            for d in &scene.draws {
                let mesh = &scene.meshes[d.mesh];
                if mesh.index_count == 0 {
                    continue;
                }
                if current != Some((d.double_sided, depth_only)) {
                    pass.set_pipeline(&pipelines[&(d.double_sided, depth_only)]);
                    current = Some((d.double_sided, depth_only));
                }
                pass.set_bind_group(2, &scene.materials[d.material], &[]);
                pass.set_bind_group(3, &scene.draw_bind_group, &[d.offset]);
                pass.set_vertex_buffer(0, mesh.vertices.slice(..));
                pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..mesh.index_count, 0, 0..1);
            }
        };

        if let Some(cull_pipeline) = cull_pipeline {
            {
                let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("ltc depth prepass"),
                    color_attachments: &[],
                    depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                        view: &targets.depth_view,
                        depth_ops: Some(wgpu::Operations {
                            load: wgpu::LoadOp::Clear(1.0),
                            store: wgpu::StoreOp::Store,
                        }),
                        stencil_ops: None,
                    }),
                    timestamp_writes: timing.map(|t| t.render_writes(0)),
                    occlusion_query_set: None,
                    multiview_mask: None,
                });
                draw_all(&mut pass, true);
            }
            let cull_frame = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("ltc cull frame"),
                layout: &self.cull_frame_layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: self.frame_buffer.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 1, resource: scene.lights.as_entire_binding() },
                ],
            });
            let cull_io = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("ltc cull io"),
                layout: &self.cull_io_layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::TextureView(&targets.depth_view),
                    },
                    wgpu::BindGroupEntry { binding: 1, resource: targets.tiles.as_entire_binding() },
                ],
            });
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("ltc cull tiles"),
                timestamp_writes: timing.map(|t| t.compute_writes(1)),
            });
            pass.set_pipeline(cull_pipeline);
            pass.set_bind_group(0, self.tables.bind_group(), &[]);
            pass.set_bind_group(1, &cull_frame, &[]);
            pass.set_bind_group(2, &cull_io, &[]);
            pass.dispatch_workgroups(targets.tiles_x, targets.tiles_y, 1);
        }
        {
            let bg = settings.background;
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("ltc shading"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &targets.hdr_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color {
                            r: f64::from(bg.x),
                            g: f64::from(bg.y),
                            b: f64::from(bg.z),
                            a: 1.0,
                        }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &targets.depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: if tiled { wgpu::LoadOp::Load } else { wgpu::LoadOp::Clear(1.0) },
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: timing.map(|t| t.render_writes(2)),
                occlusion_query_set: None,
                multiview_mask: None,
            });
            draw_all(&mut pass, false);
            if let Some(light_pipeline) = light_pipeline {
                pass.set_pipeline(light_pipeline);
                pass.set_bind_group(0, self.tables.bind_group(), &[]);
                pass.set_bind_group(1, &frame_group, &[]);
                let fan = 3 * (ltc_core::MAX_VERTICES as u32 - 2);
                pass.draw(0..fan, 0..scene.light_count as u32);
            }
        }
        {
            let tm_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("ltc tonemap"),
                layout: &self.tonemap_layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::TextureView(&targets.hdr_view),
                    },
                    wgpu::BindGroupEntry { binding: 1, resource: self.post_buffer.as_entire_binding() },
                ],
            });
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("ltc tonemap"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: target,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: timing.map(|t| t.render_writes(3)),
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(tonemap_pipeline);
            pass.set_bind_group(0, &tm_group, &[]);
            pass.draw(0..3, 0..1);
        }
        if let Some(t) = timing {
            t.resolve(&mut enc);
        }
        self.queue.submit([enc.finish()]);
        Ok(timing)
    }

    /// The HDR texture of the last frame (linear radiance, before exposure), for readback.
    /// `None` before the first frame.
    #[must_use]
    pub fn hdr_texture(&self) -> Option<wgpu::Texture> {
        self.targets.lock().ok().and_then(|t| t.as_ref().map(|t| t.hdr.clone()))
    }

    /// Waits until the GPU is idle.
    ///
    /// # Errors
    /// [`RenderError::Poll`] on device loss.
    pub fn wait_idle(&self) -> Result<(), RenderError> {
        self.device.poll(wgpu::PollType::wait_indefinitely()).map(|_| ()).map_err(RenderError::from)
    }
}

fn vertex_layout() -> wgpu::VertexBufferLayout<'static> {
    const ATTRS: [wgpu::VertexAttribute; 4] =
        wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2, 3 => Float32x4];
    wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<GpuVertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &ATTRS,
    }
}

fn primitive(double_sided: bool) -> wgpu::PrimitiveState {
    wgpu::PrimitiveState {
        topology: wgpu::PrimitiveTopology::TriangleList,
        front_face: wgpu::FrontFace::Ccw,
        cull_mode: if double_sided { None } else { Some(wgpu::Face::Back) },
        ..Default::default()
    }
}

fn depth_state(write: bool) -> wgpu::DepthStencilState {
    wgpu::DepthStencilState {
        format: wgpu::TextureFormat::Depth32Float,
        depth_write_enabled: Some(write),
        depth_compare: Some(wgpu::CompareFunction::LessEqual),
        stencil: wgpu::StencilState::default(),
        bias: wgpu::DepthBiasState::default(),
    }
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
