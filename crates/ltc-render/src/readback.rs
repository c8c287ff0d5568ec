//! Blocking GPU → CPU readback.

use crate::RenderError;

/// Submits `encoder` after appending a copy of `buffer[..size]` into a staging buffer, waits,
/// and returns the bytes.
///
/// # Errors
/// [`RenderError::Poll`] or [`RenderError::Map`] if mapping fails or the device is lost; [`RenderError::Wgpu`] if wgpu
/// rejects the copy (e.g. `size` beyond the buffer).
pub fn read_buffer(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    mut encoder: wgpu::CommandEncoder,
    buffer: &wgpu::Buffer,
    size: u64,
) -> Result<Vec<u8>, RenderError> {
    let staging = crate::error::captured(device, "buffer readback", || {
        let staging = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("ltc readback"),
            size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        encoder.copy_buffer_to_buffer(buffer, 0, &staging, 0, size);
        queue.submit([encoder.finish()]);
        staging
    })?;
    map_read(device, &staging)
}

/// Maps a `MAP_READ` buffer, waits, copies it out and unmaps.
///
/// # Errors
/// [`RenderError::Poll`], [`RenderError::Map`] or [`RenderError::MapRange`] if waiting or mapping fails
/// (the device is lost).
pub fn map_read(device: &wgpu::Device, staging: &wgpu::Buffer) -> Result<Vec<u8>, RenderError> {
    let (tx, rx) = std::sync::mpsc::channel();
    staging.map_async(wgpu::MapMode::Read, .., move |r| {
        let _ = tx.send(r);
    });
    device.poll(wgpu::PollType::wait_indefinitely())?;
    rx.recv().map_err(|_| RenderError::Internal("the buffer-mapping callback was dropped"))??;
    let data = staging.get_mapped_range(..)?.to_vec();
    staging.unmap();
    Ok(data)
}

/// Reads back a whole 2D texture (mip 0) with `bytes_per_pixel`, returning tightly packed rows.
///
/// # Errors
/// [`RenderError::Limit`] when the staging buffer would exceed the device's `max_buffer_size`;
/// [`RenderError::Wgpu`] if wgpu rejects the copy; [`RenderError::Poll`] or [`RenderError::Map`] if mapping fails.
pub fn read_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
    bytes_per_pixel: u32,
) -> Result<Vec<u8>, RenderError> {
    let (w, h) = (texture.width(), texture.height());
    let unpadded = w * bytes_per_pixel;
    let padded = unpadded.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    crate::error::check_limit(
        "readback buffer (bytes)",
        u64::from(padded) * u64::from(h),
        device.limits().max_buffer_size,
        "max_buffer_size",
    )?;
    let staging =
        crate::error::captured(device, "texture readback", || copy_to_staging(device, queue, texture, padded))?;
    let data = map_read(device, &staging)?;
    let mut out = Vec::with_capacity((unpadded * h) as usize);
    for row in 0..h as usize {
        let s = row * padded as usize;
        out.extend_from_slice(&data[s..s + unpadded as usize]);
    }
    Ok(out)
}

fn copy_to_staging(device: &wgpu::Device, queue: &wgpu::Queue, texture: &wgpu::Texture, padded: u32) -> wgpu::Buffer {
    let (w, h) = (texture.width(), texture.height());
    let staging = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("ltc texture readback"),
        size: u64::from(padded) * u64::from(h),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("ltc readback") });
    enc.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &staging,
            layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(padded), rows_per_image: Some(h) },
        },
        wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
    );
    queue.submit([enc.finish()]);
    staging
}
