//! GPU pass timing with timestamp queries (when the adapter has `TIMESTAMP_QUERY`).

use crate::RenderError;

/// Pass times of one frame, milliseconds.
#[derive(Clone, Debug, Default, PartialEq)]
#[non_exhaustive]
pub struct PassTimings {
    /// Depth prepass (tiled light lists only).
    pub depth_prepass_ms: Option<f64>,
    /// Tile culling compute pass (tiled light lists only).
    pub cull_ms: Option<f64>,
    /// Shading pass (opaque geometry + light polygons).
    pub shading_ms: f64,
    /// Tone mapping.
    pub tonemap_ms: f64,
    /// Denoised shadows' G-buffer, estimate and à-trous passes, from the first one's start to the
    /// last one's end ([`crate::Shadows::denoise`] > 0 only).
    pub shadow_ms: Option<f64>,
}

impl PassTimings {
    /// Sum of all passes.
    #[must_use]
    pub fn total_ms(&self) -> f64 {
        self.depth_prepass_ms.unwrap_or(0.0)
            + self.cull_ms.unwrap_or(0.0)
            + self.shadow_ms.unwrap_or(0.0)
            + self.shading_ms
            + self.tonemap_ms
    }
}

/// Timestamp pairs: depth prepass, culling, shading, tone mapping, denoised shadows.
const PASSES: u32 = 5;

/// A query set of two timestamps per pass and its resolve buffers.
pub(crate) struct GpuTimer {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    period_ns: f64,
}

impl GpuTimer {
    pub(crate) fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Option<Self> {
        if !device.features().contains(wgpu::Features::TIMESTAMP_QUERY) {
            return None;
        }
        let set = device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("ltc timestamps"),
            ty: wgpu::QueryType::Timestamp,
            count: 2 * PASSES,
        });
        let size = u64::from(2 * PASSES) * 8;
        let resolve = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("ltc timestamps resolve"),
            size,
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("ltc timestamps readback"),
            size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Some(Self { set, resolve, readback, period_ns: f64::from(queue.get_timestamp_period()) })
    }

    pub(crate) fn render_writes(&self, pass: u32) -> wgpu::RenderPassTimestampWrites<'_> {
        wgpu::RenderPassTimestampWrites {
            query_set: &self.set,
            beginning_of_pass_write_index: Some(2 * pass),
            end_of_pass_write_index: Some(2 * pass + 1),
        }
    }

    pub(crate) fn compute_writes(&self, pass: u32) -> wgpu::ComputePassTimestampWrites<'_> {
        wgpu::ComputePassTimestampWrites {
            query_set: &self.set,
            beginning_of_pass_write_index: Some(2 * pass),
            end_of_pass_write_index: Some(2 * pass + 1),
        }
    }

    pub(crate) fn resolve(&self, enc: &mut wgpu::CommandEncoder) {
        enc.resolve_query_set(&self.set, 0..2 * PASSES, &self.resolve, 0);
        enc.copy_buffer_to_buffer(&self.resolve, 0, &self.readback, 0, u64::from(2 * PASSES) * 8);
    }

    /// Milliseconds between the two timestamps of `pass` (after [`GpuTimer::resolve`] and a submit).
    pub(crate) fn read_pass_ms(&self, device: &wgpu::Device, pass: usize) -> Result<f64, RenderError> {
        let bytes = crate::readback::map_read(device, &self.readback)?;
        let t: Vec<u64> = bytemuck::pod_collect_to_vec(&bytes);
        Ok(t[2 * pass + 1].saturating_sub(t[2 * pass]) as f64 * self.period_ns * 1e-6)
    }

    pub(crate) fn read(&self, device: &wgpu::Device, tiled: bool, shadows: bool) -> Result<PassTimings, RenderError> {
        let bytes = crate::readback::map_read(device, &self.readback)?;
        let t: Vec<u64> = bytemuck::pod_collect_to_vec(&bytes);
        let ms = |p: usize| t[2 * p + 1].saturating_sub(t[2 * p]) as f64 * self.period_ns * 1e-6;
        Ok(PassTimings {
            depth_prepass_ms: tiled.then(|| ms(0)),
            cull_ms: tiled.then(|| ms(1)),
            shading_ms: ms(2),
            tonemap_ms: ms(3),
            shadow_ms: shadows.then(|| ms(4)),
        })
    }
}
