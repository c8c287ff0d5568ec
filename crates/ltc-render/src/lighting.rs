//! [`LtcLighting`]: ltc's area lights as a layer inside someone else's wgpu renderer.
//!
//! The layer owns what the shading functions read — the LTC tables, a light buffer, the
//! prefiltered light-texture pyramids and a small parameter uniform — in one bind group whose
//! layout is [`ltc_wgsl::LIGHTING_BINDINGS`]. The engine puts that group at whatever index its
//! pipeline has free, composes [`LtcLighting::wgsl`]`(index)` into its own shader and calls
//! `ltc_shade_lights(position, normal, view, material)` from its own fragment shader, in its own
//! render pass: the layer records nothing into the engine's encoder and submits nothing except
//! the light-texture prefilter (a compute pass of its own, only when textured lights change).
//!
//! ```no_run
//! use glam::Vec3;
//! use ltc_core::{Polygon, PolygonLight};
//! use ltc_render::{AreaLight, LtcLighting};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! # let gpu = ltc_render::GpuContext::new_headless()?;
//! # let (device, queue) = (&gpu.device, &gpu.queue);
//! let mut lighting = LtcLighting::new(device, queue, ltc_core::defaults::ggx(), None)?;
//! let panel = Polygon::rectangle(Vec3::new(0.0, 2.0, 0.0), Vec3::Z * 0.5, Vec3::X * 0.8);
//! lighting.update_lights(queue, &[AreaLight::new(PolygonLight { polygon: panel, radiance: Vec3::splat(6.0), two_sided: false })], &[])?;
//! // Your pipeline: group 2 is ltc's.
//! let shader = format!("{}\n{}", lighting.shader_source(2), "/* your vertex + fragment code calling ltc_shade_lights */");
//! # let _ = shader;
//! let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
//!     label: None,
//!     bind_group_layouts: &[None, None, Some(lighting.bind_group_layout())],
//!     immediate_size: 0,
//! });
//! # let _ = layout;
//! // In your render pass: pass.set_bind_group(2, lighting.bind_group(), &[]);
//! # Ok(()) }
//! ```
//!
//! Moving lights is [`LtcLighting::update_lights`] again: O(lights) bytes written, no scene
//! upload; the light buffer grows by doubling when needed (which replaces the bind group: take
//! [`LtcLighting::bind_group`] after updating).

use crate::error::{RenderError, captured};
use crate::gpu::{GpuLight, LIGHT_HIDDEN, LIGHT_TEXTURED};
use crate::light_texture::{
    Atlas, GpuLightTexture, Prefilter, PrefilterJob, PrefilterPlan, PrefilterResources, source_bytes,
};
use crate::scene::{AreaLight, LightImage};
use crate::shaders::LightStorage;
use crate::tables::TablePlanes;
use crate::timing::GpuTimer;
use bytemuck::{Pod, Zeroable};
use glam::{Vec2, Vec3};
use ltc_core::{EdgeMode, HorizonMode, LtcTable};
use ltc_wgsl::{LIGHTING_BINDINGS, LIGHTING_UNIFORM_BINDINGS, Slot};
use std::sync::{Arc, OnceLock};
use wgpu::util::DeviceExt;

/// How the layer shades (the defaults are [`crate::RenderSettings`]' defaults).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LightingOptions {
    /// Horizon handling.
    pub horizon: HorizonMode,
    /// Edge integral.
    pub edge: EdgeMode,
    /// Diffuse through the Disney-diffuse table given to [`LtcLighting::new`] (else Lambert).
    pub disney_diffuse: bool,
}

impl Default for LightingOptions {
    fn default() -> Self {
        Self { horizon: HorizonMode::Clip, edge: EdgeMode::Polynomial, disney_diffuse: false }
    }
}

/// The layer's parameters. WGSL twin: `LtcLightingParams` in ltc-wgsl's `lighting.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Pod, Zeroable)]
pub struct GpuLightingParams {
    /// Lights to shade.
    pub light_count: u32,
    /// `LTC_HORIZON_*` (ltc_core::HorizonMode's order).
    pub horizon: u32,
    /// `LTC_EDGE_*` (ltc_core::EdgeMode's order).
    pub edge: u32,
    /// 1: Disney diffuse.
    pub disney: u32,
}

/// What a textured light's pyramid was built from: rebuilt when this changes
/// ([`PyramidKey::same_pyramid`]).
#[derive(Clone, Debug)]
struct PyramidKey {
    light: usize,
    image: usize,
    size: (u32, u32),
    /// The light's polygon in its texture's uv space (the prefilter's mask): unchanged when the
    /// light and its frame move together.
    uv: Vec<Vec2>,
}

impl PyramidKey {
    /// Whether `other` gives the same pyramid: same light, image and size, and the polygon in uv
    /// space within 1e-5 — a light moved with its frame maps to the same uv up to f32 rounding
    /// (`(v + d) − (o + d)` ≠ `v − o` in the last bits), far below a texel of the mask (≥ 1/8192).
    fn same_pyramid(&self, other: &Self) -> bool {
        self.light == other.light
            && self.image == other.image
            && self.size == other.size
            && self.uv.len() == other.uv.len()
            && self.uv.iter().zip(&other.uv).all(|(a, b)| (*a - *b).abs().max_element() <= 1e-5)
    }
}

/// Resources of the textured lights: descriptors, pyramids (in the storage buffer and in the
/// atlas), what they were built from, and the prefilter jobs that rebuild them from their source
/// texels (kept: new texels are one write and one compute pass, [`LtcLighting::set_light_texels`]).
struct Pyramids {
    keys: Vec<PyramidKey>,
    plans: Vec<PrefilterPlan>,
    descriptors: wgpu::Buffer,
    texels: wgpu::Buffer,
    /// Where each pyramid's levels lie in `atlas`.
    layout: Atlas,
    /// The atlas (storage-buffer devices only: the uniform flavour has no textured lights).
    atlas: Option<AtlasTexture>,
    /// Per key: its source texels (COPY_DST), its source texel count and its prefilter job.
    sources: Vec<(wgpu::Buffer, usize)>,
    jobs: Vec<PrefilterJob>,
}

/// The light atlas's texture, the view the group binds and its sampler.
struct AtlasTexture {
    _texture: wgpu::Texture,
    view: wgpu::TextureView,
    sampler: wgpu::Sampler,
}

impl AtlasTexture {
    fn new(device: &wgpu::Device, layout: &Atlas) -> Self {
        let texture = layout.create_texture(device);
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        Self { _texture: texture, view, sampler: crate::light_texture::atlas_sampler(device) }
    }
}

/// ltc's area lights for an engine's own pipeline (see the [module docs](self)).
pub struct LtcLighting {
    device: wgpu::Device,
    layout: wgpu::BindGroupLayout,
    planes: TablePlanes,
    lights: wgpu::Buffer,
    capacity: usize,
    /// Storage buffers, or a fixed uniform array on WebGL2-class devices.
    storage: LightStorage,
    light_count: usize,
    packed: Vec<GpuLight>,
    params: wgpu::Buffer,
    /// What `params` holds.
    written_params: Option<GpuLightingParams>,
    options: LightingOptions,
    pyramids: Pyramids,
    /// Built at the first textured light; shared by the layers of one [`crate::Renderer`].
    prefilter: Arc<OnceLock<Prefilter>>,
    bind_group: wgpu::BindGroup,
}

impl std::fmt::Debug for LtcLighting {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LtcLighting")
            .field("light_count", &self.light_count)
            .field("capacity", &self.capacity)
            .field("storage", &self.storage)
            .field("textured_lights", &self.pyramids.keys.len())
            .field("options", &self.options)
            .finish_non_exhaustive()
    }
}

const LIGHT_SIZE: usize = std::mem::size_of::<GpuLight>();

impl LtcLighting {
    /// The layer with `ggx` (and, if given, a Disney-diffuse table) and no lights.
    ///
    /// # Errors
    /// [`RenderError::Wgpu`] if the device refuses a resource.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        ggx: &LtcTable,
        diffuse: Option<&LtcTable>,
    ) -> Result<Self, RenderError> {
        // Fragment-stage storage buffers of the storage flavour: light textures, texels, lights.
        let storage = LightStorage::for_limits(&device.limits(), 3).ok_or_else(|| RenderError::Unsupported {
            what: "storage buffers or uniform buffers large enough for one light (320 bytes)".into(),
            backend: format!("{:?}", device.adapter_info().backend),
        })?;
        captured(device, "creating the LtcLighting layer", || {
            let layout = Self::create_layout(device, storage);
            let planes = TablePlanes::upload(device, queue, ggx, diffuse);
            Self::from_parts(device, layout, planes, Arc::default(), storage)
        })
    }

    /// The bindings of a layer with `storage`: [`LIGHTING_BINDINGS`], or
    /// [`LIGHTING_UNIFORM_BINDINGS`] on devices without storage buffers.
    #[must_use]
    pub fn bindings(storage: LightStorage) -> &'static [ltc_wgsl::Binding] {
        match storage {
            LightStorage::Storage => &LIGHTING_BINDINGS,
            LightStorage::Uniform { .. } => &LIGHTING_UNIFORM_BINDINGS,
        }
    }

    /// The layout every layer's group has ([`Self::bindings`] from binding 0, visible to the
    /// vertex, fragment and compute stages).
    pub(crate) fn create_layout(device: &wgpu::Device, storage: LightStorage) -> wgpu::BindGroupLayout {
        let visibility = wgpu::ShaderStages::VERTEX_FRAGMENT | wgpu::ShaderStages::COMPUTE;
        device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("ltc lighting"),
            entries: &crate::bindings::layout_entries(Self::bindings(storage), Slot::new(0, 0), visibility),
        })
    }

    /// A layer with no lights on `layout` (from [`Self::create_layout`] with the same `storage`)
    /// and uploaded `planes`, sharing `prefilter`: how a [`crate::Renderer`] makes one layer per
    /// prepared scene on one set of tables and pipelines.
    pub(crate) fn from_parts(
        device: &wgpu::Device,
        layout: wgpu::BindGroupLayout,
        planes: TablePlanes,
        prefilter: Arc<OnceLock<Prefilter>>,
        storage: LightStorage,
    ) -> Self {
        let capacity = match storage {
            LightStorage::Storage => 4,
            LightStorage::Uniform { lights, .. } => lights as usize,
        };
        let lights = light_buffer(device, capacity, storage);
        let params = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("ltc lighting params"),
            contents: bytemuck::bytes_of(&GpuLightingParams::zeroed()),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        });
        let pyramids = empty_pyramids(device, storage);
        let bind_group = bind_group(device, &layout, &planes, &lights, &params, &pyramids, storage);
        Self {
            device: device.clone(),
            layout,
            planes,
            lights,
            capacity,
            storage,
            light_count: 0,
            packed: Vec::new(),
            params,
            written_params: Some(GpuLightingParams::zeroed()),
            options: LightingOptions::default(),
            pyramids,
            prefilter,
            bind_group,
        }
    }

    /// The WGSL the engine composes before its own code: the LTC library, the textured-light
    /// library and `ltc_shade_lights`, with the layer's bindings in `group`
    /// ([`ltc_wgsl::lighting_source`]).
    #[must_use]
    pub fn wgsl(group: u32) -> String {
        ltc_wgsl::lighting_source(group)
    }

    /// [`Self::wgsl`] for this layer's [`Self::light_storage`]: on a WebGL2-class device, the
    /// uniform flavour ([`ltc_wgsl::lighting_uniform_source`]), the same functions.
    #[must_use]
    pub fn shader_source(&self, group: u32) -> String {
        match self.storage {
            LightStorage::Storage => ltc_wgsl::lighting_source(group),
            LightStorage::Uniform { lights, .. } => ltc_wgsl::lighting_uniform_source(group, lights),
        }
    }

    /// How the lights reach the shaders on this device.
    #[must_use]
    pub fn light_storage(&self) -> LightStorage {
        self.storage
    }

    /// The layout of the layer's group (any group index: bindings 0..=10; 0..=6 on devices
    /// without storage buffers).
    #[must_use]
    pub fn bind_group_layout(&self) -> &wgpu::BindGroupLayout {
        &self.layout
    }

    /// The layer's group. Replaced by [`Self::update_lights`] when the buffers grow and by
    /// [`Self::set_tables`]: take it after those calls.
    #[must_use]
    pub fn bind_group(&self) -> &wgpu::BindGroup {
        &self.bind_group
    }

    /// Lights shaded.
    #[must_use]
    pub fn light_count(&self) -> usize {
        self.light_count
    }

    /// The tables in use.
    #[must_use]
    pub fn tables(&self) -> &TablePlanes {
        &self.planes
    }

    /// The light buffer ([`GpuLight`]s, [`Self::light_count`] of them in use).
    #[must_use]
    pub fn light_buffer(&self) -> &wgpu::Buffer {
        &self.lights
    }

    /// Indices (into the lights given to [`Self::update_lights`]) of the textured lights, in the
    /// order of their pyramids.
    #[must_use]
    pub fn textured_lights(&self) -> Vec<usize> {
        self.pyramids.keys.iter().map(|k| k.light).collect()
    }

    /// The options in use.
    #[must_use]
    pub fn options(&self) -> LightingOptions {
        self.options
    }

    /// Sets horizon, edge and diffuse model (one uniform write).
    pub fn set_options(&mut self, queue: &wgpu::Queue, options: LightingOptions) {
        self.options = options;
        self.write_params(queue);
    }

    /// Replaces the tables (a new bind group).
    ///
    /// # Errors
    /// [`RenderError::Wgpu`] if the device refuses a resource.
    pub fn set_tables(
        &mut self,
        queue: &wgpu::Queue,
        ggx: &LtcTable,
        diffuse: Option<&LtcTable>,
    ) -> Result<(), RenderError> {
        let device = self.device.clone();
        captured(&device, "LtcLighting::set_tables", || {
            self.planes = TablePlanes::upload(&device, queue, ggx, diffuse);
            self.rebind();
            self.write_params(queue); // Disney diffuse needs a diffuse table
        })
    }

    /// Sets the lights: packs them (320 bytes each) into the light buffer, growing it when
    /// needed, and rebuilds a textured light's pyramid only when its image, its size or its
    /// polygon in texture space changed — a light moved with its texture frame keeps its pyramid
    /// (only its 256-byte descriptor is rewritten). `images` are the lights' textures
    /// ([`AreaLight::texture`] indexes them). Call [`Self::update_light_texture`] when an
    /// image's texels change.
    ///
    /// # Errors
    /// [`RenderError::Scene`] for a light or image the scene checks would refuse,
    /// [`RenderError::Unsupported`] for textured lights on a device without compute shaders,
    /// [`RenderError::Wgpu`] if the device refuses a resource.
    pub fn update_lights(
        &mut self,
        queue: &wgpu::Queue,
        lights: &[AreaLight],
        images: &[LightImage],
    ) -> Result<(), RenderError> {
        crate::scene::validate_lights("LtcLighting", lights, images.len())?;
        if let LightStorage::Uniform { lights: max, .. } = self.storage {
            crate::error::check_limit(
                "area lights (a uniform array on this device)",
                lights.len() as u64,
                u64::from(max),
                "max_uniform_buffer_binding_size / 320",
            )?;
            if lights.iter().any(|l| l.texture.is_some()) {
                return Err(RenderError::Unsupported {
                    what: "storage buffers (textured lights read prefiltered pyramids from them)".into(),
                    backend: format!("{:?}", self.device.adapter_info().backend),
                });
            }
        }
        let device = self.device.clone();
        captured(&device, "LtcLighting::update_lights", || -> Result<(), RenderError> {
            self.packed.clear();
            self.packed.extend(lights.iter().map(|l| {
                let mut g = GpuLight::for_area(l);
                if !l.visible {
                    g.flags |= LIGHT_HIDDEN; // not drawn by ltc-render's light pass; still lights
                }
                g
            }));
            let keys: Vec<PyramidKey> = lights
                .iter()
                .enumerate()
                .filter_map(|(i, l)| {
                    let t = l.texture.as_ref()?;
                    let im = &images[t.image];
                    let uv = l.light.polygon.vertices().iter().map(|v| t.frame.uv(*v)).collect();
                    Some(PyramidKey { light: i, image: t.image, size: (im.width, im.height), uv })
                })
                .collect();
            let same = keys.len() == self.pyramids.keys.len()
                && keys.iter().zip(&self.pyramids.keys).all(|(a, b)| a.same_pyramid(b));
            if !same {
                crate::scene::validate_images("LtcLighting", images)?;
                self.build_pyramids(queue, lights, images, keys)?;
            }
            // Descriptors follow the lights' current frames; indices follow the key order.
            let mut descriptors = Vec::with_capacity(self.pyramids.keys.len());
            for (k, (key, plan)) in self.pyramids.keys.iter().zip(&self.pyramids.plans).enumerate() {
                // Keys are made from textured lights only.
                let Some(t) = &lights[key.light].texture else { continue };
                descriptors.push(plan.descriptor(&t.frame, &self.pyramids.layout, k));
                self.packed[key.light].flags |= LIGHT_TEXTURED;
                self.packed[key.light].texture = k as u32;
            }
            if !descriptors.is_empty() {
                queue.write_buffer(&self.pyramids.descriptors, 0, bytemuck::cast_slice(&descriptors));
            }
            if lights.len() > self.capacity {
                self.capacity = lights.len().next_power_of_two();
                self.lights = light_buffer(&device, self.capacity, self.storage);
                self.rebind();
            }
            if !self.packed.is_empty() {
                queue.write_buffer(&self.lights, 0, bytemuck::cast_slice(&self.packed));
            }
            self.light_count = lights.len();
            self.write_params(queue);
            Ok(())
        })?
    }

    /// Re-prefilters the pyramids of the lights that use `images[image]` (new texels: video,
    /// an animated screen). `lights` and `images` as given to [`Self::update_lights`].
    ///
    /// # Errors
    /// As [`Self::update_lights`].
    pub fn update_light_texture(
        &mut self,
        queue: &wgpu::Queue,
        lights: &[AreaLight],
        images: &[LightImage],
        image: usize,
    ) -> Result<(), RenderError> {
        if self.pyramids.keys.iter().any(|k| k.image == image) {
            self.pyramids.keys.clear(); // forces the rebuild
        }
        self.update_lights(queue, lights, images)
    }

    /// Dynamic textures: replaces the source texels of textured light `light` (an index into
    /// the lights given to [`Self::update_lights`]; as many texels as its image, linear RGB, row
    /// 0 at v = 0) and prefilters them on the GPU (one write and one compute pass; the next frame
    /// shows them). Cheap enough per frame (docs/BENCHMARKS.md, "Textured lights").
    ///
    /// # Errors
    /// [`RenderError::Settings`] if the light is not textured or the texel count differs;
    /// [`RenderError::Scene`] for NaN, infinite or negative texels; [`RenderError::Wgpu`].
    pub fn set_light_texels(&self, queue: &wgpu::Queue, light: usize, texels: &[Vec3]) -> Result<(), RenderError> {
        let k = self
            .pyramids
            .keys
            .iter()
            .position(|k| k.light == light)
            .ok_or_else(|| RenderError::Settings(format!("light {light} is not textured")))?;
        let (source, count) = &self.pyramids.sources[k];
        if texels.len() != *count {
            return Err(RenderError::Settings(format!(
                "light {light}: {} texels given, its texture has {count}",
                texels.len()
            )));
        }
        if let Some(index) = texels.iter().position(|v| !v.is_finite() || v.min_element() < 0.0) {
            return Err(crate::SceneError::LightTexture {
                path: format!("<light {light} update>").into(),
                source: crate::LightImageError::Texel { index, value: texels[index] }.into(),
            }
            .into());
        }
        check_atlas_range(&self.device, texels)?;
        queue.write_buffer(source, 0, &source_bytes(texels));
        captured(&self.device, "prefiltering a light texture", || self.record_prefilter(queue, &[k], None))
    }

    /// Prefilters every textured light again from its current source texels; with `timer`, the
    /// compute pass writes its timestamps there (slot 0) and resolves them.
    pub(crate) fn prefilter_all(&self, queue: &wgpu::Queue, timer: Option<&GpuTimer>) -> Result<(), RenderError> {
        let all: Vec<usize> = (0..self.pyramids.jobs.len()).collect();
        captured(&self.device, "prefiltering light textures", || self.record_prefilter(queue, &all, timer))
    }

    /// One compute pass running the prefilter jobs `keys`, submitted.
    fn record_prefilter(&self, queue: &wgpu::Queue, keys: &[usize], timer: Option<&GpuTimer>) {
        let Some(prefilter) = self.prefilter.get() else { return };
        let mut enc = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("ltc lighting prefilter") });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("ltc lighting prefilter"),
                timestamp_writes: timer.map(|t| t.compute_writes(0)),
            });
            for k in keys {
                prefilter.encode(&mut pass, &self.pyramids.jobs[*k]);
            }
        }
        if let Some(t) = timer {
            t.resolve(&mut enc);
        }
        queue.submit([enc.finish()]);
    }

    /// Test support: binds `textures` and pyramid `texels` made elsewhere (the CPU's pyramids,
    /// for the textured-light conformance kernel) in place of the layer's own; forgets its
    /// textured lights (the next [`Self::update_lights`] with textured lights rebuilds them).
    ///
    /// # Errors
    /// [`RenderError::Wgpu`] if the device refuses a buffer.
    #[cfg(feature = "testing")]
    pub fn set_raw_pyramids(
        &mut self,
        queue: &wgpu::Queue,
        textures: &[GpuLightTexture],
        texels: &[[f32; 4]],
    ) -> Result<(), RenderError> {
        let device = self.device.clone();
        captured(&device, "LtcLighting::set_raw_pyramids", || -> Result<(), RenderError> {
            let buf = |label: &str, bytes: &[u8]| {
                device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some(label),
                    contents: bytes,
                    usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                })
            };
            let mut pyramids = empty_pyramids(&device, self.storage);
            if !texels.is_empty() {
                pyramids.texels = buf("ltc raw light texels", bytemuck::cast_slice(texels));
            }
            if !textures.is_empty() && self.storage == LightStorage::Storage {
                // The atlas from these pyramids' levels, packed on the GPU.
                let sizes: Vec<Vec<(u32, u32)>> = textures
                    .iter()
                    .map(|t| t.levels[..t.level_count as usize].iter().map(|l| (l[1], l[2])).collect())
                    .collect();
                let layout = Atlas::pack(&sizes, device.limits().max_texture_dimension_2d)?;
                let atlas = AtlasTexture::new(&device, &layout);
                let prefilter = self.prefilter.get_or_init(|| Prefilter::new(&device));
                let mut placed = textures.to_vec();
                let mut jobs = Vec::new();
                for (k, t) in placed.iter_mut().enumerate() {
                    t.atlas_texel = layout.texel();
                    for (l, (x, y)) in t.levels.iter_mut().zip(&layout.corners[k]) {
                        l[3] = x | y << 16;
                    }
                    let levels = t.levels[..t.level_count as usize].iter().map(|l| (l[0], l[1], l[2])).collect();
                    jobs.push(prefilter.pack_job(&device, levels, &layout.corners[k], &pyramids.texels, &atlas.view));
                }
                pyramids.descriptors = buf("ltc raw light textures", bytemuck::cast_slice(&placed));
                pyramids.layout = layout;
                pyramids.atlas = Some(atlas);
                pyramids.jobs = jobs;
            }
            self.pyramids = pyramids;
            let all: Vec<usize> = (0..self.pyramids.jobs.len()).collect();
            self.record_prefilter(queue, &all, None);
            self.pyramids.jobs.clear();
            self.rebind();
            Ok(())
        })?
    }

    /// Writes the parameter uniform when it changed (a light move keeps it: no write).
    fn write_params(&mut self, queue: &wgpu::Queue) {
        let o = self.options;
        let params = GpuLightingParams {
            light_count: self.light_count as u32,
            horizon: match o.horizon {
                HorizonMode::Clip => 0,
                HorizonMode::Sphere => 1,
                HorizonMode::SphereTable => 2,
            },
            edge: match o.edge {
                EdgeMode::Polynomial => 0,
                EdgeMode::Exact => 1,
                EdgeMode::Fast => 2,
            },
            disney: u32::from(o.disney_diffuse && self.planes.has_diffuse),
        };
        if self.written_params != Some(params) {
            queue.write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
            self.written_params = Some(params);
        }
    }

    fn rebind(&mut self) {
        self.bind_group = bind_group(
            &self.device,
            &self.layout,
            &self.planes,
            &self.lights,
            &self.params,
            &self.pyramids,
            self.storage,
        );
    }

    /// New pyramids for `keys`: one buffer for all, prefiltered on the GPU (one compute pass).
    fn build_pyramids(
        &mut self,
        queue: &wgpu::Queue,
        lights: &[AreaLight],
        images: &[LightImage],
        keys: Vec<PyramidKey>,
    ) -> Result<(), RenderError> {
        let device = &self.device;
        if keys.is_empty() {
            self.pyramids = empty_pyramids(device, self.storage);
            self.rebind();
            return Ok(());
        }
        if !crate::culling::has_compute(&device.limits()) {
            return Err(RenderError::Unsupported {
                what: "compute shaders (the light-texture prefilter)".into(),
                backend: format!("{:?}", device.adapter_info().backend),
            });
        }
        for k in &keys {
            check_atlas_range(device, &images[k.image].texels)?;
        }
        let mut plans = Vec::with_capacity(keys.len());
        let mut total = 0usize;
        for k in &keys {
            let plan = PrefilterPlan::new(k.size.0, k.size.1, total as u32);
            total += plan.pyramid_texels();
            plans.push(plan);
        }
        let sizes: Vec<Vec<(u32, u32)>> = plans.iter().map(PrefilterPlan::level_sizes).collect();
        let layout = Atlas::pack(&sizes, device.limits().max_texture_dimension_2d)?;
        for (plan, corners) in plans.iter_mut().zip(&layout.corners) {
            plan.push_pack(corners);
        }
        let atlas = AtlasTexture::new(device, &layout);
        crate::error::check_limit(
            "light-texture pyramid bytes",
            (total * 16) as u64,
            device.limits().max_storage_buffer_binding_size,
            "max_storage_buffer_binding_size",
        )?;
        let texels = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("ltc lighting pyramids"),
            size: (total * 16) as u64,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        let descriptors = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("ltc lighting light textures"),
            size: (keys.len() * std::mem::size_of::<GpuLightTexture>()) as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let work_texels = plans.iter().map(|p| p.work_texels).max().unwrap_or(1);
        let work = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("ltc lighting prefilter work"),
            size: (work_texels * 16) as u64,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        let prefilter = self.prefilter.get_or_init(|| Prefilter::new(device));
        let mut jobs = Vec::with_capacity(keys.len());
        let mut sources = Vec::with_capacity(keys.len());
        for (k, plan) in keys.iter().zip(&plans) {
            let im = &images[k.image];
            let light = &lights[k.light];
            let Some(t) = &light.texture else { continue };
            // The light's own polygon in texture space: texels outside it never leak in.
            let mask =
                ltc_core::texture::polygon_mask(&light.light.polygon, &t.frame, im.width as usize, im.height as usize);
            let source = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("ltc lighting texture source"),
                contents: &source_bytes(&im.texels),
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            });
            let mask = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("ltc lighting texture mask"),
                contents: bytemuck::cast_slice(&mask),
                usage: wgpu::BufferUsages::STORAGE,
            });
            // The job's bind group keeps the mask and work buffers alive.
            let io =
                PrefilterResources { source: &source, mask: &mask, work: &work, pyramid: &texels, atlas: &atlas.view };
            jobs.push(prefilter.job(device, plan.clone(), &io));
            sources.push((source, im.texels.len()));
        }
        let atlas = Some(atlas);
        self.pyramids = Pyramids { keys, plans, descriptors, texels, layout, atlas, sources, jobs };
        let all: Vec<usize> = (0..self.pyramids.jobs.len()).collect();
        self.record_prefilter(queue, &all, None);
        self.rebind();
        Ok(())
    }
}

fn light_buffer(device: &wgpu::Device, capacity: usize, storage: LightStorage) -> wgpu::Buffer {
    let usage = match storage {
        LightStorage::Storage => wgpu::BufferUsages::STORAGE,
        LightStorage::Uniform { .. } => wgpu::BufferUsages::UNIFORM,
    };
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("ltc lighting lights"),
        size: (capacity.max(1) * LIGHT_SIZE) as u64,
        usage: usage | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

/// One zeroed descriptor and texel (bindings may not be empty; unbound, and not storage, on
/// devices without storage buffers).
fn empty_pyramids(device: &wgpu::Device, storage: LightStorage) -> Pyramids {
    let usage = match storage {
        LightStorage::Storage => wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        LightStorage::Uniform { .. } => wgpu::BufferUsages::COPY_DST,
    };
    let buffer = |label, size: usize| {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: size as u64,
            usage,
            mapped_at_creation: false,
        })
    };
    let layout = Atlas { width: 1, height: 1, corners: Vec::new() };
    let atlas = (storage == LightStorage::Storage).then(|| AtlasTexture::new(device, &layout));
    Pyramids {
        keys: Vec::new(),
        plans: Vec::new(),
        descriptors: buffer("ltc lighting light textures", std::mem::size_of::<GpuLightTexture>()),
        texels: buffer("ltc lighting pyramids", 16),
        layout,
        atlas,
        sources: Vec::new(),
        jobs: Vec::new(),
    }
}

/// Light texels must fit the atlas's format: an f16 atlas ([`crate::tables::TableFormat::F16`],
/// adapters without `FLOAT32_FILTERABLE`) holds at most 65504.
fn check_atlas_range(device: &wgpu::Device, texels: &[Vec3]) -> Result<(), RenderError> {
    let max = texels.iter().fold(0.0f32, |m, t| m.max(t.max_element()));
    if crate::tables::TableFormat::for_device(device) == crate::tables::TableFormat::F16
        && max > f32::from(half::f16::MAX)
    {
        return Err(RenderError::Unsupported {
            what: format!(
                "light texels above 65504 (this one has {max}) without FLOAT32_FILTERABLE (the light atlas is half float there)"
            ),
            backend: format!("{:?}", device.adapter_info().backend),
        });
    }
    Ok(())
}

fn bind_group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    planes: &TablePlanes,
    lights: &wgpu::Buffer,
    params: &wgpu::Buffer,
    pyramids: &Pyramids,
    storage: LightStorage,
) -> wgpu::BindGroup {
    let slot = Slot::new(0, 0);
    let set = LtcLighting::bindings(storage);
    let at = |name| crate::bindings::binding(set, slot, name);
    let mut entries = planes.entries(slot);
    if storage == LightStorage::Storage {
        entries.extend([
            wgpu::BindGroupEntry {
                binding: at("ltc_light_textures"),
                resource: pyramids.descriptors.as_entire_binding(),
            },
            wgpu::BindGroupEntry { binding: at("ltc_light_texels"), resource: pyramids.texels.as_entire_binding() },
        ]);
        if let Some(a) = &pyramids.atlas {
            entries.extend([
                wgpu::BindGroupEntry {
                    binding: at("ltc_light_atlas"),
                    resource: wgpu::BindingResource::TextureView(&a.view),
                },
                wgpu::BindGroupEntry {
                    binding: at("ltc_light_atlas_sampler"),
                    resource: wgpu::BindingResource::Sampler(&a.sampler),
                },
            ]);
        }
    }
    entries.extend([
        wgpu::BindGroupEntry { binding: at("ltc_lights"), resource: lights.as_entire_binding() },
        wgpu::BindGroupEntry { binding: at("ltc_lighting"), resource: params.as_entire_binding() },
    ]);
    device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some("ltc lighting"), layout, entries: &entries })
}
