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
//! Storage buffers rather than textures: the levels are `⌈w/3^k⌉` wide (not mip sizes), and the
//! bilinear arithmetic then equals the CPU's instead of a sampler's 8-bit weights.

use crate::RenderError;
use crate::scene::LightImage;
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
    pub _pad: [u32; 3],
    /// Per level: first texel in the pyramid buffer, width, height, 0.
    pub levels: [[u32; 4]; MAX_LEVELS],
}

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
}

impl StepKind {
    const ALL: [Self; 6] = [Self::Init, Self::BlurX, Self::BlurY, Self::Resample, Self::Normalize, Self::Fill];

    fn entry(self) -> &'static str {
        match self {
            Self::Init => "prefilter_init",
            Self::BlurX => "prefilter_blur_x",
            Self::BlurY => "prefilter_blur_y",
            Self::Resample => "prefilter_resample",
            Self::Normalize => "prefilter_normalize",
            Self::Fill => "prefilter_fill",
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

    /// The shaders' descriptor for a light with this pyramid and a world-space frame.
    #[must_use]
    pub fn descriptor(&self, frame: &ltc_core::texture::TextureFrame) -> GpuLightTexture {
        let mut levels = [[0; 4]; MAX_LEVELS];
        for (dst, (o, w, h)) in levels.iter_mut().zip(&self.levels) {
            *dst = [*o, *w, *h, 0];
        }
        GpuLightTexture {
            origin: frame.origin.extend(self.sigmas[0]).to_array(),
            u_axis: frame.u_axis.extend(0.0).to_array(),
            v_axis: frame.v_axis.extend(0.0).to_array(),
            level_count: self.levels.len() as u32,
            _pad: [0; 3],
            levels,
        }
    }
}

/// The compute pipelines of `prefilter.wgsl` and their bind-group layout.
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
    /// Compiles the prefilter (six small compute pipelines).
    #[must_use]
    pub fn new(device: &wgpu::Device) -> Self {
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
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("ltc prefilter"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("ltc prefilter.wgsl"),
            source: wgpu::ShaderSource::Wgsl(PREFILTER_WGSL.into()),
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

    /// Binds a plan to its buffers: `source` (`vec4f` rgb per texel, the texture), `mask` (`f32`
    /// per texel), `work` (≥ [`PrefilterPlan::work_texels`] `vec4f`), `pyramid` (the levels are
    /// written at the plan's offsets).
    #[must_use]
    pub fn job(
        &self,
        device: &wgpu::Device,
        plan: PrefilterPlan,
        source: &wgpu::Buffer,
        mask: &wgpu::Buffer,
        work: &wgpu::Buffer,
        pyramid: &wgpu::Buffer,
    ) -> PrefilterJob {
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
            ],
        });
        PrefilterJob { plan, _steps: steps, bind_group }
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
        let plan = PrefilterPlan::new(width, height, 0);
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
        let job = prefilter.job(device, plan, &source, &mask_buf, &work, &pyramid);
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
        Ok(GpuPrefilterResult { levels, gpu_ms })
    })?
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
    fn layouts_are_one_uniform_slot_and_256_bytes() {
        assert_eq!(std::mem::size_of::<GpuPrefilterStep>() as u64, STEP_STRIDE);
        assert_eq!(std::mem::size_of::<GpuLightTexture>(), 256);
    }
}
