//! The renderer's bind group layouts, shader modules and pipeline cache: every specialized
//! pipeline is made once (inside an error scope: a failure is a [`RenderError::Wgpu`] naming the
//! pipeline, not cached) and found again by its [`PipelineId`].
//!
//! Groups of the scene pipelines: 0 the [`crate::LtcLighting`] layer (tables, lights,
//! light-texture pyramids; [`ltc_wgsl::LIGHTING_BINDINGS`]), 1 the frame ([`crate::bindings::frame`]),
//! 2 the material, 3 the draw (dynamic offset).

use crate::RenderError;
use crate::bindings::{frame, storage_entry, texture_entry, uniform_entry};
use crate::gpu::{GpuDraw, GpuVertex};
use crate::settings::HdrFormat;
use crate::shaders::{
    LightStorage, PipelineKey, TONEMAP_WGSL, capacity_for, cull_source, lights_source_for, scene_source_for,
};
use crate::tonemap::Tonemap;
use std::collections::HashMap;
use std::hash::Hash;
use std::sync::Mutex;

/// What a cached pipeline is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum PipelineId {
    /// The shading pass: key, debug view, double-sided, HDR format.
    Scene(PipelineKey, u32, bool, HdrFormat),
    /// The depth prepass (tiled light lists), double-sided or not.
    Depth(bool),
    /// The light polygons.
    Lights(HdrFormat),
    /// Tone mapping into a target format.
    Tonemap(wgpu::TextureFormat, Tonemap),
    /// Denoised shadows' G-buffer pass, double-sided or not.
    GBuffer(bool),
}

/// What a cached compute pipeline is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum ComputeId {
    /// Denoised shadows' estimate pass.
    ShadowEstimate {
        /// The Disney diffuse table (else Lambert).
        disney: bool,
        /// Shape lights' estimator compiled in (the scene has some: [`PipelineKey::SHAPES`]).
        shapes: bool,
    },
    /// One à-trous iteration.
    Denoise,
}

/// Denoised shadows' G-buffer formats: shading normal + roughness, shadow-ray origin offset (the
/// position comes from the depth buffer: renderable everywhere, unlike `Rgba32Float`).
pub(crate) const GBUFFER_FORMATS: [wgpu::TextureFormat; 2] =
    [wgpu::TextureFormat::Rgba16Float, wgpu::TextureFormat::Rgba16Float];

/// The bind group layouts of the renderer's own groups (the lighting group's is the layer's).
pub(crate) struct Layouts {
    pub(crate) lighting: wgpu::BindGroupLayout,
    pub(crate) frame: wgpu::BindGroupLayout,
    pub(crate) cull_frame: wgpu::BindGroupLayout,
    pub(crate) cull_io: wgpu::BindGroupLayout,
    pub(crate) material: wgpu::BindGroupLayout,
    pub(crate) draw: wgpu::BindGroupLayout,
    pub(crate) tonemap: wgpu::BindGroupLayout,
    /// The estimate pass's group 2: the G-buffer and the sums it writes (storage-buffer devices
    /// only, as denoised shadows).
    pub(crate) shadow_estimate: Option<wgpu::BindGroupLayout>,
    /// The à-trous iteration's one group: parameters, sums in, sums out (storage-buffer devices).
    pub(crate) denoise: Option<wgpu::BindGroupLayout>,
}

impl Layouts {
    fn new(device: &wgpu::Device, storage: LightStorage) -> Self {
        let fs = wgpu::ShaderStages::FRAGMENT;
        let vf = wgpu::ShaderStages::VERTEX_FRAGMENT;
        let cs = wgpu::ShaderStages::COMPUTE;
        let frame_entries = match storage {
            LightStorage::Storage => vec![
                uniform_entry(frame::FRAME, vf | cs, false),
                storage_entry(frame::LIGHT_INDICES, fs, true),
                storage_entry(frame::TILE_LISTS, fs, true),
                storage_entry(frame::POINT_LIGHTS, fs, true),
                storage_entry(frame::SHADOW_BVH, fs | cs, true),
                storage_entry(frame::SHADOW_SUMS, fs, true),
            ],
            // Uniform arrays, no tile lists (WebGL2 class: no storage buffers, no compute).
            LightStorage::Uniform { .. } => vec![
                uniform_entry(frame::FRAME, vf | cs, false),
                uniform_entry(frame::LIGHT_INDICES, fs, false),
                uniform_entry(frame::POINT_LIGHTS, fs, false),
            ],
        };
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("ltc frame"),
            entries: &frame_entries,
        });
        let cull_frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("ltc cull frame"),
            entries: &[uniform_entry(frame::FRAME, cs, false)],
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
            ][..if storage == LightStorage::Storage { 2 } else { 1 }], // never bound without storage buffers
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
        let unfilterable = |binding: u32| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: cs,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: false },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        };
        let with_storage = storage == LightStorage::Storage;
        let shadow_estimate = with_storage.then(|| {
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("ltc shadow estimate"),
                entries: &[unfilterable(0), unfilterable(1), unfilterable(2), storage_entry(3, cs, false)],
            })
        });
        let denoise = with_storage.then(|| {
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("ltc shadow denoise"),
                entries: &[uniform_entry(0, cs, false), storage_entry(1, cs, true), storage_entry(2, cs, false)],
            })
        });
        Self {
            shadow_estimate,
            denoise,
            lighting: crate::LtcLighting::create_layout(device, storage),
            frame: frame_layout,
            cull_frame: cull_frame_layout,
            cull_io: cull_io_layout,
            material: material_layout,
            draw: draw_layout,
            tonemap: tonemap_layout,
        }
    }
}

/// Layouts, modules and the pipeline cache of one [`crate::Renderer`].
pub(crate) struct Pipelines {
    device: wgpu::Device,
    pub(crate) layouts: Layouts,
    scene_layout: wgpu::PipelineLayout,
    lights_layout: wgpu::PipelineLayout,
    tonemap_layout: wgpu::PipelineLayout,
    lights_module: wgpu::ShaderModule,
    tonemap_module: wgpu::ShaderModule,
    /// `None` on devices without compute shaders (GL ES 3.0 / WebGL2 class) or storage buffers:
    /// no tile pass, the per-draw light lists serve every scene.
    pub(crate) cull: Option<wgpu::ComputePipeline>,
    /// How the lights reach the shaders.
    pub(crate) storage: LightStorage,
    /// Scene modules by vertex class ([`capacity_for`]).
    modules: Mutex<HashMap<usize, wgpu::ShaderModule>>,
    pipelines: Mutex<HashMap<PipelineId, wgpu::RenderPipeline>>,
    computes: Mutex<HashMap<ComputeId, wgpu::ComputePipeline>>,
}

/// `cache[key]`, made by `make` inside an error scope the first time (the lock is not held
/// while making: `make` may use another cache); a failed `make` is returned as
/// [`RenderError::Wgpu`] naming `label` and not cached.
fn cached<K: Eq + Hash, V: Clone>(
    device: &wgpu::Device,
    cache: &Mutex<HashMap<K, V>>,
    key: K,
    label: impl FnOnce() -> String,
    make: impl FnOnce() -> Result<V, RenderError>,
) -> Result<V, RenderError> {
    let lock = || cache.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    if let Some(v) = lock().get(&key) {
        return Ok(v.clone());
    }
    let v = crate::error::captured(device, &label(), make)??;
    Ok(lock().entry(key).or_insert(v).clone())
}

impl Pipelines {
    /// Layouts and the fixed modules for `storage`; the tile-culling pipeline when `compute`
    /// (and storage buffers).
    pub(crate) fn new(device: &wgpu::Device, compute: bool, storage: LightStorage) -> Self {
        let layouts = Layouts::new(device, storage);
        let pipeline_layout = |label: &str, groups: &[&wgpu::BindGroupLayout]| {
            let groups: Vec<Option<&wgpu::BindGroupLayout>> = groups.iter().map(|g| Some(*g)).collect();
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(label),
                bind_group_layouts: &groups,
                immediate_size: 0,
            })
        };
        let l = &layouts;
        let scene_layout = pipeline_layout("ltc scene", &[&l.lighting, &l.frame, &l.material, &l.draw]);
        let lights_layout = pipeline_layout("ltc lights", &[&l.lighting, &l.frame]);
        let tonemap_layout = pipeline_layout("ltc tonemap", &[&l.tonemap]);
        let module = |label: &str, src: String| {
            device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(label),
                source: wgpu::ShaderSource::Wgsl(src.into()),
            })
        };
        let lights_module = module("ltc lights.wgsl", lights_source_for(storage));
        let tonemap_module = module("ltc tonemap.wgsl", TONEMAP_WGSL.to_owned());
        let cull = (compute && storage == LightStorage::Storage).then(|| {
            let cull_module = module("ltc cull.wgsl", cull_source());
            let layout = pipeline_layout("ltc cull", &[&l.lighting, &l.cull_frame, &l.cull_io]);
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("ltc cull tiles"),
                layout: Some(&layout),
                module: &cull_module,
                entry_point: Some("cull_tiles"),
                compilation_options: wgpu::PipelineCompilationOptions::default(),
                cache: None,
            })
        });
        Self {
            device: device.clone(),
            layouts,
            scene_layout,
            lights_layout,
            tonemap_layout,
            lights_module,
            tonemap_module,
            cull,
            storage,
            modules: Mutex::new(HashMap::new()),
            pipelines: Mutex::new(HashMap::new()),
            computes: Mutex::new(HashMap::new()),
        }
    }

    /// Denoised shadows' G-buffer pipeline (scene.wgsl's `fs_gbuffer`).
    pub(crate) fn gbuffer_pipeline(&self, double_sided: bool) -> Result<wgpu::RenderPipeline, RenderError> {
        let targets: Vec<Option<wgpu::ColorTargetState>> =
            GBUFFER_FORMATS.iter().map(|&format| Some(format.into())).collect();
        self.geometry_pipeline(PipelineId::GBuffer(double_sided), "ltc shadow G-buffer", Some(("fs_gbuffer", &targets)))
    }

    /// A pipeline drawing the scene's geometry with depth (scene.wgsl's `vs_main`, the smallest
    /// module), into `fragment`'s targets or depth only: the depth prepass and the G-buffer.
    fn geometry_pipeline(
        &self,
        id: PipelineId,
        label: &str,
        fragment: Option<(&str, &[Option<wgpu::ColorTargetState>])>,
    ) -> Result<wgpu::RenderPipeline, RenderError> {
        let double_sided = matches!(id, PipelineId::Depth(true) | PipelineId::GBuffer(true));
        cached(
            &self.device,
            &self.pipelines,
            id,
            || format!("pipeline '{label}'"),
            || {
                let module = self.scene_module(4)?;
                Ok(self.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                    label: Some(label),
                    layout: Some(&self.scene_layout),
                    vertex: wgpu::VertexState {
                        module: &module,
                        entry_point: Some("vs_main"),
                        compilation_options: wgpu::PipelineCompilationOptions::default(),
                        buffers: &[Some(vertex_layout())],
                    },
                    primitive: primitive(double_sided),
                    depth_stencil: Some(depth_state(true)),
                    multisample: wgpu::MultisampleState::default(),
                    fragment: fragment.map(|(entry, targets)| wgpu::FragmentState {
                        module: &module,
                        entry_point: Some(entry),
                        compilation_options: wgpu::PipelineCompilationOptions::default(),
                        targets,
                    }),
                    multiview_mask: None,
                    cache: None,
                }))
            },
        )
    }

    /// A compute pipeline of denoised shadows.
    pub(crate) fn shadow_compute(&self, id: ComputeId) -> Result<wgpu::ComputePipeline, RenderError> {
        cached(
            &self.device,
            &self.computes,
            id,
            || format!("compute pipeline {id:?}"),
            || {
                let l = &self.layouts;
                let (Some(estimate_io), Some(denoise_io)) = (&l.shadow_estimate, &l.denoise) else {
                    return Err(RenderError::Internal("denoised shadows' layouts on a device without storage buffers"));
                };
                let (label, source, entry, groups): (&str, String, &str, Vec<Option<&wgpu::BindGroupLayout>>) = match id
                {
                    ComputeId::ShadowEstimate { .. } => (
                        "ltc shadow_estimate.wgsl",
                        crate::shaders::shadow_estimate_source(),
                        "cs_estimate",
                        vec![Some(&l.lighting), Some(&l.frame), Some(estimate_io)],
                    ),
                    ComputeId::Denoise => (
                        "ltc denoise.wgsl",
                        crate::shaders::DENOISE_WGSL.to_owned(),
                        "cs_atrous",
                        vec![Some(denoise_io)],
                    ),
                };
                let module = self.device.create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some(label),
                    source: wgpu::ShaderSource::Wgsl(source.into()),
                });
                let layout = self.device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                    label: Some(label),
                    bind_group_layouts: &groups,
                    immediate_size: 0,
                });
                let constants: Vec<(&str, f64)> = match id {
                    ComputeId::ShadowEstimate { disney, shapes } => vec![
                        ("LTC_DISNEY", if disney { 1.0 } else { 0.0 }),
                        ("LTC_SHADOW_SHAPES", if shapes { 1.0 } else { 0.0 }),
                    ],
                    ComputeId::Denoise => Vec::new(),
                };
                Ok(self.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(label),
                    layout: Some(&layout),
                    module: &module,
                    entry_point: Some(entry),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants: &constants,
                        ..Default::default()
                    },
                    cache: None,
                }))
            },
        )
    }

    /// Specialized shading pipelines built so far.
    pub(crate) fn scene_pipeline_count(&self) -> usize {
        self.pipelines.lock().map(|m| m.keys().filter(|k| matches!(k, PipelineId::Scene(..))).count()).unwrap_or(0)
    }

    fn scene_module(&self, max_vertices: usize) -> Result<wgpu::ShaderModule, RenderError> {
        let class = capacity_for(max_vertices).0;
        let label = format!("ltc scene.wgsl (≤ {class} vertices)");
        cached(
            &self.device,
            &self.modules,
            class,
            || label.clone(),
            || {
                Ok(self.device.create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some(&label),
                    source: wgpu::ShaderSource::Wgsl(scene_source_for(class, self.storage).into()),
                }))
            },
        )
    }

    pub(crate) fn scene_pipeline(
        &self,
        key: PipelineKey,
        debug: u32,
        double_sided: bool,
        hdr: HdrFormat,
    ) -> Result<wgpu::RenderPipeline, RenderError> {
        let label = format!("ltc scene {key:?}");
        cached(
            &self.device,
            &self.pipelines,
            PipelineId::Scene(key, debug, double_sided, hdr),
            || format!("pipeline '{label}'"),
            || {
                let constants = key.constants(debug);
                let module = self.scene_module(key.max_vertices())?;
                Ok(self.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                    label: Some(&label),
                    layout: Some(&self.scene_layout),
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

    pub(crate) fn depth_pipeline(&self, double_sided: bool) -> Result<wgpu::RenderPipeline, RenderError> {
        self.geometry_pipeline(PipelineId::Depth(double_sided), "ltc depth prepass", None)
    }

    pub(crate) fn light_pipeline(&self, hdr: HdrFormat) -> Result<wgpu::RenderPipeline, RenderError> {
        cached(
            &self.device,
            &self.pipelines,
            PipelineId::Lights(hdr),
            || "pipeline 'ltc lights'".into(),
            || {
                Ok(self.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                    label: Some("ltc lights"),
                    layout: Some(&self.lights_layout),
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

    pub(crate) fn tonemap_pipeline(
        &self,
        format: wgpu::TextureFormat,
        tonemap: Tonemap,
    ) -> Result<wgpu::RenderPipeline, RenderError> {
        cached(
            &self.device,
            &self.pipelines,
            PipelineId::Tonemap(format, tonemap),
            || format!("pipeline 'ltc tonemap' for {format:?}"),
            || {
                let constants = [
                    ("TONEMAP", f64::from(tonemap.id())),
                    ("ENCODE_SRGB", if needs_srgb_encode(format) { 1.0 } else { 0.0 }),
                ];
                Ok(self.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                    label: Some("ltc tonemap"),
                    layout: Some(&self.tonemap_layout),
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
}

/// Does an 8-bit target need the shader to encode sRGB (a non-sRGB unorm format)?
fn needs_srgb_encode(format: wgpu::TextureFormat) -> bool {
    use wgpu::TextureFormat as F;
    matches!(format, F::Rgba8Unorm | F::Bgra8Unorm | F::Rgb10a2Unorm)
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
