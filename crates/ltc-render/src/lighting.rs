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
//! let shader = format!("{}\n{}", LtcLighting::wgsl(2), "/* your vertex + fragment code calling ltc_shade_lights */");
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
use crate::gpu::{GpuLight, LIGHT_TEXTURED};
use crate::light_texture::{GpuLightTexture, Prefilter, PrefilterPlan, source_bytes};
use crate::scene::{AreaLight, LightImage};
use crate::tables::TablePlanes;
use bytemuck::{Pod, Zeroable};
use glam::Vec2;
use ltc_core::{EdgeMode, HorizonMode, LtcTable};
use ltc_wgsl::{LIGHTING_BINDINGS, Slot};
use std::sync::OnceLock;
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

/// Resources of the textured lights: descriptors, pyramids, and what they were built from.
struct Pyramids {
    keys: Vec<PyramidKey>,
    plans: Vec<PrefilterPlan>,
    descriptors: wgpu::Buffer,
    texels: wgpu::Buffer,
}

/// ltc's area lights for an engine's own pipeline (see the [module docs](self)).
pub struct LtcLighting {
    device: wgpu::Device,
    layout: wgpu::BindGroupLayout,
    planes: TablePlanes,
    lights: wgpu::Buffer,
    capacity: usize,
    light_count: usize,
    packed: Vec<GpuLight>,
    params: wgpu::Buffer,
    options: LightingOptions,
    pyramids: Pyramids,
    prefilter: OnceLock<Prefilter>,
    bind_group: wgpu::BindGroup,
}

impl std::fmt::Debug for LtcLighting {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LtcLighting")
            .field("light_count", &self.light_count)
            .field("capacity", &self.capacity)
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
        captured(device, "creating the LtcLighting layer", || {
            let visibility = wgpu::ShaderStages::FRAGMENT | wgpu::ShaderStages::COMPUTE;
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("ltc lighting"),
                entries: &crate::bindings::layout_entries(&LIGHTING_BINDINGS, Slot::new(0, 0), visibility),
            });
            let planes = TablePlanes::upload(device, queue, ggx, diffuse);
            let capacity = 4;
            let lights = light_buffer(device, capacity);
            let params = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("ltc lighting params"),
                contents: bytemuck::bytes_of(&GpuLightingParams::zeroed()),
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            });
            let pyramids = empty_pyramids(device);
            let bind_group = bind_group(device, &layout, &planes, &lights, &params, &pyramids);
            Self {
                device: device.clone(),
                layout,
                planes,
                lights,
                capacity,
                light_count: 0,
                packed: Vec::new(),
                params,
                options: LightingOptions::default(),
                pyramids,
                prefilter: OnceLock::new(),
                bind_group,
            }
        })
    }

    /// The WGSL the engine composes before its own code: the LTC library, the textured-light
    /// library and `ltc_shade_lights`, with the layer's bindings in `group`
    /// ([`ltc_wgsl::lighting_source`]).
    #[must_use]
    pub fn wgsl(group: u32) -> String {
        ltc_wgsl::lighting_source(group)
    }

    /// The layout of the layer's group (any group index: bindings 0..=8).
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
        crate::scene::validate_lights("LtcLighting", lights, images)?;
        let device = self.device.clone();
        captured(&device, "LtcLighting::update_lights", || -> Result<(), RenderError> {
            self.packed.clear();
            self.packed.extend(lights.iter().map(|l| GpuLight::new(&l.light, l.range)));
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
                self.build_pyramids(queue, lights, images, keys)?;
            }
            // Descriptors follow the lights' current frames; indices follow the key order.
            let mut descriptors = Vec::with_capacity(self.pyramids.keys.len());
            for (key, plan) in self.pyramids.keys.iter().zip(&self.pyramids.plans) {
                // Keys are made from textured lights only.
                let Some(t) = &lights[key.light].texture else { continue };
                let k = descriptors.len();
                descriptors.push(plan.descriptor(&t.frame));
                self.packed[key.light].flags |= LIGHT_TEXTURED;
                self.packed[key.light].texture = k as u32;
            }
            if !descriptors.is_empty() {
                queue.write_buffer(&self.pyramids.descriptors, 0, bytemuck::cast_slice(&descriptors));
            }
            if lights.len() > self.capacity {
                self.capacity = lights.len().next_power_of_two();
                self.lights = light_buffer(&device, self.capacity);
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

    fn write_params(&self, queue: &wgpu::Queue) {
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
        queue.write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
    }

    fn rebind(&mut self) {
        self.bind_group =
            bind_group(&self.device, &self.layout, &self.planes, &self.lights, &self.params, &self.pyramids);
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
            self.pyramids = empty_pyramids(device);
            self.rebind();
            return Ok(());
        }
        if !crate::renderer::has_compute(&device.limits()) {
            return Err(RenderError::Unsupported {
                what: "compute shaders (the light-texture prefilter)".into(),
                backend: format!("{:?}", device.adapter_info().backend),
            });
        }
        let mut plans = Vec::with_capacity(keys.len());
        let mut total = 0usize;
        for k in &keys {
            let plan = PrefilterPlan::new(k.size.0, k.size.1, total as u32);
            total += plan.pyramid_texels();
            plans.push(plan);
        }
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
        let mut keep = Vec::with_capacity(2 * keys.len());
        for (k, plan) in keys.iter().zip(&plans) {
            let im = &images[k.image];
            let light = &lights[k.light];
            let Some(t) = &light.texture else { continue };
            let mask =
                ltc_core::texture::polygon_mask(&light.light.polygon, &t.frame, im.width as usize, im.height as usize);
            let source = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("ltc lighting texture source"),
                contents: &source_bytes(&im.texels),
                usage: wgpu::BufferUsages::STORAGE,
            });
            let mask = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("ltc lighting texture mask"),
                contents: bytemuck::cast_slice(&mask),
                usage: wgpu::BufferUsages::STORAGE,
            });
            jobs.push(prefilter.job(device, plan.clone(), &source, &mask, &work, &texels));
            keep.push(source);
            keep.push(mask);
        }
        let mut enc =
            device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("ltc lighting prefilter") });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("ltc lighting prefilter"),
                timestamp_writes: None,
            });
            for j in &jobs {
                prefilter.encode(&mut pass, j);
            }
        }
        queue.submit([enc.finish()]);
        self.pyramids = Pyramids { keys, plans, descriptors, texels };
        self.rebind();
        Ok(())
    }
}

fn light_buffer(device: &wgpu::Device, capacity: usize) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("ltc lighting lights"),
        size: (capacity.max(1) * LIGHT_SIZE) as u64,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

/// One zeroed descriptor and texel (bindings may not be empty).
fn empty_pyramids(device: &wgpu::Device) -> Pyramids {
    let buffer = |label, size: usize| {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: size as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    };
    Pyramids {
        keys: Vec::new(),
        plans: Vec::new(),
        descriptors: buffer("ltc lighting light textures", std::mem::size_of::<GpuLightTexture>()),
        texels: buffer("ltc lighting pyramids", 16),
    }
}

fn bind_group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    planes: &TablePlanes,
    lights: &wgpu::Buffer,
    params: &wgpu::Buffer,
    pyramids: &Pyramids,
) -> wgpu::BindGroup {
    let slot = Slot::new(0, 0);
    let at = |name| crate::bindings::binding(&LIGHTING_BINDINGS, slot, name);
    let mut entries = planes.entries(slot);
    entries.extend([
        wgpu::BindGroupEntry { binding: at("ltc_light_textures"), resource: pyramids.descriptors.as_entire_binding() },
        wgpu::BindGroupEntry { binding: at("ltc_light_texels"), resource: pyramids.texels.as_entire_binding() },
        wgpu::BindGroupEntry { binding: at("ltc_lights"), resource: lights.as_entire_binding() },
        wgpu::BindGroupEntry { binding: at("ltc_lighting"), resource: params.as_entire_binding() },
    ]);
    device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some("ltc lighting"), layout, entries: &entries })
}
