//! Textured polygon lights on the GPU (Heitz et al. 2016 §5.3): the compute prefilter that
//! builds their pyramids (fast enough to redo every frame, for video or animated screens) and
//! the packing the shaders read. Loading and checking the images is the scene side's
//! ([`crate::light_image`]).
//!
//! The pyramid is exactly [`ltc_core::texture::LightTexture::prefilter`]'s (normalized
//! convolution `blur(L·m)/blur(m)` with the light's mask `m`, mirrored borders, σ growing 3× per
//! level, each level at ⅓ of the resolution, uncovered texels filled from the next coarser
//! level). `shaders/prefilter.wgsl` is its twin, one dispatch per step of the Rust loop
//! ([`PrefilterPlan`]); the kernel weights are computed here with the Rust twin's arithmetic, so
//! both sides sum the same f32 weights in the same order. ltc-wgsl's `light_texture.wgsl` samples the
//! pyramid (twin of [`ltc_core::texture::LightTexture::sample`]) where `ltc_fetch_point` (twin of
//! [`ltc_core::texture::fetch_point`]) says.
//!
//! The pyramids of all textured lights of a scene share one storage buffer of `vec4f` texels
//! (rgb + a coverage flag); each light has a [`GpuLightTexture`] with its frame and level table.
//! The prefilter's last steps copy every level into its region of one float texture, the
//! [`Atlas`]. The shaders read either:
//! * the atlas, one hardware-filtered sample per level (the default, `LTC_PATH_TEXTURE_SAMPLER`):
//!   the levels are `⌈w/3^k⌉` wide, not mip sizes, so they are regions of one texture rather
//!   than a mip chain, and the blend between two levels stays in the shader; or
//! * the storage buffer, with the CPU's bilinear arithmetic (the exact path,
//!   [`crate::PipelineKey::EXACT_LIGHT_TEXTURES`]): the conformance reference.
//!
//! The two differ by the atlas's format ([`TableFormat`]: f32 where the adapter filters it, else
//! f16, relative rounding ≤ 2⁻¹⁰) and by the sampler's weight precision (8 fractional bits on
//! common GPUs). [`SAMPLER_PATH_TOLERANCE`] states what both allow, and the tests measure them.

use crate::RenderError;
use crate::scene::LightImage;
use crate::tables::TableFormat;
use crate::timing::GpuTimer;
use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use ltc_core::texture::{LEVEL_GROWTH, Level};
use wgpu::util::DeviceExt;

/// `prefilter.wgsl`: the compute prefilter (standalone).
pub const PREFILTER_WGSL: &str = include_str!("../shaders/prefilter.wgsl");

/// Most levels a pyramid may have. WGSL twin: `LTC_MAX_TEXTURE_LEVELS`.
pub const MAX_LEVELS: usize = 12;
pub use crate::light_image::{MAX_SIDE, MAX_TEXELS, check_image};

/// One textured light's texture as the shaders see it. WGSL twin: `LtcLightTexture` (256 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GpuLightTexture {
    /// World-space frame origin (xyz); w = σ of level 0 in uv units.
    pub origin: [f32; 4],
    /// World-space `u_axis` (xyz).
    pub u_axis: [f32; 4],
    /// World-space `v_axis` (xyz).
    pub v_axis: [f32; 4],
    /// Number of levels.
    pub level_count: u32,
    /// Padding.
    pub _pad: u32,
    /// 1 / the [`Atlas`]'s size in texels.
    pub atlas_texel: [f32; 2],
    /// Per level: first texel in the pyramid buffer, width, height, and the corner of its
    /// region in the [`Atlas`] (`x | y << 16`). The sampler path reads level 0's entry only and
    /// computes the others' regions from it ([`level_region`]); the exact path reads each.
    pub levels: [[u32; 4]; MAX_LEVELS],
}

/// What the sampler path may differ from the exact path by, per bilinear fetch, as a fraction of
/// the largest of the four texels it blends (the rgb channels' maximum), from its two causes:
/// * the atlas's texels in f16 ([`TableFormat::F16`], adapters without `FLOAT32_FILTERABLE`):
///   relative rounding ≤ 2⁻¹⁰ (the conversion may round toward zero: GL on llvmpipe does), and
///   a blend of rounded texels errs by at most the largest one's (below f16's smallest normal,
///   6.1e-5, add 2⁻²⁴ absolute: subnormals are that far apart);
/// * the filter's weights: Vulkan guarantees `subTexelPrecisionBits` ≥ 4 and common GPUs have 8,
///   so a weight may be off by 2⁻⁹ (rounded) or 2⁻⁸ (truncated) in each of the two directions,
///   moving the result by at most 2 × 2⁻⁸ of the four texels' spread, itself ≤ their maximum.
///
/// `2⁻¹⁰ + 2⁻⁷` ≈ 8.8e-3 for an 8-bit filter. The exact bilinear itself is f32 arithmetic
/// (≤ a few ulps). `tests/tests/textured.rs` measures the GPU at hand against it and an
/// emulation of an 8-bit filter over the same pyramids.
pub const SAMPLER_PATH_TOLERANCE: f32 = 1.0 / 1024.0 + 1.0 / 128.0;

/// One prefilter dispatch's parameters (a 256-byte dynamic-offset uniform slot). WGSL twin:
/// `Step` in `prefilter.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GpuPrefilterStep {
    /// Source: first texel.
    pub src: u32,
    /// Source width.
    pub width: u32,
    /// Source height.
    pub height: u32,
    /// Blur radius `r` (`2r + 1` taps).
    pub radius: u32,
    /// Destination: first texel.
    pub dst: u32,
    /// Destination width.
    pub dst_width: u32,
    /// Destination height.
    pub dst_height: u32,
    /// Padding.
    pub _pad0: u32,
    /// Kernel weights, 4 per row.
    pub weights: [[f32; 4]; 8],
    /// Padding to 256 bytes.
    pub _pad1: [[f32; 4]; 6],
}

/// Byte stride of [`GpuPrefilterStep`]s in their uniform buffer.
pub const STEP_STRIDE: u64 = 256;

/// The prefilter's kernels (entry points of `prefilter.wgsl`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepKind {
    /// `(L·m, m)` from the source and the mask.
    Init,
    /// Blur along rows.
    BlurX,
    /// Blur along columns.
    BlurY,
    /// Bilinear resampling at ⅓ resolution.
    Resample,
    /// `blur(L·m)/blur(m)` into the pyramid, with the coverage flag.
    Normalize,
    /// Uncovered texels from the next coarser level.
    Fill,
    /// A finished level into its [`Atlas`] region.
    Pack,
}

impl StepKind {
    const ALL: [Self; 7] =
        [Self::Init, Self::BlurX, Self::BlurY, Self::Resample, Self::Normalize, Self::Fill, Self::Pack];

    fn entry(self) -> &'static str {
        match self {
            Self::Init => "prefilter_init",
            Self::BlurX => "prefilter_blur_x",
            Self::BlurY => "prefilter_blur_y",
            Self::Resample => "prefilter_resample",
            Self::Normalize => "prefilter_normalize",
            Self::Fill => "prefilter_fill",
            Self::Pack => "prefilter_pack",
        }
    }
}

/// The weights of ltc-core's sampled, truncated Gaussian (`blur`): `exp(−i²/2σ²)`, `i = −r..=r`,
/// `r = ⌈3σ⌉` — the same f32 expression, so the same bits.
#[must_use]
pub fn kernel(sigma: f32) -> Vec<f32> {
    let r = (3.0 * sigma).ceil() as i32;
    (-r..=r).map(|i| (-(i * i) as f32 / (2.0 * sigma * sigma)).exp()).collect()
}

/// Variance in texels² of [`kernel`] (twin of ltc-core's private `kernel_variance`).
#[must_use]
pub fn kernel_variance(sigma: f32) -> f32 {
    let r = (3.0 * sigma).ceil() as i32;
    let (mut s, mut s2) = (0.0, 0.0);
    for i in -r..=r {
        let k = (-(i * i) as f32 / (2.0 * sigma * sigma)).exp();
        s += k;
        s2 += k * (i * i) as f32;
    }
    s2 / s
}

/// One planned dispatch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlannedStep {
    /// Which kernel.
    pub kind: StepKind,
    /// Its parameters.
    pub step: GpuPrefilterStep,
    /// Threads in x and y (one per output texel).
    pub threads: (u32, u32),
}

/// The steps that prefilter one `width × height` texture into a pyramid at `pyramid_offset`
/// texels of the pyramid buffer, in the order of the Rust loop, with the level sizes and σ.
#[derive(Clone, Debug, PartialEq)]
pub struct PrefilterPlan {
    /// The dispatches.
    pub steps: Vec<PlannedStep>,
    /// Per level: first texel (absolute, in the pyramid buffer), width, height.
    pub levels: Vec<(u32, u32, u32)>,
    /// Per level: σ in uv units of the narrower axis ([`Level::sigma`]).
    pub sigmas: Vec<f32>,
    /// Texels of work space needed (two images of the full size).
    pub work_texels: usize,
}

impl PrefilterPlan {
    /// Plans the prefilter of a `width × height` texture (both ≥ 1).
    #[must_use]
    pub fn new(width: u32, height: u32, pyramid_offset: u32) -> Self {
        let (mut w, mut h) = (width, height);
        let half = width * height;
        let mut steps = Vec::new();
        let mut levels = Vec::new();
        let mut sigmas = Vec::new();
        let mut next = pyramid_offset;
        let mut push = |kind: StepKind, src: u32, sw: u32, sh: u32, dst: u32, dw: u32, dh: u32, sigma: f32| {
            let mut s = GpuPrefilterStep {
                src,
                width: sw,
                height: sh,
                dst,
                dst_width: dw,
                dst_height: dh,
                ..GpuPrefilterStep::zeroed()
            };
            if sigma > 0.0 {
                let k = kernel(sigma);
                s.radius = (k.len() / 2) as u32;
                for (j, kj) in k.iter().enumerate() {
                    s.weights[j / 4][j % 4] = *kj;
                }
            }
            let threads = match kind {
                StepKind::Resample | StepKind::Fill => (dw, dh),
                _ => (sw, sh),
            };
            steps.push(PlannedStep { kind, step: s, threads });
        };
        // Twin of LightTexture::prefilter, step for step (see its comments for the why).
        let texel = 1.0 / width.min(height) as f32;
        let mut sigma_texels = 0.5_f32;
        let mut var_uv = kernel_variance(sigma_texels) * texel * texel;
        let (mut cur, mut other) = (0, half);
        push(StepKind::Init, 0, w, h, cur, w, h, 0.0);
        push(StepKind::BlurX, cur, w, h, other, w, h, sigma_texels);
        push(StepKind::BlurY, other, w, h, cur, w, h, sigma_texels);
        push(StepKind::Normalize, cur, w, h, next, w, h, 0.0);
        levels.push((next, w, h));
        sigmas.push(var_uv.sqrt());
        next += w * h;
        let mut texel_uv = texel;
        while w > 1 || h > 1 {
            let target = sigma_texels * LEVEL_GROWTH;
            let inc = (target * target - sigma_texels * sigma_texels).sqrt();
            push(StepKind::BlurX, cur, w, h, other, w, h, inc);
            push(StepKind::BlurY, other, w, h, cur, w, h, inc);
            var_uv += kernel_variance(inc) * texel_uv * texel_uv;
            let (nw, nh) = (w.div_ceil(3), h.div_ceil(3));
            push(StepKind::Resample, cur, w, h, other, nw, nh, 0.0);
            std::mem::swap(&mut cur, &mut other);
            w = nw;
            h = nh;
            sigma_texels = target / 3.0;
            texel_uv *= 3.0;
            push(StepKind::Normalize, cur, w, h, next, w, h, 0.0);
            levels.push((next, w, h));
            sigmas.push(var_uv.sqrt());
            next += w * h;
        }
        for k in (0..levels.len() - 1).rev() {
            let (c, cw, ch) = levels[k + 1];
            let (f, fw, fh) = levels[k];
            push(StepKind::Fill, c, cw, ch, f, fw, fh, 0.0);
        }
        Self { steps, levels, sigmas, work_texels: 2 * half as usize }
    }

    /// Texels of the whole pyramid.
    #[must_use]
    pub fn pyramid_texels(&self) -> usize {
        self.levels.iter().map(|(_, w, h)| (*w * *h) as usize).sum()
    }

    /// The level sizes, finest first (what [`Atlas::pack`] lays out).
    #[must_use]
    pub fn level_sizes(&self) -> Vec<(u32, u32)> {
        self.levels.iter().map(|(_, w, h)| (*w, *h)).collect()
    }

    /// Appends the steps that copy each level into its region of the atlas (`corners`, one per
    /// level, from [`Atlas::pack`]): after the fills, which finish the levels.
    pub fn push_pack(&mut self, corners: &[(u32, u32)]) {
        for ((o, w, h), (x, y)) in self.levels.iter().zip(corners) {
            let step =
                GpuPrefilterStep { src: *o, width: *w, height: *h, dst: x | y << 16, ..GpuPrefilterStep::zeroed() };
            self.steps.push(PlannedStep { kind: StepKind::Pack, step, threads: (*w, *h) });
        }
    }

    /// The shaders' descriptor for a light with this pyramid, a world-space frame, and pyramid
    /// `pyramid` of `atlas`.
    #[must_use]
    pub fn descriptor(
        &self,
        frame: &ltc_core::texture::TextureFrame,
        atlas: &Atlas,
        pyramid: usize,
    ) -> GpuLightTexture {
        let mut levels = [[0; 4]; MAX_LEVELS];
        for (dst, ((o, w, h), (x, y))) in levels.iter_mut().zip(self.levels.iter().zip(&atlas.corners[pyramid])) {
            *dst = [*o, *w, *h, x | y << 16];
        }
        GpuLightTexture {
            origin: frame.origin.extend(self.sigmas[0]).to_array(),
            u_axis: frame.u_axis.extend(0.0).to_array(),
            v_axis: frame.v_axis.extend(0.0).to_array(),
            level_count: self.levels.len() as u32,
            _pad: 0,
            atlas_texel: atlas.texel(),
            levels,
        }
    }
}

/// Level `k`'s region in a pyramid's rectangle of the light atlas, for a level 0 of `w0 × h0`
/// texels: its offset from level 0's corner and its size. Level `j` is `⌈w0/3^j⌉ × ⌈h0/3^j⌉`
/// (the prefilter's sizes: `⌈⌈w/3⌉/3⌉ = ⌈w/9⌉`); the coarser levels lie in a row below level 0
/// (`w0 ≥ h0`) or a column beside it, one after the other ([`Atlas`]). The shaders' sampler path
/// computes a level's region from level 0's this way (WGSL twin: `ltc_atlas_level`, the same f32
/// arithmetic) instead of reading it from the level table: the level a lobe reads differs from
/// lane to lane, and a run-time-indexed read of the table is then a per-lane load. Exact for
/// `w0`, `h0` < 2^23: `3^j` is exact in f32 (`j` < [`MAX_LEVELS`]), and a quotient `w/3^j` that is
/// not an integer is at least `1/3^j` from one, more than its rounding error (`w·2^−24/3^j`).
#[must_use]
pub fn level_region(w0: u32, h0: u32, k: u32) -> ((u32, u32), (u32, u32)) {
    let below = w0 >= h0;
    let (fw, fh) = (w0 as f32, h0 as f32);
    let (mut along, mut size, mut p) = (0u32, (w0, h0), 1.0f32);
    for j in 1..MAX_LEVELS as u32 {
        p *= 3.0;
        let sj = ((fw / p).ceil() as u32, (fh / p).ceil() as u32);
        if j < k {
            along += if below { sj.0 } else { sj.1 };
        }
        if j == k {
            size = sj;
        }
    }
    let offset = match (k, below) {
        (0, _) => (0, 0),
        (_, true) => (along, h0),
        (_, false) => (w0, along),
    };
    (offset, size)
}

/// Where the levels of a scene's pyramids lie in the light atlas, the texture the sampler path
/// reads. Each pyramid is one rectangle: level 0, and the coarser levels side by side in a row
/// below it (level 0 at least as wide as tall) or stacked in a column beside it (taller than
/// wide) — each level is at most ⅓ + 1 texel of the one before, so the rest take about half of
/// level 0's side and fit. The rectangles go on shelves, left to right, at most `max_side` wide.
///
/// Written here rather than taken from an allocator crate (etagere, guillotiere): a scene has a
/// handful of rectangles, laid out whole whenever its textured lights change, and the layout
/// must be the same on every run; an allocator is for caches that free and reuse space.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Atlas {
    /// Width in texels (≥ 1).
    pub width: u32,
    /// Height in texels (≥ 1).
    pub height: u32,
    /// Per pyramid, per level: the corner of its region.
    pub corners: Vec<Vec<(u32, u32)>>,
}

impl Atlas {
    /// Lays out `pyramids` (per pyramid its level sizes, finest first) in an atlas at most
    /// `max_side` texels on a side (the device's `max_texture_dimension_2d`; corners are stored
    /// in 16 bits, so at most 65535 is used).
    ///
    /// # Errors
    /// [`RenderError::Limit`] if the pyramids do not fit.
    pub fn pack(pyramids: &[Vec<(u32, u32)>], max_side: u32) -> Result<Self, RenderError> {
        let max_side = max_side.min(u32::from(u16::MAX));
        let mut corners = Vec::with_capacity(pyramids.len());
        let (mut x, mut shelf_y, mut shelf_h, mut width) = (0u32, 0u32, 0u32, 1u32);
        for levels in pyramids {
            // The pyramid's rectangle and its levels' offsets inside it, by the rule the shaders
            // recompute (level_region), which holds for the prefilter's level sizes only.
            let (w0, h0) = levels.first().copied().unwrap_or((1, 1));
            let rest = levels.get(1..).unwrap_or(&[]);
            let below = w0 >= h0;
            if levels.len() > MAX_LEVELS {
                return Err(RenderError::Internal("Atlas::pack: more levels than MAX_LEVELS"));
            }
            let mut offsets = vec![(0, 0)];
            for (k, size) in rest.iter().enumerate() {
                let (offset, rule) = level_region(w0, h0, k as u32 + 1);
                if rule != *size {
                    return Err(RenderError::Internal("Atlas::pack: level sizes other than the prefilter's ⌈w/3^k⌉"));
                }
                offsets.push(offset);
            }
            let along: u32 = rest.iter().map(|(w, h)| if below { *w } else { *h }).sum();
            let across = rest.iter().map(|(w, h)| if below { *h } else { *w }).max().unwrap_or(0);
            let (rw, rh) = if below { (w0.max(along), h0 + across) } else { (w0 + across, h0.max(along)) };
            crate::error::check_limit(
                "light atlas width (texels)",
                u64::from(rw),
                u64::from(max_side),
                "max_texture_dimension_2d",
            )?;
            if x + rw > max_side {
                shelf_y += shelf_h;
                x = 0;
                shelf_h = 0;
            }
            corners.push(offsets.iter().map(|(ox, oy)| (x + ox, shelf_y + oy)).collect());
            x += rw;
            width = width.max(x);
            shelf_h = shelf_h.max(rh);
        }
        let height = (shelf_y + shelf_h).max(1);
        crate::error::check_limit(
            "light atlas height (texels)",
            u64::from(height),
            u64::from(max_side),
            "max_texture_dimension_2d",
        )?;
        Ok(Self { width, height, corners })
    }

    /// `1 / (width, height)`: the shaders' scale from atlas texels to uv.
    #[must_use]
    pub fn texel(&self) -> [f32; 2] {
        [1.0 / self.width as f32, 1.0 / self.height as f32]
    }

    /// The atlas texture of this layout in the device's [`TableFormat`] (written by the
    /// prefilter's pack steps, sampled by the shaders).
    #[must_use]
    pub fn create_texture(&self, device: &wgpu::Device) -> wgpu::Texture {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some("ltc light atlas"),
            size: wgpu::Extent3d { width: self.width, height: self.height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: TableFormat::for_device(device).texture_format(),
            usage: wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::STORAGE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        })
    }
}

/// The atlas's sampler: bilinear, clamp-to-edge, one level (the shaders keep every sample
/// inside its region and blend between levels themselves).
#[must_use]
pub fn atlas_sampler(device: &wgpu::Device) -> wgpu::Sampler {
    device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("ltc light atlas sampler"),
        address_mode_u: wgpu::AddressMode::ClampToEdge,
        address_mode_v: wgpu::AddressMode::ClampToEdge,
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        mipmap_filter: wgpu::MipmapFilterMode::Nearest,
        ..Default::default()
    })
}

/// What a prefilter job reads and writes.
#[derive(Clone, Copy, Debug)]
pub struct PrefilterResources<'a> {
    /// `vec4f` rgb per texel: the texture.
    pub source: &'a wgpu::Buffer,
    /// `f32` per texel: the light's polygon in texture space.
    pub mask: &'a wgpu::Buffer,
    /// Work space, ≥ [`PrefilterPlan::work_texels`] `vec4f`.
    pub work: &'a wgpu::Buffer,
    /// The pyramid buffer: the levels are written at the plan's offsets.
    pub pyramid: &'a wgpu::Buffer,
    /// The atlas the pack steps write ([`PrefilterPlan::push_pack`]; from
    /// [`Atlas::create_texture`]).
    pub atlas: &'a wgpu::TextureView,
}

/// The compute pipelines of `prefilter.wgsl` and their bind-group layout (the pack step's atlas
/// in the device's [`TableFormat`]).
pub struct Prefilter {
    layout: wgpu::BindGroupLayout,
    pipelines: Vec<(StepKind, wgpu::ComputePipeline)>,
}

/// The GPU resources of one prefilter: the plan's step uniforms and a bind group over the
/// source, mask, work and pyramid buffers.
pub struct PrefilterJob {
    plan: PrefilterPlan,
    _steps: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
}

impl PrefilterJob {
    /// The plan.
    #[must_use]
    pub fn plan(&self) -> &PrefilterPlan {
        &self.plan
    }
}

fn storage(binding: u32, read_only: bool) -> wgpu::BindGroupLayoutEntry {
    crate::bindings::storage_entry(binding, wgpu::ShaderStages::COMPUTE, read_only)
}

impl Prefilter {
    /// Compiles the prefilter (seven small compute pipelines).
    #[must_use]
    pub fn new(device: &wgpu::Device) -> Self {
        let format = TableFormat::for_device(device).texture_format();
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("ltc prefilter"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: true,
                        min_binding_size: wgpu::BufferSize::new(STEP_STRIDE),
                    },
                    count: None,
                },
                storage(1, true),
                storage(2, true),
                storage(3, false),
                storage(4, false),
                wgpu::BindGroupLayoutEntry {
                    binding: 5,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::StorageTexture {
                        access: wgpu::StorageTextureAccess::WriteOnly,
                        format,
                        view_dimension: wgpu::TextureViewDimension::D2,
                    },
                    count: None,
                },
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("ltc prefilter"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("ltc prefilter.wgsl"),
            source: wgpu::ShaderSource::Wgsl(match format {
                wgpu::TextureFormat::Rgba16Float => PREFILTER_WGSL.replace("rgba32float", "rgba16float").into(),
                _ => PREFILTER_WGSL.into(),
            }),
        });
        let pipelines = StepKind::ALL
            .iter()
            .map(|k| {
                let p = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(k.entry()),
                    layout: Some(&pipeline_layout),
                    module: &module,
                    entry_point: Some(k.entry()),
                    compilation_options: wgpu::PipelineCompilationOptions::default(),
                    cache: None,
                });
                (*k, p)
            })
            .collect();
        Self { layout, pipelines }
    }

    /// Binds a plan to its resources ([`PrefilterResources`]).
    #[must_use]
    pub fn job(&self, device: &wgpu::Device, plan: PrefilterPlan, io: &PrefilterResources<'_>) -> PrefilterJob {
        let PrefilterResources { source, mask, work, pyramid, atlas } = *io;
        let mut bytes = Vec::with_capacity(plan.steps.len() * STEP_STRIDE as usize);
        for s in &plan.steps {
            bytes.extend_from_slice(bytemuck::bytes_of(&s.step));
        }
        let steps = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("ltc prefilter steps"),
            contents: &bytes,
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("ltc prefilter"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer: &steps,
                        offset: 0,
                        size: wgpu::BufferSize::new(STEP_STRIDE),
                    }),
                },
                wgpu::BindGroupEntry { binding: 1, resource: source.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 2, resource: mask.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 3, resource: work.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 4, resource: pyramid.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 5, resource: wgpu::BindingResource::TextureView(atlas) },
            ],
        });
        PrefilterJob { plan, _steps: steps, bind_group }
    }

    /// A job of pack steps only: the levels `levels` (first texel, width, height) of `pyramid`,
    /// already prefiltered (e.g. the CPU's), into `atlas` at `corners`.
    #[must_use]
    pub fn pack_job(
        &self,
        device: &wgpu::Device,
        levels: Vec<(u32, u32, u32)>,
        corners: &[(u32, u32)],
        pyramid: &wgpu::Buffer,
        atlas: &wgpu::TextureView,
    ) -> PrefilterJob {
        let mut plan = PrefilterPlan { steps: Vec::new(), sigmas: vec![0.0; levels.len()], levels, work_texels: 1 };
        plan.push_pack(corners);
        // The prefilter's other buffers, which pack steps do not read.
        let unused = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("ltc pack (unused)"),
            size: 16,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        let work = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("ltc pack work (unused)"),
            size: 16,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        self.job(device, plan, &PrefilterResources { source: &unused, mask: &unused, work: &work, pyramid, atlas })
    }

    /// Records a job's dispatches into a compute pass (wgpu orders the storage accesses of
    /// successive dispatches).
    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, job: &PrefilterJob) {
        for (i, s) in job.plan.steps.iter().enumerate() {
            let p = &self.pipelines.iter().find(|(k, _)| *k == s.kind).expect("every kind has a pipeline").1;
            pass.set_pipeline(p);
            pass.set_bind_group(0, &job.bind_group, &[(i as u64 * STEP_STRIDE) as u32]);
            pass.dispatch_workgroups(s.threads.0.div_ceil(8), s.threads.1.div_ceil(8), 1);
        }
    }
}

/// The source buffer's bytes for linear RGB texels (`vec4f` per texel, w = 0).
#[must_use]
pub fn source_bytes(texels: &[Vec3]) -> Vec<u8> {
    let v: Vec<[f32; 4]> = texels.iter().map(|t| t.extend(0.0).to_array()).collect();
    bytemuck::cast_slice(&v).to_vec()
}

/// A light's pyramid prefiltered on the GPU, read back ([`prefilter_on_gpu`]).
#[derive(Clone, Debug, PartialEq)]
pub struct GpuPrefilterResult {
    /// The levels, finest first, as [`ltc_core::texture::LightTexture::levels`].
    pub levels: Vec<Level>,
    /// The same levels read back from their [`Atlas`] regions (the sampler path's texels: f16
    /// rounded where the atlas is [`TableFormat::F16`]).
    pub atlas_levels: Vec<Level>,
    /// GPU time of each run (timestamp queries), when the adapter has them.
    pub gpu_ms: Vec<f64>,
}

/// Prefilters one texture on the GPU `runs` times (≥ 1; the first includes nothing but the
/// dispatches: pipelines are compiled before) and reads the pyramid back — the entry point of
/// the texel-by-texel test against [`ltc_core::texture::LightTexture::prefilter`] and of the
/// timing in docs/BENCHMARKS.md.
///
/// # Errors
/// [`RenderError::Settings`] for an unusable image ([`check_image`]) or a mask of the wrong
/// size; [`RenderError::Poll`] or [`RenderError::Map`] if readback fails; [`RenderError::Wgpu`] for any error wgpu
/// reports (captured).
pub fn prefilter_on_gpu(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    width: u32,
    height: u32,
    texels: &[Vec3],
    mask: Option<&[f32]>,
    runs: usize,
) -> Result<GpuPrefilterResult, RenderError> {
    crate::error::captured(device, "the GPU prefilter", || {
        let image = LightImage { width, height, texels: texels.to_vec(), name: "prefilter".into() };
        check_image(&image)?;
        let n = texels.len();
        if mask.is_some_and(|m| m.len() != n) {
            return Err(RenderError::Settings("mask size differs from the texture's".into()));
        }
        let ones = vec![1.0f32; n];
        let prefilter = Prefilter::new(device);
        let mut plan = PrefilterPlan::new(width, height, 0);
        let atlas = Atlas::pack(&[plan.level_sizes()], device.limits().max_texture_dimension_2d)?;
        plan.push_pack(&atlas.corners[0]);
        let atlas_texture = atlas.create_texture(device);
        let atlas_view = atlas_texture.create_view(&wgpu::TextureViewDescriptor::default());
        let usage = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC;
        let source = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("ltc light texture source"),
            contents: &source_bytes(texels),
            usage,
        });
        let mask_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("ltc light texture mask"),
            contents: bytemuck::cast_slice(mask.unwrap_or(&ones)),
            usage,
        });
        let work = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("ltc prefilter work"),
            size: (plan.work_texels * 16) as u64,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        let pyramid_size = (plan.pyramid_texels() * 16) as u64;
        let pyramid = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("ltc light pyramid"),
            size: pyramid_size,
            usage,
            mapped_at_creation: false,
        });
        let io =
            PrefilterResources { source: &source, mask: &mask_buf, work: &work, pyramid: &pyramid, atlas: &atlas_view };
        let job = prefilter.job(device, plan, &io);
        let timer = GpuTimer::new(device, queue);
        let mut gpu_ms = Vec::new();
        for _ in 0..runs.max(1) {
            let mut enc =
                device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("ltc prefilter") });
            {
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("ltc prefilter"),
                    timestamp_writes: timer.as_ref().map(|t| t.compute_writes(0)),
                });
                prefilter.encode(&mut pass, &job);
            }
            if let Some(t) = &timer {
                t.resolve(&mut enc);
            }
            queue.submit([enc.finish()]);
            if let Some(t) = &timer {
                gpu_ms.push(t.read_pass_ms(device, 0)?);
            }
        }
        let enc =
            device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("ltc pyramid readback") });
        let bytes = crate::readback::read_buffer(device, queue, enc, &pyramid, pyramid_size)?;
        let texels: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(&bytes);
        let atlas_bytes = match TableFormat::for_device(device) {
            TableFormat::F32 => crate::readback::read_texture(device, queue, &atlas_texture, 16)?,
            TableFormat::F16 => crate::readback::read_texture(device, queue, &atlas_texture, 8)?,
        };
        let atlas_texels: Vec<Vec3> = match TableFormat::for_device(device) {
            TableFormat::F32 => bytemuck::pod_collect_to_vec::<u8, [f32; 4]>(&atlas_bytes)
                .iter()
                .map(|t| Vec3::new(t[0], t[1], t[2]))
                .collect(),
            TableFormat::F16 => bytemuck::pod_collect_to_vec::<u8, [u16; 4]>(&atlas_bytes).iter().map(half3).collect(),
        };
        let atlas_levels = job
            .plan
            .levels
            .iter()
            .zip(&job.plan.sigmas)
            .zip(&atlas.corners[0])
            .map(|(((_, w, h), s), (x, y))| Level {
                width: *w as usize,
                height: *h as usize,
                texels: (0..*h)
                    .flat_map(|j| (0..*w).map(move |i| ((y + j) * atlas.width + x + i) as usize))
                    .map(|i| atlas_texels[i])
                    .collect(),
                sigma: *s,
            })
            .collect();
        let levels = job
            .plan
            .levels
            .iter()
            .zip(&job.plan.sigmas)
            .map(|((o, w, h), s)| Level {
                width: *w as usize,
                height: *h as usize,
                texels: texels[*o as usize..(*o + *w * *h) as usize]
                    .iter()
                    .map(|t| Vec3::new(t[0], t[1], t[2]))
                    .collect(),
                sigma: *s,
            })
            .collect();
        Ok(GpuPrefilterResult { levels, atlas_levels, gpu_ms })
    })?
}

/// An rgba16float texel's rgb as f32.
fn half3(t: &[u16; 4]) -> Vec3 {
    let f = |b: u16| half::f16::from_bits(b).to_f32();
    Vec3::new(f(t[0]), f(t[1]), f(t[2]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use ltc_core::texture::LightTexture;

    #[test]
    fn plan_levels_and_sigmas_equal_the_cpu_pyramid() {
        for (w, h) in [(1, 1), (2, 1), (37, 20), (128, 128), (256, 81), (5, 300)] {
            let tex = vec![Vec3::ONE; w * h];
            let cpu = LightTexture::prefilter(w, h, &tex, None).unwrap();
            let plan = PrefilterPlan::new(w as u32, h as u32, 7);
            assert_eq!(plan.levels.len(), cpu.levels().len(), "{w}×{h}");
            assert!(plan.levels.len() <= MAX_LEVELS);
            let mut next = 7;
            for ((o, pw, ph), (s, l)) in plan.levels.iter().zip(plan.sigmas.iter().zip(cpu.levels())) {
                assert_eq!((*pw as usize, *ph as usize), (l.width, l.height));
                assert_eq!(*o, next);
                next += pw * ph;
                // The same f32 operations in the same order: the same bits.
                assert_eq!(s.to_bits(), l.sigma.to_bits(), "{w}×{h}: σ {s} vs {}", l.sigma);
            }
            assert!(plan.steps.iter().all(|s| s.step.radius <= 15));
        }
        let big = PrefilterPlan::new(MAX_SIDE, 1, 0);
        assert!(big.levels.len() <= MAX_LEVELS);
    }

    #[test]
    fn atlas_regions_are_disjoint_and_inside() {
        // Wide, tall, square and one-texel pyramids, on shelves of a narrow atlas.
        let sizes = [(37, 20), (5, 300), (128, 128), (1, 1), (256, 81), (2, 1), (64, 64)];
        let plans: Vec<Vec<(u32, u32)>> =
            sizes.iter().map(|(w, h)| PrefilterPlan::new(*w, *h, 0).level_sizes()).collect();
        for max_side in [450, 1000, 8192] {
            let atlas = Atlas::pack(&plans, max_side).unwrap();
            assert!(atlas.width <= max_side && atlas.height <= max_side);
            let mut regions = Vec::new();
            for (levels, corners) in plans.iter().zip(&atlas.corners) {
                assert_eq!(levels.len(), corners.len());
                for ((w, h), (x, y)) in levels.iter().zip(corners) {
                    assert!(x + w <= atlas.width && y + h <= atlas.height, "{w}×{h} at ({x}, {y}) outside");
                    regions.push((*x, *y, *w, *h));
                }
            }
            for (i, a) in regions.iter().enumerate() {
                for b in &regions[i + 1..] {
                    let apart = a.0 + a.2 <= b.0 || b.0 + b.2 <= a.0 || a.1 + a.3 <= b.1 || b.1 + b.3 <= a.1;
                    assert!(apart, "{a:?} overlaps {b:?} (max side {max_side})");
                }
            }
            // How much of the atlas the regions fill (printed: 450 needs two shelves).
            let used: u32 = regions.iter().map(|r| r.2 * r.3).sum();
            eprintln!("atlas {}×{} for {used} texels (max side {max_side})", atlas.width, atlas.height);
        }
        // A pyramid wider than the device allows is a typed error, not a clipped atlas.
        let wide = [PrefilterPlan::new(MAX_SIDE, 1, 0).level_sizes()];
        assert!(matches!(Atlas::pack(&wide, 4096), Err(RenderError::Limit { .. })));
        assert!(Atlas::pack(&wide, 8192).is_ok());
        // Too many pyramids for the height: an error too.
        let many = vec![PrefilterPlan::new(300, 300, 0).level_sizes(); 20];
        assert!(matches!(Atlas::pack(&many, 1024), Err(RenderError::Limit { .. })));
    }

    #[test]
    fn level_region_is_the_prefilters_size_chain() {
        // Every level-0 side an atlas can hold (65535), every level: the f32 rule's sizes are the
        // integer ⌈·/3⌉ chain (the one the prefilter runs), so the shaders' regions are pack's.
        for w0 in 1..=u32::from(u16::MAX) {
            let mut w = w0;
            for k in 1..MAX_LEVELS as u32 {
                w = w.div_ceil(3);
                let (_, (rw, rh)) = level_region(w0, 1, k);
                let (_, (cw, ch)) = level_region(1, w0, k);
                assert_eq!((rw, rh, cw, ch), (w, 1, 1, w), "w0 {w0}, level {k}");
            }
        }
        // The offsets: each level after the ones before it, below or beside level 0.
        for (w0, h0) in [(37, 20), (5, 300), (128, 128), (1, 1), (256, 81), (2, 1)] {
            let levels = PrefilterPlan::new(w0, h0, 0).level_sizes();
            let mut along = 0;
            for (k, size) in levels.iter().enumerate() {
                let (offset, rule) = level_region(w0, h0, k as u32);
                assert_eq!(rule, *size, "{w0}×{h0} level {k}");
                let want = match (k, w0 >= h0) {
                    (0, _) => (0, 0),
                    (_, true) => (along, h0),
                    (_, false) => (w0, along),
                };
                assert_eq!(offset, want, "{w0}×{h0} level {k}");
                if k > 0 {
                    along += if w0 >= h0 { size.0 } else { size.1 };
                }
            }
        }
        // Sizes that are not the prefilter's are refused: the shaders could not find them.
        assert!(matches!(Atlas::pack(&[vec![(9, 9), (4, 4)]], 1024), Err(RenderError::Internal(_))));
    }

    #[test]
    fn layouts_are_one_uniform_slot_and_256_bytes() {
        assert_eq!(std::mem::size_of::<GpuPrefilterStep>() as u64, STEP_STRIDE);
        assert_eq!(std::mem::size_of::<GpuLightTexture>(), 256);
    }
}
