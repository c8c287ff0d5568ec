//! The renderer: "render this scene into this texture view".
//!
//! Built on the [`crate::LtcLighting`] layer: each prepared scene has one (its lights, light
//! textures and the renderer's tables), bound as group 0 of every pass, and the forward pass
//! shades through ltc-wgsl's per-light function, as an engine's material would. The seams:
//! [`crate::settings`] (what to render), [`crate::gpu_scene`] (the uploaded scene), `pipelines.rs`
//! (layouts, modules, the one pipeline cache), `passes.rs` (targets and one function per pass);
//! this file orchestrates them.

use crate::RenderError;
use crate::culling::{MAX_TILE_LIGHTS, TILE_SIZE, TILED_LIGHT_THRESHOLD, has_compute};
use crate::gpu::{GpuDraw, GpuFrame, GpuLight, GpuPointLight, GpuPost, v4};
pub use crate::gpu_scene::GpuScene;
use crate::gpu_scene::{DefaultTextures, light_lists, scene_features, upload_materials, upload_meshes};
use crate::light_texture::Prefilter;
use crate::lighting::LtcLighting;
use crate::passes::{Frame, ShadowRun, Targets};
use crate::pipelines::Pipelines;
use crate::scene::Scene;
pub use crate::settings::{DebugView, DiffuseModel, HdrFormat, LightLists, RenderSettings, Shadows};
use crate::shaders::{LightStorage, PipelineKey};
use crate::tables::TablePlanes;
use crate::timing::{GpuTimer, PassTimings};
use crate::tonemap::exposure_scale;
use glam::Vec3;
use ltc_core::LtcTable;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};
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
    /// Frames the shadows average ([`crate::Shadows::accumulate`]): 1 for a frame's own
    /// estimate, 0 without shadows.
    pub shadow_frames: u32,
}

/// The renderer. Holds the device, the uploaded tables, the pipelines (one per [`PipelineKey`],
/// debug view, cull mode and HDR format, made when first used) and the render targets.
pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    planes: TablePlanes,
    pipelines: Pipelines,
    /// Can the device render to `Rgba32Float` ([`HdrFormat::F32`])?
    f32_targets: bool,
    material_sampler: wgpu::Sampler,
    defaults: DefaultTextures,
    frame_buffer: wgpu::Buffer,
    post_buffer: wgpu::Buffer,
    targets: Mutex<Option<Targets>>,
    timer: Option<GpuTimer>,
    /// The light-texture prefilter, shared by the scenes' lighting layers.
    prefilter: Arc<OnceLock<Prefilter>>,
    prefilter_timer: OnceLock<Option<GpuTimer>>,
}

/// Storage buffers the shading pass binds in its fragment stage: the lighting group's three
/// (light-texture descriptors and texels, lights) and the frame group's five (light lists, tile
/// lists, point lights, the shadow BVH, the denoised shadow sums). WebGPU guarantees 8.
const FRAME_STORAGE_BUFFERS: u32 = 8;

/// The estimate pass's shadows for one frame: the G-buffer pass's pipelines by (double-sided,
/// false), the estimate and à-trous compute pipelines, the iteration count and the frame's part
/// in the accumulation.
type ShadowPipelines =
    (HashMap<(bool, bool), wgpu::RenderPipeline>, wgpu::ComputePipeline, wgpu::ComputePipeline, u32, ShadowRun);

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
    /// Works on every wgpu backend (Vulkan, Metal, DX12, desktop GL, GLES 3.1 and WebGL2 /
    /// GLES 3.0); without compute shaders the GPU tile culling pass is left out and per-draw
    /// light lists serve every scene.
    ///
    /// On a device without storage buffers in its shaders (WebGL2 / GLES 3.0 class) the lights,
    /// light lists and point lights are uniform arrays ([`LightStorage::Uniform`]: on WebGL2 at
    /// most 51 area lights, 4096 light-list entries, 256 point lights; no textured lights), the
    /// same shading functions; [`Renderer::light_storage`] says which.
    ///
    /// # Errors
    /// [`RenderError::Unsupported`] on a device with neither storage buffers nor uniform
    /// bindings large enough for one light (render with [`crate::cpu`] there);
    /// [`RenderError::Wgpu`] if wgpu rejects a shader or pipeline (never a panic).
    pub fn with_tables(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        ggx: &LtcTable,
        diffuse: Option<&LtcTable>,
    ) -> Result<Self, RenderError> {
        let limits = device.limits();
        let storage = LightStorage::for_limits(&limits, FRAME_STORAGE_BUFFERS).ok_or_else(|| RenderError::Unsupported {
            what: format!(
                "{FRAME_STORAGE_BUFFERS} storage buffers per shader stage (it has {}) or 7 uniform buffers of ≥ 320 bytes",
                limits.max_storage_buffers_per_shader_stage
            ),
            backend: format!("{:?}", device.adapter_info().backend),
        })?;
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
            Self::create(device, queue, ggx, diffuse, compute, storage)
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
        storage: LightStorage,
    ) -> Self {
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
        let uniform = |label: &str, size: usize| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        Self {
            device: device.clone(),
            queue: queue.clone(),
            planes: TablePlanes::upload(device, queue, ggx, diffuse),
            pipelines: Pipelines::new(device, compute, storage),
            f32_targets: false,
            material_sampler,
            defaults: DefaultTextures::new(device, queue),
            frame_buffer: uniform("ltc frame", std::mem::size_of::<GpuFrame>()),
            post_buffer: uniform("ltc post", std::mem::size_of::<GpuPost>()),
            targets: Mutex::new(None),
            timer: GpuTimer::new(device, queue),
            prefilter: Arc::default(),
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
    /// The uploaded tables (shared by the scenes' lighting layers).
    #[must_use]
    pub fn tables(&self) -> &TablePlanes {
        &self.planes
    }
    /// How lights and light lists reach the shaders on this device (uniform arrays on
    /// WebGL2-class devices).
    #[must_use]
    pub fn light_storage(&self) -> LightStorage {
        self.pipelines.storage
    }
    /// Whether GPU timing is available (the adapter has timestamp queries).
    #[must_use]
    pub fn has_gpu_timing(&self) -> bool {
        self.timer.is_some()
    }
    /// Number of specialized scene pipelines built so far.
    #[must_use]
    pub fn cached_pipelines(&self) -> usize {
        self.pipelines.scene_pipeline_count()
    }

    /// The pipeline key for a prepared scene and settings.
    #[must_use]
    pub fn key(&self, scene: &GpuScene, settings: &RenderSettings) -> PipelineKey {
        let mut key =
            scene.features | PipelineKey::from_horizon(settings.horizon) | PipelineKey::from_edge(settings.edge);
        if settings.diffuse == DiffuseModel::Disney && self.planes.has_diffuse {
            key |= PipelineKey::DISNEY_DIFFUSE;
        }
        if settings.light_textures == crate::LightTextureFetch::Exact && key.contains(PipelineKey::TEXTURED) {
            key |= PipelineKey::EXACT_LIGHT_TEXTURES;
        }
        let tiled = match settings.light_lists {
            LightLists::Auto => scene.light_count >= TILED_LIGHT_THRESHOLD && self.pipelines.cull.is_some(),
            LightLists::PerDraw => false,
            LightLists::Tiled => scene.light_count > 0,
        };
        if tiled {
            key |= PipelineKey::TILED;
        }
        if settings.shadows.is_some()
            && scene.shadows_prepared
            && key.intersects(
                PipelineKey::CONVEX_QUADS
                    | PipelineKey::GENERAL_LIGHTS
                    | PipelineKey::POINT_LIGHTS
                    | PipelineKey::SHAPES,
            )
        {
            key |= PipelineKey::SHADOWS;
            if settings.shadows.is_some_and(|s| s.uses_estimate_pass())
                && self.pipelines.storage == LightStorage::Storage
            {
                key |= PipelineKey::SHADOWS_DENOISED;
            }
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
        self.check_light_limits(scene)?;
        let max_dim = u64::from(limits.max_texture_dimension_2d);
        for (i, t) in scene.textures.iter().enumerate() {
            check_limit(&format!("texture {i} width"), u64::from(t.width), max_dim, "max_texture_dimension_2d")?;
            check_limit(&format!("texture {i} height"), u64::from(t.height), max_dim, "max_texture_dimension_2d")?;
        }
        crate::error::captured(&self.device, "uploading the scene", || self.upload(scene))?
    }

    /// The lights fit a storage binding, or on a uniform-array device the arrays.
    fn check_light_limits(&self, scene: &Scene) -> Result<(), RenderError> {
        use crate::error::check_limit;
        match self.pipelines.storage {
            LightStorage::Storage => check_limit(
                "area light buffer (bytes)",
                (scene.lights.len() * std::mem::size_of::<GpuLight>()) as u64,
                self.device.limits().max_storage_buffer_binding_size,
                "max_storage_buffer_binding_size",
            ),
            LightStorage::Uniform { lights, points, .. } => {
                let why = "max_uniform_buffer_binding_size (uniform light arrays)";
                check_limit("area lights", scene.lights.len() as u64, u64::from(lights), why)?;
                check_limit("point lights", scene.point_lights.len() as u64, u64::from(points), why)
            }
        }
    }

    /// A light-list or point-light buffer holding `bytes`: storage of at least `min` bytes (one
    /// element: bindings may not be empty; `COPY_DST`: rewritten by [`Renderer::update`]), or on
    /// a uniform-array device a uniform buffer of the array's fixed size `uniform_bytes` (`what`
    /// names it in the error when `bytes` do not fit).
    fn list_buffer(
        &self,
        label: &str,
        bytes: &[u8],
        min: u64,
        uniform_bytes: u64,
        what: &str,
    ) -> Result<wgpu::Buffer, RenderError> {
        let (usage, size) = match self.pipelines.storage {
            LightStorage::Storage => (wgpu::BufferUsages::STORAGE, (bytes.len() as u64).max(min).next_power_of_two()),
            LightStorage::Uniform { .. } => {
                crate::error::check_limit(
                    what,
                    bytes.len() as u64,
                    uniform_bytes,
                    "max_uniform_buffer_binding_size (uniform light arrays)",
                )?;
                (wgpu::BufferUsages::UNIFORM, uniform_bytes)
            }
        };
        let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size,
            usage: usage | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        if !bytes.is_empty() {
            self.queue.write_buffer(&buffer, 0, bytes);
        }
        Ok(buffer)
    }

    /// Bytes of the uniform light-list and point-light arrays (0 with storage buffers).
    fn uniform_list_bytes(&self) -> (u64, u64) {
        match self.pipelines.storage {
            LightStorage::Storage => (0, 0),
            LightStorage::Uniform { indices, points, .. } => {
                (u64::from(indices) * 4, u64::from(points) * std::mem::size_of::<GpuPointLight>() as u64)
            }
        }
    }

    fn upload(&self, scene: &Scene) -> Result<GpuScene, RenderError> {
        let device = &self.device;
        let meshes = upload_meshes(device, scene);
        let layouts = &self.pipelines.layouts;
        let materials =
            upload_materials(device, &self.queue, scene, &layouts.material, &self.defaults, &self.material_sampler);
        // Lights, light textures and tables: the scene's lighting layer, on the renderer's
        // tables, layout and prefilter.
        let mut lighting = LtcLighting::from_parts(
            device,
            layouts.lighting.clone(),
            self.planes.clone(),
            self.prefilter.clone(),
            self.pipelines.storage,
        );
        lighting.update_lights(&self.queue, &scene.lights, &scene.light_images)?;
        let (indices, draws, draw_data, mean_lights_per_draw) = light_lists(scene);
        let draw_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("ltc draws"),
            contents: &draw_data,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        });
        let draw_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("ltc draws"),
            layout: &layouts.draw,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &draw_buffer,
                    offset: 0,
                    size: wgpu::BufferSize::new(std::mem::size_of::<GpuDraw>() as u64),
                }),
            }],
        });
        let (index_bytes, point_bytes) = self.uniform_list_bytes();
        let light_indices = self.list_buffer(
            "ltc light lists",
            bytemuck::cast_slice(&indices),
            16,
            index_bytes,
            "light-list entries (bytes)",
        )?;
        let points: Vec<GpuPointLight> = scene
            .point_lights
            .iter()
            .map(|p| GpuPointLight { position: v4(p.position, 1.0), intensity: v4(p.intensity, 0.0) })
            .collect();
        let point_lights = self.list_buffer(
            "ltc point lights",
            bytemuck::cast_slice(&points),
            std::mem::size_of::<GpuPointLight>() as u64,
            point_bytes,
            "point lights (bytes)",
        )?;
        Ok(GpuScene {
            meshes,
            materials,
            draws,
            draw_buffer,
            draw_bind_group,
            lighting,
            light_indices,
            point_lights,
            light_count: scene.lights.len(),
            visible_light_count: scene.lights.iter().filter(|l| l.visible).count(),
            point_light_count: scene.point_lights.len(),
            shadow_bvh: self.shadow_bvh_buffer(&[[0.0; 4]]),
            shadows_prepared: false,
            shadow_slots: 0,
            features: scene_features(scene),
            camera: scene.camera_or_default(),
            mean_lights_per_draw,
            generation: crate::gpu_scene::next_generation(),
        })
    }

    /// Moves what moves without preparing the scene again: the lights (positions, shapes,
    /// radiance, texture frames — and their number) and the instances' transforms of `scene`,
    /// which must otherwise be the scene `prepared` was made from: the same meshes, materials,
    /// textures and light images, the same instances and point lights. The lights go to the
    /// scene's [`crate::LtcLighting`] layer ([`crate::LtcLighting::update_lights`]: O(lights),
    /// a textured light keeps its pyramid while its polygon stays put in its texture's uv
    /// space); the per-draw light lists and the draw uniforms are rewritten (culling bounds are
    /// recomputed: O(vertices)); meshes and material textures stay.
    ///
    /// # Errors
    /// [`RenderError::Settings`] when `scene` differs from the prepared one in more than that
    /// (prepare it again), [`RenderError::Scene`] for an invalid scene, [`RenderError::Limit`]
    /// for more lights than a storage buffer holds, [`RenderError::Wgpu`].
    pub fn update(&self, prepared: &mut GpuScene, scene: &Scene) -> Result<(), RenderError> {
        scene.validate()?;
        let differs = scene.instances.len() != prepared.draws.len()
            || scene.point_lights.len() != prepared.point_light_count
            || scene.instances.iter().zip(&prepared.draws).any(|(i, d)| i.mesh != d.mesh || i.material != d.material);
        if differs {
            return Err(RenderError::Settings(
                "Renderer::update moves lights and instances; this scene differs in more than that: prepare it".into(),
            ));
        }
        self.check_light_limits(scene)?;
        prepared.lighting.update_lights(&self.queue, &scene.lights, &scene.light_images)?;
        crate::error::captured(&self.device, "Renderer::update", || -> Result<(), RenderError> {
            let (indices, draws, draw_data, mean) = light_lists(scene);
            let bytes: &[u8] = bytemuck::cast_slice(&indices);
            if bytes.len() as u64 > prepared.light_indices.size() {
                let (index_bytes, _) = self.uniform_list_bytes();
                prepared.light_indices =
                    self.list_buffer("ltc light lists", bytes, 16, index_bytes, "light-list entries (bytes)")?;
            } else if !bytes.is_empty() {
                self.queue.write_buffer(&prepared.light_indices, 0, bytes);
            }
            self.queue.write_buffer(&prepared.draw_buffer, 0, &draw_data);
            prepared.draws = draws;
            prepared.mean_lights_per_draw = mean;
            prepared.light_count = scene.lights.len();
            prepared.visible_light_count = scene.lights.iter().filter(|l| l.visible).count();
            prepared.features = scene_features(scene);
            prepared.generation = crate::gpu_scene::next_generation();
            Ok(())
        })??;
        if prepared.shadows_prepared {
            self.prepare_shadows(prepared, scene)?; // the instances may have moved
        }
        Ok(())
    }

    /// Uploads `scene`'s BVH for shadow rays ([`RenderSettings::shadows`]; `prepared` must have
    /// been made from `scene`): its world-space triangles in the project's one BVH
    /// ([`crate::bvh::Bvh`]), packed by [`crate::gpu::pack_bvh`]. [`Renderer::update`] rebuilds
    /// it when it has been uploaded. Costs a BVH build (obvhs, single-threaded) and 32 bytes per
    /// node plus 48 per triangle of GPU memory.
    ///
    /// # Errors
    /// [`RenderError::Unsupported`] on a device without storage buffers ([`LightStorage::Uniform`]);
    /// [`RenderError::Limit`] for a scene whose BVH exceeds the device's storage binding size or
    /// is deeper than [`crate::gpu::BVH_MAX_DEPTH`]; [`RenderError::Wgpu`].
    pub fn prepare_shadows(&self, prepared: &mut GpuScene, scene: &Scene) -> Result<(), RenderError> {
        use crate::error::check_limit;
        if self.pipelines.storage != LightStorage::Storage {
            return Err(RenderError::Unsupported {
                what: "storage buffers in fragment shaders (the shadow rays' BVH)".into(),
                backend: format!("{:?}", self.device.adapter_info().backend),
            });
        }
        let bvh = crate::bvh::Bvh::new(scene);
        // Every light is shadowed and gets a shadow slot; a concave polygon also the CPU
        // sampler's triangles (convex ones are sampled by the fan of their vertices).
        let shadowed = vec![true; scene.lights.len()];
        let triangles: Vec<Vec<[u32; 3]>> = scene
            .lights
            .iter()
            .map(|l| {
                if l.shape.is_some() || l.light.polygon.is_convex() {
                    return Vec::new();
                }
                let t = ltc_core::ground_truth::polygon_triangles(l.light.polygon.vertices());
                t.into_iter().map(|[a, b, c]| [a as u32, b as u32, c as u32]).collect()
            })
            .collect();
        let (words, depth, slots) = crate::gpu::pack_bvh(&bvh, &shadowed, &triangles);
        check_limit("shadow BVH depth", depth as u64, crate::gpu::BVH_MAX_DEPTH as u64, "gpu::BVH_MAX_DEPTH")?;
        let bytes = (words.len() * 16) as u64;
        let limits = self.device.limits();
        check_limit(
            "shadow BVH (bytes)",
            bytes,
            limits.max_storage_buffer_binding_size,
            "max_storage_buffer_binding_size",
        )?;
        check_limit("shadow BVH (bytes)", bytes, limits.max_buffer_size, "max_buffer_size")?;
        prepared.shadow_bvh =
            crate::error::captured(&self.device, "uploading the shadow BVH", || self.shadow_bvh_buffer(&words))?;
        prepared.shadows_prepared = true;
        prepared.shadow_slots = slots;
        prepared.generation = crate::gpu_scene::next_generation();
        Ok(())
    }

    /// A storage buffer holding `words` (on uniform-array devices, where it is never bound, a
    /// plain one).
    fn shadow_bvh_buffer(&self, words: &[[f32; 4]]) -> wgpu::Buffer {
        let usage = match self.pipelines.storage {
            LightStorage::Storage => wgpu::BufferUsages::STORAGE,
            LightStorage::Uniform { .. } => wgpu::BufferUsages::COPY_DST,
        };
        self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("ltc shadow bvh"),
            contents: bytemuck::cast_slice(words),
            usage,
        })
    }

    /// Re-prefilters every textured light of `scene` from its current source texels (what
    /// [`Renderer::update_light_texture`] does for one). With `gpu_timing`, waits and returns
    /// the compute pass's GPU time in ms (`None` without timestamp queries).
    ///
    /// # Errors
    /// [`RenderError::Poll`] or [`RenderError::Map`] if the timing readback fails;
    /// [`RenderError::Wgpu`].
    pub fn prefilter_light_textures(&self, scene: &GpuScene, gpu_timing: bool) -> Result<Option<f64>, RenderError> {
        if scene.lighting.textured_lights().is_empty() {
            return Ok(None);
        }
        let timer = if gpu_timing {
            self.prefilter_timer.get_or_init(|| GpuTimer::new(&self.device, &self.queue)).as_ref()
        } else {
            None
        };
        scene.lighting.prefilter_all(&self.queue, timer)?;
        timer.map(|t| t.read_pass_ms(&self.device, 0)).transpose()
    }

    /// Dynamic textures: replaces the texels of textured light `light` (an index into
    /// [`Scene::lights`]; same size as its [`crate::LightImage`], linear RGB, row 0 at v = 0)
    /// and prefilters them on the GPU; the next frame shows them
    /// ([`crate::LtcLighting::set_light_texels`]).
    ///
    /// # Errors
    /// [`RenderError::Settings`] if the light is not textured or the texel count differs;
    /// [`RenderError::Scene`] for NaN, infinite or negative texels.
    pub fn update_light_texture(&self, scene: &GpuScene, light: usize, texels: &[Vec3]) -> Result<(), RenderError> {
        scene.lighting.set_light_texels(&self.queue, light, texels)
    }

    fn check_target_size(&self, size: (u32, u32), lights: usize) -> Result<(), RenderError> {
        use crate::error::check_limit;
        let limits = self.device.limits();
        let max = u64::from(limits.max_texture_dimension_2d);
        check_limit("render target width", u64::from(size.0), max, "max_texture_dimension_2d")?;
        check_limit("render target height", u64::from(size.1), max, "max_texture_dimension_2d")?;
        if self.pipelines.storage != LightStorage::Storage {
            return Ok(()); // no tile lists on uniform-array devices
        }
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

    /// Denoised shadows' targets for `size` and `slots` in the current targets (made by
    /// `ensure_targets` first).
    fn ensure_shadow_targets(&self, size: (u32, u32), slots: u32) -> Result<(), RenderError> {
        use crate::error::check_limit;
        use crate::passes::ShadowTargets;
        let mut t = self.targets.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        let targets = t.as_mut().ok_or(RenderError::Internal("render targets missing before the shadow targets"))?;
        if targets.shadow.as_ref().is_some_and(|s| s.slots == slots) {
            return Ok(());
        }
        let bytes = ShadowTargets::sum_bytes(size, slots);
        let limits = self.device.limits();
        let what = "denoised shadows' sums (bytes: pixels × (shadowed lights + 1) × 16)";
        check_limit(what, bytes, limits.max_storage_buffer_binding_size, "max_storage_buffer_binding_size")?;
        check_limit(what, bytes, limits.max_buffer_size, "max_buffer_size")?;
        let shadow = crate::error::captured(&self.device, "creating the shadow targets", || {
            ShadowTargets::new(&self.device, size, slots)
        })?;
        targets.shadow = Some(shadow);
        Ok(())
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
            Targets::new(&self.device, size, hdr_format, capacity, self.pipelines.storage)
        })?;
        *t = Some(targets);
        Ok(())
    }

    /// Renders `scene` into `target` (a view of mip 0 of a 2D texture; its size and format
    /// are the texture's). The HDR image is exposed, tone mapped and written: 8-bit sRGB
    /// formats are encoded by the hardware, 8-bit unorm formats by the shader, float formats
    /// receive the tone-mapped linear value ([`crate::Tonemap::None`] keeps radiance × 2^EV).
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
        if let Some(s) = settings.shadows {
            if s.samples_per_pixel == 0 {
                return Err(RenderError::Settings("shadow samples per pixel must be at least 1".into()));
            }
            if !scene.shadows_prepared {
                return Err(RenderError::Settings(
                    "RenderSettings::shadows needs the scene's BVH: call Renderer::prepare_shadows first".into(),
                ));
            }
            if s.denoise > crate::Shadows::MAX_DENOISE {
                return Err(RenderError::Settings(format!(
                    "{} denoiser iterations (at most {})",
                    s.denoise,
                    crate::Shadows::MAX_DENOISE
                )));
            }
        }
        let key = self.key(scene, settings);
        let tiled = key.contains(PipelineKey::TILED);
        let denoised = key.contains(PipelineKey::SHADOWS_DENOISED);
        if denoised && self.pipelines.cull.is_none() {
            return Err(RenderError::Unsupported {
                what: "compute shaders (denoised or accumulated shadows: Shadows::uses_estimate_pass)".into(),
                backend: format!("{:?}", self.device.adapter_info().backend),
            });
        }
        let cull_pipeline = match (&self.pipelines.cull, tiled) {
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
        if denoised {
            self.ensure_shadow_targets(size, scene.shadow_slots)?;
        }
        // Every pipeline the frame uses, made (or found) before recording.
        let mut pipelines = HashMap::new();
        for d in &scene.draws {
            if scene.meshes[d.mesh].index_count == 0 {
                continue;
            }
            if tiled && let std::collections::hash_map::Entry::Vacant(e) = pipelines.entry((d.double_sided, true)) {
                e.insert(self.pipelines.depth_pipeline(d.double_sided)?);
            }
            if let std::collections::hash_map::Entry::Vacant(e) = pipelines.entry((d.double_sided, false)) {
                e.insert(self.pipelines.scene_pipeline(
                    key,
                    settings.debug_view.id(),
                    d.double_sided,
                    settings.hdr_format,
                )?);
            }
        }
        let light_pipeline = if settings.show_lights && scene.visible_light_count > 0 {
            Some(self.pipelines.light_pipeline(settings.hdr_format)?)
        } else {
            None
        };
        let tonemap_pipeline = self.pipelines.tonemap_pipeline(format, settings.tonemap)?;
        let shadow_pipelines = if denoised {
            use crate::pipelines::ComputeId;
            let mut gbuffer = HashMap::new();
            for d in scene.draws.iter().filter(|d| scene.meshes[d.mesh].index_count > 0) {
                if let std::collections::hash_map::Entry::Vacant(e) = gbuffer.entry((d.double_sided, false)) {
                    e.insert(self.pipelines.gbuffer_pipeline(d.double_sided)?);
                }
            }
            let estimate = self.pipelines.shadow_compute(ComputeId::ShadowEstimate {
                disney: key.contains(PipelineKey::DISNEY_DIFFUSE),
                shapes: key.intersects(PipelineKey::SHAPES),
            })?;
            let denoise = self.pipelines.shadow_compute(ComputeId::Denoise)?;
            let s = settings.shadows.unwrap_or_default();
            let camera = settings.camera.unwrap_or(scene.camera);
            let history = crate::passes::HistoryKey {
                scene: scene.generation,
                view_proj: camera.view_proj(size.0 as f32 / size.1 as f32).to_cols_array(),
                key,
                samples: s.samples_per_pixel,
                seed: s.seed,
                accumulate: s.accumulate,
            };
            let run = self.with_shadow_targets(|st| st.next_frame(history, s.denoise))?;
            Some((gbuffer, estimate, denoise, s.denoise, run))
        } else {
            None
        };
        let shadow_frames = match (&shadow_pipelines, settings.shadows) {
            (Some(p), _) => p.4.frames,
            (None, Some(_)) if key.contains(PipelineKey::SHADOWS) => 1,
            _ => 0,
        };
        let recorded = crate::error::captured(&self.device, "recording the frame", || {
            self.record_frame(
                scene,
                target,
                size,
                settings,
                cull_pipeline,
                &pipelines,
                light_pipeline.as_ref(),
                &tonemap_pipeline,
                shadow_pipelines.as_ref(),
            )
        });
        let (timing, shadow_timed) = match recorded {
            Ok(Ok(t)) => t,
            Ok(Err(e)) | Err(e) => {
                if denoised {
                    // The history may hold half a frame: the next frame starts a new run.
                    self.with_shadow_targets(crate::passes::ShadowTargets::forget)?;
                }
                return Err(e);
            }
        };
        let cpu_ms = start.elapsed().as_secs_f64() * 1e3;
        let gpu = match timing {
            Some(t) => Some(t.read(&self.device, tiled, shadow_timed)?),
            None => None,
        };
        Ok(FrameStats {
            key,
            draws: scene.draws.len(),
            lights: scene.light_count,
            mean_lights_per_draw: scene.mean_lights_per_draw,
            gpu,
            cpu_ms,
            shadow_frames,
        })
    }

    /// Starts temporal accumulation of shadows ([`crate::Shadows::accumulate`]) again at the next
    /// frame, as a change of the scene or the camera would. For what the renderer cannot see
    /// change: e.g. a light texture rewritten in place is not a reason (the shadows ignore
    /// textures), but geometry edited behind the renderer's back would be.
    pub fn reset_shadow_history(&self) {
        let mut t = self.targets.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some(st) = t.as_mut().and_then(|t| t.shadow.as_mut()) {
            st.forget();
        }
    }

    /// Runs `f` on the current shadow targets (made by `ensure_shadow_targets` first).
    fn with_shadow_targets<R>(&self, f: impl FnOnce(&mut crate::passes::ShadowTargets) -> R) -> Result<R, RenderError> {
        let mut t = self.targets.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        let st = t
            .as_mut()
            .and_then(|t| t.shadow.as_mut())
            .ok_or(RenderError::Internal("shadow targets missing after ensure_shadow_targets"))?;
        Ok(f(st))
    }

    /// Writes the frame's uniforms and records its passes ([`crate::passes`]) into one encoder,
    /// then submits it.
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
        shadow: Option<&ShadowPipelines>,
    ) -> Result<(Option<&GpuTimer>, bool), RenderError> {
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
            shadow_samples: settings.shadows.map_or(0, |s| s.samples_per_pixel),
            shadow_seed: settings.shadows.map_or(0, |s| s.seed.wrapping_add(shadow.map_or(0, |p| p.4.history))),
            shadow_history: shadow.map_or(0, |p| p.4.history),
            _pad: [0; 3],
        };
        self.queue.write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(&frame));
        let post = GpuPost { exposure: exposure_scale(settings.exposure_ev), _pad: [0.0; 3] };
        self.queue.write_buffer(&self.post_buffer, 0, bytemuck::bytes_of(&post));

        let timer = if settings.gpu_timing { self.timer.as_ref() } else { None };
        let layouts = &self.pipelines.layouts;
        // The shading pass reads the denoiser's last output (the estimate pass writes sums[0], the
        // iterations alternate).
        let sums = match (shadow, targets.shadow.as_ref()) {
            (Some(s), Some(st)) => st.result(s.3),
            _ => &targets.no_sums,
        };
        let storage = self.pipelines.storage;
        let f = Frame::new(&self.device, layouts, scene, targets, &self.frame_buffer, timer, storage, sums);
        let mut enc = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("ltc frame") });
        let mut shadow_timed = false;
        if let Some((gbuffer, estimate, denoise, iterations, run)) = shadow {
            let frame_buffer = &self.frame_buffer;
            shadow_timed = crate::passes::shadow_passes(
                &mut enc,
                &self.device,
                &f,
                layouts,
                frame_buffer,
                storage,
                gbuffer,
                estimate,
                denoise,
                *iterations,
                *run,
            );
        }
        if let Some(cull_pipeline) = cull_pipeline {
            crate::passes::depth_prepass(&mut enc, &f, pipelines);
            crate::passes::cull_pass(&mut enc, &self.device, &f, layouts, cull_pipeline, &self.frame_buffer);
        }
        crate::passes::shading_pass(
            &mut enc,
            &f,
            pipelines,
            light_pipeline,
            settings.background,
            cull_pipeline.is_some(),
        );
        crate::passes::tonemap_pass(
            &mut enc,
            &self.device,
            layouts,
            targets,
            target,
            tonemap_pipeline,
            &self.post_buffer,
            timer,
        );
        if let Some(t) = timer {
            t.resolve(&mut enc);
        }
        self.queue.submit([enc.finish()]);
        Ok((timer, shadow_timed))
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
