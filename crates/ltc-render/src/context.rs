//! Creating a device for headless use (the example, tests, benches). An engine that has its own
//! device skips this and hands its device and queue to [`crate::Renderer::new`].

use crate::RenderError;

/// A device and queue with the adapter's description.
#[derive(Clone, Debug)]
pub struct GpuContext {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// The adapter's name, driver and backend, for reports.
    pub adapter_info: wgpu::AdapterInfo,
}

/// The optional features ltc-render uses when the adapter has them: timestamp queries (GPU
/// timing) and filterable 32-bit float textures (f32 tables, see [`crate::tables`]).
#[must_use]
pub fn wanted_features() -> wgpu::Features {
    wgpu::Features::TIMESTAMP_QUERY | wgpu::Features::FLOAT32_FILTERABLE
}

impl GpuContext {
    /// Picks an adapter (high performance preferred; software adapters such as lavapipe are
    /// accepted) and creates a device with the [`wanted_features`] it supports.
    ///
    /// # Errors
    /// [`RenderError::NoAdapter`] when no adapter exists (never a panic), or
    /// [`RenderError::RequestDevice`].
    pub fn new_headless() -> Result<Self, RenderError> {
        pollster::block_on(Self::new_headless_async())
    }

    /// Async form of [`GpuContext::new_headless`].
    ///
    /// # Errors
    /// As [`GpuContext::new_headless`].
    pub async fn new_headless_async() -> Result<Self, RenderError> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::VULKAN | wgpu::Backends::GL);
        let instance = wgpu::Instance::new(desc);
        let adapter = instance
            .request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::HighPerformance,
                force_fallback_adapter: false,
                compatible_surface: None,
                ..Default::default()
            })
            .await
            .map_err(RenderError::NoAdapter)?;
        let features = adapter.features() & wanted_features();
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("ltc-render"),
                required_features: features,
                required_limits: limits_for(&adapter.limits()),
                ..Default::default()
            })
            .await
            .map_err(RenderError::RequestDevice)?;
        // ltc-render captures the errors of everything it does (error scopes, typed
        // `RenderError`s); anything else that goes wrong on this device is reported, not a panic
        // (wgpu's default handler panics).
        device.on_uncaptured_error(std::sync::Arc::new(|e: wgpu::Error| {
            eprintln!("ltc-render: uncaptured wgpu error: {e}");
        }));
        Ok(Self { device, queue, adapter_info: adapter.get_info() })
    }

    /// "name (driver, backend)".
    #[must_use]
    pub fn describe(&self) -> String {
        let i = &self.adapter_info;
        format!("{} ({} {}, {:?})", i.name, i.driver, i.driver_info, i.backend)
    }
}

/// The limits a headless device asks for: WebGPU's defaults where the adapter has them, else
/// the downlevel (GLES 3.1) or WebGL2 tier, with the adapter's texture resolution either way
/// (so large targets are possible). The renderer checks what it needs against the device's
/// limits and returns typed errors ([`RenderError::Limit`], [`RenderError::Unsupported`]).
#[must_use]
pub fn limits_for(adapter: &wgpu::Limits) -> wgpu::Limits {
    [wgpu::Limits::default(), wgpu::Limits::downlevel_defaults(), wgpu::Limits::downlevel_webgl2_defaults()]
        .into_iter()
        .find(|tier| tier.check_limits(adapter))
        .unwrap_or_else(wgpu::Limits::downlevel_webgl2_defaults)
        .using_resolution(adapter.clone())
}
