//! Test support: the conformance kernel (`shaders/conformance.wgsl`) that runs the WGSL twins on
//! the GPU, its Pod case/result structs, and a runner. The cross-crate test `tests/tests/gpu.rs`
//! builds the cases with ltc-core and compares stage by stage.

use crate::gpu::GpuLight;
use crate::lighting::LtcLighting;
use crate::shaders::{CONFORMANCE_WGSL, compose};
use bytemuck::{Pod, Zeroable};
use ltc_core::{MAX_CLIPPED_VERTICES, MAX_VERTICES};
use wgpu::util::DeviceExt;

/// One conformance case. WGSL twin: `ConfCase`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct ConfCase {
    /// The light in world space.
    pub light: GpuLight,
    /// Stage clip input: `M⁻¹ ×` the CPU's local polygon.
    pub transformed: [[f32; 4]; MAX_VERTICES],
    /// Stage form-factor input: the CPU's clipped polygon.
    pub clipped: [[f32; 4]; MAX_CLIPPED_VERTICES],
    /// Stage integrate input: the CPU's local polygon.
    pub local: [[f32; 4]; MAX_VERTICES],
    /// The CPU's specular `M⁻¹`, columns.
    pub inv_m: [[f32; 4]; 3],
    /// The CPU's frame, rows `(T1, T2, N)`.
    pub frame: [[f32; 4]; 3],
    /// Shading point position.
    pub position: [f32; 4],
    /// Shading normal.
    pub normal: [f32; 4],
    /// View direction.
    pub view: [f32; 4],
    /// Stage sphere input: the CPU's signed unclipped vector form factor.
    pub f: [f32; 4],
    /// Base colour (xyz), metallic (w).
    pub base_color: [f32; 4],
    /// Roughness, dielectric F0, CPU facing, unused.
    pub params: [f32; 4],
    /// Vertex count, CPU clipped count, horizon mode (0 clip, 1 sphere, 2 sphere table), fast edges.
    pub counts: [u32; 4],
    /// Stage cone input (shape lights): the CPU's ellipse in the local frame — centre, half-axes.
    pub ellipse: [[f32; 4]; 3],
}

/// The GPU's answers for one case. WGSL twin: `ConfResult`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct ConfResult {
    /// `ltc_shading_frame` rows; `frame[0][3]` = cos θ.
    pub frame: [[f32; 4]; 3],
    /// `ltc_local_polygon` facing (x).
    pub facing: [f32; 4],
    /// `ltc_local_polygon` vertices (with the CPU's frame).
    pub local: [[f32; 4]; MAX_VERTICES],
    /// `ltc_clip_to_horizon` count (x).
    pub clip_count: [u32; 4],
    /// `ltc_clip_to_horizon` vertices.
    pub clipped: [[f32; 4]; MAX_CLIPPED_VERTICES],
    /// `ltc_form_factor_vector`, exact edges.
    pub ff_exact: [f32; 4],
    /// `ltc_form_factor_vector`, fast edges.
    pub ff_fast: [f32; 4],
    /// `ltc_form_factor_vector` of the CPU's clipped polygon, polynomial edges.
    pub ff_poly: [f32; 4],
    /// `ltc_transformed_form_factor_vector`, exact edges.
    pub ff_unclipped: [f32; 4],
    /// `ltc_sphere_form_factor` (x), `ltc_sphere_form_factor_table` (y).
    pub sphere: [f32; 4],
    /// `ltc_integrate_light`: clip exact, clip fast, sphere, sphere table.
    pub integrate: [f32; 4],
    /// End to end (Lambert diffuse): specular.
    pub specular: [f32; 4],
    /// End to end (Lambert diffuse): diffuse.
    pub diffuse: [f32; 4],
    /// End to end (Disney table): specular.
    pub specular_disney: [f32; 4],
    /// End to end (Disney table): diffuse.
    pub diffuse_disney: [f32; 4],
    /// End to end through the convex-quad path (Lambert): specular.
    pub specular_quad: [f32; 4],
    /// End to end through the convex-quad path (Lambert): diffuse.
    pub diffuse_quad: [f32; 4],
    /// End to end through the convex-quad path (Disney): specular.
    pub specular_quad_disney: [f32; 4],
    /// End to end through the convex-quad path (Disney): diffuse.
    pub diffuse_quad_disney: [f32; 4],
    /// `ltc_ellipse_form_factor` of the case's ellipse (xyz), `ltc_ellipse_form_factor_z` (w).
    pub ellipse_ff: [f32; 4],
    /// `ltc_visible_ellipse_lobes` of the case's ellipse straddling z = 0: built in the cosine
    /// space of the case's `inv_m` about the mapped horizon, through the cosine's clip (x), and
    /// for the identity lobe (y); 1 in w where both polygons exist.
    pub ellipse_visible: [f32; 4],
    /// `ltc_circle_form_factor_z` of the case's ellipse (x; the stage's input only where it is a
    /// circle wholly above z = 0), `ltc_lambert_ellipse` (y).
    pub circle_ff: [f32; 4],
    /// End to end through `ltc_shade_shape` (shape lights; zero for polygons, Lambert): specular.
    pub specular_shape: [f32; 4],
    /// End to end through `ltc_shade_shape` (Lambert): diffuse.
    pub diffuse_shape: [f32; 4],
    /// End to end through `ltc_shade_shape` (Disney): specular.
    pub specular_shape_disney: [f32; 4],
    /// End to end through `ltc_shade_shape` (Disney): diffuse.
    pub diffuse_shape_disney: [f32; 4],
}

/// Runs the conformance kernel on `cases` with `lighting`'s group (its tables) as group 0, as
/// every ltc-render shader binds it; blocks until done.
///
/// # Errors
/// [`crate::RenderError::Poll`] or [`crate::RenderError::Map`] if the readback fails; [`crate::RenderError::Wgpu`] for any
/// error wgpu reports (captured, never a panic).
pub fn run(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    lighting: &LtcLighting,
    cases: &[ConfCase],
) -> Result<Vec<ConfResult>, crate::RenderError> {
    crate::error::captured(device, "the conformance kernel", || {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("ltc conformance"),
            source: wgpu::ShaderSource::Wgsl(compose(CONFORMANCE_WGSL).into()),
        });
        let io_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("ltc conformance io"),
            entries: &[
                crate::bindings::storage_entry(0, wgpu::ShaderStages::COMPUTE, true),
                crate::bindings::storage_entry(1, wgpu::ShaderStages::COMPUTE, false),
            ],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("ltc conformance"),
            bind_group_layouts: &[Some(lighting.bind_group_layout()), Some(&io_layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("ltc conformance"),
            layout: Some(&layout),
            module: &module,
            entry_point: Some("conformance"),
            compilation_options: wgpu::PipelineCompilationOptions::default(),
            cache: None,
        });
        let compiled = std::time::Instant::now();
        device.poll(wgpu::PollType::wait_indefinitely())?;
        if std::env::var_os("LTC_CONFORMANCE_TIMING").is_some() {
            eprintln!("conformance pipeline ready at {:?}", compiled.elapsed());
        }
        dispatch_chunks(device, queue, "ltc conformance", &pipeline, lighting, &io_layout, cases, &[])
    })?
}

/// Runs `cases` through a conformance `pipeline` (group 0: the lighting layer; group 1: `io_layout`
/// with the cases at binding 0, the results at 1 and the `extra` entries), 4096 cases per
/// dispatch so each storage binding stays well under the default 128 MiB limit, 64 per
/// workgroup; reads the results back.
#[allow(clippy::too_many_arguments)]
fn dispatch_chunks<C: Pod, R: Pod>(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    label: &str,
    pipeline: &wgpu::ComputePipeline,
    lighting: &LtcLighting,
    io_layout: &wgpu::BindGroupLayout,
    cases: &[C],
    extra: &[wgpu::BindGroupEntry<'_>],
) -> Result<Vec<R>, crate::RenderError> {
    let mut out = Vec::with_capacity(cases.len());
    for chunk in cases.chunks(4096) {
        let input = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: bytemuck::cast_slice(chunk),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let size = (chunk.len() * std::mem::size_of::<R>()) as u64;
        let output = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let mut entries = vec![
            wgpu::BindGroupEntry { binding: 0, resource: input.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 1, resource: output.as_entire_binding() },
        ];
        entries.extend(extra.iter().cloned());
        let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(label),
            layout: io_layout,
            entries: &entries,
        });
        let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some(label) });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor::default());
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, lighting.bind_group(), &[]);
            pass.set_bind_group(1, &bind, &[]);
            pass.dispatch_workgroups((chunk.len() as u32).div_ceil(64), 1, 1);
        }
        let bytes = crate::readback::read_buffer(device, queue, enc, &output, size)?;
        out.extend(bytemuck::pod_collect_to_vec::<u8, R>(&bytes));
    }
    Ok(out)
}

/// One textured-light conformance case. WGSL twin: `TexConfCase`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct TexConfCase {
    /// The CPU's local polygon (xyz).
    pub local: [[f32; 4]; MAX_VERTICES],
    /// The CPU's `Ltc::inv_m`, columns.
    pub inv_m: [[f32; 4]; 3],
    /// The CPU's `Ltc::m`, columns.
    pub m: [[f32; 4]; 3],
    /// The CPU's local-frame `TextureFrame`: origin, u_axis, v_axis.
    pub frame: [[f32; 4]; 3],
    /// Stage sample: uv (xy), lod (z); stage lod: σ (w).
    pub sample: [f32; 4],
    /// Stage fetch-at: the CPU's form-factor vector of the clipped lobe (xyz).
    pub f: [f32; 4],
    /// Vertex count, texture index, footprint (`f32::to_bits`), unused.
    pub counts: [u32; 4],
}

/// The GPU's answers for one textured case. WGSL twin: `TexConfResult`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct TexConfResult {
    /// `ltc_inverse(inv_m)`, columns.
    pub inverse: [[f32; 4]; 3],
    /// `ltc_fetch_point`: uv, σ, valid (1) or not (0).
    pub fetch: [f32; 4],
    /// `ltc_fetch_point_at` from the CPU's form-factor vector: uv, σ.
    pub fetch_at: [f32; 4],
    /// `ltc_fetch_form_factor`: the GPU's form-factor vector (xyz), valid (w).
    pub f_gpu: [f32; 4],
    /// `ltc_lod_for_sigma` of the case's σ (x) and of the fetch's σ (y).
    pub lod: [f32; 4],
    /// `ltc_texture_sample` at the case's uv and lod.
    pub sample: [f32; 4],
    /// `ltc_fetch_textured` end to end.
    pub fetched: [f32; 4],
    /// `ltc_quad_fetch_point` from the CPU's form-factor vector, for 3 or 4 vertices: uv, σ.
    pub fetch_quad: [f32; 4],
    /// `ltc_texture_sample` at the case's uv and lod through the atlas's sampler (the sampler
    /// path; `sample` is the exact one).
    pub sample_atlas: [f32; 4],
}

/// Runs the textured-light conformance kernel on `cases` against the pyramids `texels` described
/// by `textures`, placed in `lighting`'s group ([`LtcLighting::set_raw_pyramids`]) where the
/// renderer's shaders read them; blocks until done.
///
/// # Errors
/// [`crate::RenderError::Poll`] or [`crate::RenderError::Map`] if the readback fails; [`crate::RenderError::Wgpu`] for any
/// error wgpu reports (captured, never a panic).
pub fn run_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    lighting: &mut LtcLighting,
    cases: &[TexConfCase],
    textures: &[crate::light_texture::GpuLightTexture],
    texels: &[[f32; 4]],
) -> Result<Vec<TexConfResult>, crate::RenderError> {
    lighting.set_raw_pyramids(queue, textures, texels)?;
    let lighting = &*lighting;
    crate::error::captured(device, "the texture conformance kernel", || {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("ltc texture conformance"),
            source: wgpu::ShaderSource::Wgsl(crate::shaders::texture_conformance_source().into()),
        });
        let cs = wgpu::ShaderStages::COMPUTE;
        let io_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("ltc texture conformance io"),
            entries: &[crate::bindings::storage_entry(0, cs, true), crate::bindings::storage_entry(1, cs, false)],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("ltc texture conformance"),
            bind_group_layouts: &[Some(lighting.bind_group_layout()), Some(&io_layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("ltc texture conformance"),
            layout: Some(&layout),
            module: &module,
            entry_point: Some("texture_conformance"),
            compilation_options: wgpu::PipelineCompilationOptions::default(),
            cache: None,
        });
        dispatch_chunks(device, queue, "ltc texture conformance", &pipeline, lighting, &io_layout, cases, &[])
    })?
}
