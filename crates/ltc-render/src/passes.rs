//! The renderer's render targets and its passes, one function each, in frame order: the depth
//! prepass and the tile-culling compute pass (tiled light lists only), the shading pass (with the
//! light polygons drawn into it) and tone mapping. Each records into the caller's encoder; the
//! renderer submits ([`crate::Renderer::render`]).

use crate::bindings::frame;
use crate::culling::TILE_SIZE;
use crate::gpu_scene::GpuScene;
use crate::pipelines::Layouts;
use crate::settings::HdrFormat;
use crate::shaders::LightStorage;
use crate::timing::GpuTimer;
use glam::Vec3;
use std::collections::HashMap;

/// The HDR target, the depth buffer and the tile light lists of one size and format.
pub(crate) struct Targets {
    pub(crate) size: (u32, u32),
    pub(crate) hdr_format: HdrFormat,
    pub(crate) hdr: wgpu::Texture,
    pub(crate) hdr_view: wgpu::TextureView,
    pub(crate) depth_view: wgpu::TextureView,
    pub(crate) tiles: wgpu::Buffer,
    pub(crate) tile_capacity: u32,
    pub(crate) tiles_x: u32,
    pub(crate) tiles_y: u32,
    /// The frame group's shadow sums when the frame has no denoised shadows (a binding may not
    /// be empty).
    pub(crate) no_sums: wgpu::Buffer,
    /// Denoised shadows' G-buffer and sums, made for the first frame that asks for them.
    pub(crate) shadow: Option<ShadowTargets>,
}

/// The estimate pass's shadows (denoised or accumulated): the G-buffer
/// (`pipelines::GBUFFER_FORMATS`; the position from the depth buffer), the sums the estimate
/// pass writes (`history`: the running mean of an accumulation's frames) and the two buffers the
/// à-trous iterations write in turn. Each holds per pixel the denoiser's guide, then slot k's
/// sums at (k + 1)·pixels + pixel.
pub(crate) struct ShadowTargets {
    pub(crate) slots: u32,
    pub(crate) gbuffer: Vec<wgpu::TextureView>,
    pub(crate) history: wgpu::Buffer,
    pub(crate) sums: [wgpu::Buffer; 2],
    /// The accumulation `history` holds: what it was made for, and its frames.
    pub(crate) run: Option<(HistoryKey, u32)>,
    /// The à-trous iterations whose result of `history` the two other buffers hold.
    pub(crate) denoised: Option<u32>,
}

/// What must stay the same from frame to frame for temporal accumulation to go on (the target
/// size too: the targets, and with them the run, are made again when it changes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct HistoryKey {
    pub(crate) scene: u64,
    pub(crate) view_proj: [f32; 16],
    pub(crate) key: crate::PipelineKey,
    pub(crate) samples: u32,
    pub(crate) seed: u32,
    pub(crate) accumulate: u32,
}

/// One frame's part in an accumulation ([`ShadowTargets::next_frame`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct ShadowRun {
    /// Frames accumulated before this one (the estimate pass's weight is 1/(history + 1)).
    pub(crate) history: u32,
    /// Whether the G-buffer and estimate passes run (false once the run has all its frames).
    pub(crate) trace: bool,
    /// Whether the à-trous iterations run (false once their result of the converged sums is
    /// there).
    pub(crate) denoise: bool,
    /// Frames the image averages.
    pub(crate) frames: u32,
    /// Shadow rays per pixel per light in each frame.
    pub(crate) samples: u32,
}

impl ShadowTargets {
    /// Bytes of one sum buffer for `size` and `slots`.
    pub(crate) fn sum_bytes(size: (u32, u32), slots: u32) -> u64 {
        u64::from(size.0) * u64::from(size.1) * (u64::from(slots) + 1) * 16
    }

    /// Targets for `size` and `slots` (the byte count checked against the limits by the caller).
    pub(crate) fn new(device: &wgpu::Device, size: (u32, u32), slots: u32) -> Self {
        let extent = wgpu::Extent3d { width: size.0, height: size.1, depth_or_array_layers: 1 };
        let gbuffer = crate::pipelines::GBUFFER_FORMATS
            .iter()
            .map(|&format| {
                device
                    .create_texture(&wgpu::TextureDescriptor {
                        label: Some("ltc shadow G-buffer"),
                        size: extent,
                        mip_level_count: 1,
                        sample_count: 1,
                        dimension: wgpu::TextureDimension::D2,
                        format,
                        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
                        view_formats: &[],
                    })
                    .create_view(&wgpu::TextureViewDescriptor::default())
            })
            .collect();
        let sums = || {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("ltc shadow sums"),
                size: Self::sum_bytes(size, slots),
                usage: wgpu::BufferUsages::STORAGE,
                mapped_at_creation: false,
            })
        };
        Self { slots, gbuffer, history: sums(), sums: [sums(), sums()], run: None, denoised: None }
    }

    /// This frame's part in the accumulation of `key` (at most `key.accumulate` frames; 0 and 1:
    /// none, every frame traces and stands alone) with `iterations` à-trous iterations,
    /// recorded as done: call it once per frame, and [`ShadowTargets::forget`] if the frame then
    /// fails.
    pub(crate) fn next_frame(&mut self, key: HistoryKey, iterations: u32) -> ShadowRun {
        let denoise = iterations > 0;
        if key.accumulate <= 1 {
            self.run = None;
            self.denoised = None;
            return ShadowRun { history: 0, trace: true, denoise, frames: 1, samples: key.samples };
        }
        let before = match self.run {
            Some((k, frames)) if k == key => frames,
            _ => 0,
        };
        if before >= key.accumulate {
            // Converged: the sums stay, and so does their denoised result once it is made.
            let denoise = denoise && self.denoised != Some(iterations);
            self.denoised = Some(iterations);
            return ShadowRun { history: before, trace: false, denoise, frames: before, samples: key.samples };
        }
        self.run = Some((key, before + 1));
        self.denoised = Some(iterations);
        ShadowRun { history: before, trace: true, denoise, frames: before + 1, samples: key.samples }
    }

    /// Drops the accumulation (the next frame starts one).
    pub(crate) fn forget(&mut self) {
        self.run = None;
        self.denoised = None;
    }

    /// The buffer holding the sums the shading pass reads after `iterations` à-trous iterations.
    pub(crate) fn result(&self, iterations: u32) -> &wgpu::Buffer {
        if iterations == 0 { &self.history } else { &self.sums[(iterations as usize + 1) % 2] }
    }
}

impl Targets {
    /// Targets of `size` (checked against the limits by the caller) with room for `capacity`
    /// lights per tile (no tile lists, a placeholder buffer, with `storage` uniform arrays).
    pub(crate) fn new(
        device: &wgpu::Device,
        size: (u32, u32),
        hdr_format: HdrFormat,
        capacity: u32,
        storage: LightStorage,
    ) -> Self {
        let extent = wgpu::Extent3d { width: size.0, height: size.1, depth_or_array_layers: 1 };
        let hdr = device.create_texture(&wgpu::TextureDescriptor {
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
        let depth = device.create_texture(&wgpu::TextureDescriptor {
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
        let (size_bytes, usage) = match storage {
            LightStorage::Storage => {
                (u64::from(tiles_x * tiles_y) * u64::from(capacity + 1) * 4, wgpu::BufferUsages::STORAGE)
            }
            LightStorage::Uniform { .. } => (16, wgpu::BufferUsages::COPY_DST),
        };
        let tiles = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("ltc tile lists"),
            size: size_bytes,
            usage,
            mapped_at_creation: false,
        });
        let no_sums = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("ltc no shadow sums"),
            size: 16,
            usage: if storage == LightStorage::Storage {
                wgpu::BufferUsages::STORAGE
            } else {
                wgpu::BufferUsages::COPY_DST
            },
            mapped_at_creation: false,
        });
        Self {
            no_sums,
            shadow: None,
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
}

/// What every pass of one frame binds: the scene (its lighting layer is group 0), the targets,
/// the frame group (group 1) and the timer, if timing.
pub(crate) struct Frame<'a> {
    pub(crate) scene: &'a GpuScene,
    pub(crate) targets: &'a Targets,
    pub(crate) group: wgpu::BindGroup,
    pub(crate) timer: Option<&'a GpuTimer>,
}

impl<'a> Frame<'a> {
    /// The frame group of `scene` with the frame uniform `frame_buffer` and the shadow sums
    /// `sums` (the denoiser's output, or `targets.no_sums`).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        device: &wgpu::Device,
        layouts: &Layouts,
        scene: &'a GpuScene,
        targets: &'a Targets,
        frame_buffer: &wgpu::Buffer,
        timer: Option<&'a GpuTimer>,
        storage: LightStorage,
        sums: &wgpu::Buffer,
    ) -> Self {
        let group = frame_group(device, layouts, scene, targets, frame_buffer, storage, sums);
        Self { scene, targets, group, timer }
    }
}

/// The frame group (group 1): the frame uniform, light lists, tile lists, point lights, the
/// shadow BVH and `sums` at `bindings::frame`'s numbers.
fn frame_group(
    device: &wgpu::Device,
    layouts: &Layouts,
    scene: &GpuScene,
    targets: &Targets,
    frame_buffer: &wgpu::Buffer,
    storage: LightStorage,
    sums: &wgpu::Buffer,
) -> wgpu::BindGroup {
    {
        let mut entries = vec![
            wgpu::BindGroupEntry { binding: frame::FRAME, resource: frame_buffer.as_entire_binding() },
            wgpu::BindGroupEntry { binding: frame::LIGHT_INDICES, resource: scene.light_indices.as_entire_binding() },
            wgpu::BindGroupEntry { binding: frame::POINT_LIGHTS, resource: scene.point_lights.as_entire_binding() },
        ];
        if storage == LightStorage::Storage {
            // No tile lists on uniform-array devices (no compute, no storage buffers).
            entries
                .push(wgpu::BindGroupEntry { binding: frame::TILE_LISTS, resource: targets.tiles.as_entire_binding() });
            entries.push(wgpu::BindGroupEntry {
                binding: frame::SHADOW_BVH,
                resource: scene.shadow_bvh.as_entire_binding(),
            });
            entries.push(wgpu::BindGroupEntry { binding: frame::SHADOW_SUMS, resource: sums.as_entire_binding() });
        }
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("ltc frame"),
            layout: &layouts.frame,
            entries: &entries,
        })
    }
}

impl Frame<'_> {
    /// Every draw of the scene with the pipelines `(double-sided, depth only)`.
    fn draw_all(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        pipelines: &HashMap<(bool, bool), wgpu::RenderPipeline>,
        depth_only: bool,
    ) {
        let scene = self.scene;
        pass.set_bind_group(0, scene.lighting.bind_group(), &[]);
        pass.set_bind_group(1, &self.group, &[]);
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
    }
}

/// Depth prepass (timestamps slot 0): the depth the tile culling reads.
pub(crate) fn depth_prepass(
    enc: &mut wgpu::CommandEncoder,
    f: &Frame<'_>,
    pipelines: &HashMap<(bool, bool), wgpu::RenderPipeline>,
) {
    let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("ltc depth prepass"),
        color_attachments: &[],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: &f.targets.depth_view,
            depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
            stencil_ops: None,
        }),
        timestamp_writes: f.timer.map(|t| t.render_writes(0)),
        occlusion_query_set: None,
        multiview_mask: None,
    });
    f.draw_all(&mut pass, pipelines, true);
}

/// The estimate pass's shadows ([`crate::Shadows::uses_estimate_pass`]), before the shading
/// pass. When `run.trace`: the G-buffer pass (scene.wgsl's `fs_gbuffer` into `st.gbuffer`, the
/// depth cleared first) and the estimate pass (shadow_estimate.wgsl: every pixel's sums for
/// every slot into `st.history`, joining the running mean of `run.history` frames; its frame
/// group's `SHADOW_SUMS` the placeholder, which it does not read). Then, when `run.denoise`,
/// `iterations` à-trous iterations (denoise.wgsl) from `st.history` through the two other
/// buffers ([`ShadowTargets::result`] is the last). Timestamps slot 4 spans the passes that run.
/// Returns whether any did (no timestamps otherwise).
#[allow(clippy::too_many_arguments)]
pub(crate) fn shadow_passes(
    enc: &mut wgpu::CommandEncoder,
    device: &wgpu::Device,
    f: &Frame<'_>,
    layouts: &Layouts,
    frame_buffer: &wgpu::Buffer,
    storage: LightStorage,
    gbuffer: &HashMap<(bool, bool), wgpu::RenderPipeline>,
    estimate: &wgpu::ComputePipeline,
    denoise: &wgpu::ComputePipeline,
    iterations: u32,
    run: ShadowRun,
) -> bool {
    let (Some(st), Some(estimate_layout), Some(denoise_layout)) =
        (f.targets.shadow.as_ref(), layouts.shadow_estimate.as_ref(), layouts.denoise.as_ref())
    else {
        return false; // not made: the renderer refuses these shadows first
    };
    let (w, h) = f.targets.size;
    let timer = f.timer;
    // The passes that run, in order: the first writes slot 4's start, the last its end.
    let iterations = if run.denoise { iterations } else { 0 };
    let passes = if run.trace { 2 } else { 0 } + iterations;
    let render_writes = |i: u32| {
        timer.filter(|_| i == 0).map(|t| wgpu::RenderPassTimestampWrites {
            end_of_pass_write_index: None, // the G-buffer pass is never the last
            ..t.render_writes(4)
        })
    };
    let compute_writes = |i: u32| {
        timer.filter(|_| i == 0 || i + 1 == passes).map(|t| {
            let all = t.compute_writes(4);
            wgpu::ComputePassTimestampWrites {
                beginning_of_pass_write_index: all.beginning_of_pass_write_index.filter(|_| i == 0),
                end_of_pass_write_index: all.end_of_pass_write_index.filter(|_| i + 1 == passes),
                ..all
            }
        })
    };
    let groups = (w.div_ceil(8), h.div_ceil(8));
    if run.trace {
        let attachments: Vec<Option<wgpu::RenderPassColorAttachment<'_>>> = st
            .gbuffer
            .iter()
            .map(|view| {
                Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                        store: wgpu::StoreOp::Store,
                    },
                })
            })
            .collect();
        {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("ltc shadow G-buffer"),
                color_attachments: &attachments,
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &f.targets.depth_view,
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
                    stencil_ops: None,
                }),
                timestamp_writes: render_writes(0),
                occlusion_query_set: None,
                multiview_mask: None,
            });
            f.draw_all(&mut pass, gbuffer, false);
        }
        let estimate_frame =
            frame_group(device, layouts, f.scene, f.targets, frame_buffer, storage, &f.targets.no_sums);
        let view = |k: usize| wgpu::BindingResource::TextureView(&st.gbuffer[k]);
        let io = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("ltc shadow estimate"),
            layout: estimate_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&f.targets.depth_view),
                },
                wgpu::BindGroupEntry { binding: 1, resource: view(0) },
                wgpu::BindGroupEntry { binding: 2, resource: view(1) },
                wgpu::BindGroupEntry { binding: 3, resource: st.history.as_entire_binding() },
            ],
        });
        let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("ltc shadow estimate"),
            timestamp_writes: compute_writes(1),
        });
        pass.set_pipeline(estimate);
        pass.set_bind_group(0, f.scene.lighting.bind_group(), &[]);
        pass.set_bind_group(1, &estimate_frame, &[]);
        pass.set_bind_group(2, &io, &[]);
        pass.dispatch_workgroups(groups.0, groups.1, 1);
    }
    let first = passes - iterations;
    for it in 0..iterations {
        let params = crate::gpu::GpuDenoise {
            width: w,
            height: h,
            slots: st.slots,
            step: 1 << it,
            sigma: crate::gpu::denoise_sigma(run.samples.saturating_mul(run.frames.max(1)), it),
            _pad: [0; 3],
        };
        let uniform = wgpu::util::DeviceExt::create_buffer_init(
            device,
            &wgpu::util::BufferInitDescriptor {
                label: Some("ltc shadow denoise"),
                contents: bytemuck::bytes_of(&params),
                usage: wgpu::BufferUsages::UNIFORM,
            },
        );
        let src = if it == 0 { &st.history } else { &st.sums[(it as usize + 1) % 2] };
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("ltc shadow denoise"),
            layout: denoise_layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: uniform.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: src.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 2, resource: st.sums[it as usize % 2].as_entire_binding() },
            ],
        });
        let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("ltc shadow denoise"),
            timestamp_writes: compute_writes(first + it),
        });
        pass.set_pipeline(denoise);
        pass.set_bind_group(0, &group, &[]);
        pass.dispatch_workgroups(groups.0, groups.1, st.slots.max(1));
    }
    passes > 0
}

/// Tile culling (compute, timestamps slot 1): per-tile light lists from the prepass depth.
pub(crate) fn cull_pass(
    enc: &mut wgpu::CommandEncoder,
    device: &wgpu::Device,
    f: &Frame<'_>,
    layouts: &Layouts,
    pipeline: &wgpu::ComputePipeline,
    frame_buffer: &wgpu::Buffer,
) {
    let cull_frame = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("ltc cull frame"),
        layout: &layouts.cull_frame,
        entries: &[wgpu::BindGroupEntry { binding: frame::FRAME, resource: frame_buffer.as_entire_binding() }],
    });
    let cull_io = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("ltc cull io"),
        layout: &layouts.cull_io,
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&f.targets.depth_view) },
            wgpu::BindGroupEntry { binding: 1, resource: f.targets.tiles.as_entire_binding() },
        ],
    });
    let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
        label: Some("ltc cull tiles"),
        timestamp_writes: f.timer.map(|t| t.compute_writes(1)),
    });
    pass.set_pipeline(pipeline);
    pass.set_bind_group(0, f.scene.lighting.bind_group(), &[]);
    pass.set_bind_group(1, &cull_frame, &[]);
    pass.set_bind_group(2, &cull_io, &[]);
    pass.dispatch_workgroups(f.targets.tiles_x, f.targets.tiles_y, 1);
}

/// The shading pass (timestamps slot 2): clears the HDR target to `background`, shades every
/// draw (depth loaded from the prepass when `tiled`), then draws the light polygons with
/// `light_pipeline`, if given.
pub(crate) fn shading_pass(
    enc: &mut wgpu::CommandEncoder,
    f: &Frame<'_>,
    pipelines: &HashMap<(bool, bool), wgpu::RenderPipeline>,
    light_pipeline: Option<&wgpu::RenderPipeline>,
    background: Vec3,
    tiled: bool,
) {
    let bg = background;
    let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("ltc shading"),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: &f.targets.hdr_view,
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
            view: &f.targets.depth_view,
            depth_ops: Some(wgpu::Operations {
                load: if tiled { wgpu::LoadOp::Load } else { wgpu::LoadOp::Clear(1.0) },
                store: wgpu::StoreOp::Store,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: f.timer.map(|t| t.render_writes(2)),
        occlusion_query_set: None,
        multiview_mask: None,
    });
    f.draw_all(&mut pass, pipelines, false);
    if let Some(light_pipeline) = light_pipeline {
        pass.set_pipeline(light_pipeline);
        pass.set_bind_group(0, f.scene.lighting.bind_group(), &[]);
        pass.set_bind_group(1, &f.group, &[]);
        let fan = 3 * (ltc_core::MAX_VERTICES as u32 - 2);
        pass.draw(0..fan, 0..f.scene.light_count as u32);
    }
}

/// Tone mapping (timestamps slot 3): the HDR target, exposed by the `post` uniform, into
/// `target` (cleared first).
#[allow(clippy::too_many_arguments)]
pub(crate) fn tonemap_pass(
    enc: &mut wgpu::CommandEncoder,
    device: &wgpu::Device,
    layouts: &Layouts,
    targets: &Targets,
    target: &wgpu::TextureView,
    pipeline: &wgpu::RenderPipeline,
    post: &wgpu::Buffer,
    timer: Option<&GpuTimer>,
) {
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("ltc tonemap"),
        layout: &layouts.tonemap,
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&targets.hdr_view) },
            wgpu::BindGroupEntry { binding: 1, resource: post.as_entire_binding() },
        ],
    });
    let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("ltc tonemap"),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: target,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
        })],
        depth_stencil_attachment: None,
        timestamp_writes: timer.map(|t| t.render_writes(3)),
        occlusion_query_set: None,
        multiview_mask: None,
    });
    pass.set_pipeline(pipeline);
    pass.set_bind_group(0, &group, &[]);
    pass.draw(0..3, 0..1);
}
