//! wgpu layouts for ltc-wgsl's binding tables: the Rust side of the declarations
//! [`ltc_wgsl::declarations`] generates, built from the same [`ltc_wgsl::Binding`] lists so the
//! two cannot drift (`tests/naga.rs` checks the composed shaders against these entries).

use ltc_wgsl::{Binding, Resource, Slot};

/// The layout entry of one ltc-wgsl binding at binding number `binding`.
#[must_use]
pub fn layout_entry(binding: u32, b: &Binding, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    let ty = match b.resource {
        Resource::FilterableTexture2d => wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: true },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        Resource::FilteringSampler => wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
        Resource::ReadOnlyStorage(_) => wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only: true },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        Resource::Uniform(_) => wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
    };
    wgpu::BindGroupLayoutEntry { binding, visibility, ty, count: None }
}

/// The layout entries of `set` placed at `slot` (its group is the caller's to create).
#[must_use]
pub fn layout_entries(set: &[Binding], slot: Slot, visibility: wgpu::ShaderStages) -> Vec<wgpu::BindGroupLayoutEntry> {
    slot.bindings(set).map(|(n, b)| layout_entry(n, b, visibility)).collect()
}

/// The binding number of `name` in `set` at `slot`.
///
/// # Panics
/// If `name` is not in `set` (a typo in ltc-render, caught by every test that builds a pipeline).
#[must_use]
pub fn binding(set: &[Binding], slot: Slot, name: &str) -> u32 {
    slot.binding_of(set, name).unwrap_or_else(|| panic!("{name} is not an ltc-wgsl binding"))
}

/// A storage-buffer entry (the renderer's own bindings and the prefilter's).
#[must_use]
pub fn storage_entry(binding: u32, visibility: wgpu::ShaderStages, read_only: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// A uniform-buffer entry.
#[must_use]
pub fn uniform_entry(binding: u32, visibility: wgpu::ShaderStages, dynamic: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: dynamic,
            min_binding_size: None,
        },
        count: None,
    }
}

/// A filterable float 2D texture entry.
#[must_use]
pub fn texture_entry(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: true },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}

/// The renderer's frame group (group 1 of its scene, light and cull pipelines): the binding
/// numbers `frame.wgsl` and `scene.wgsl` declare (`tests/naga.rs` checks them against the
/// composed shader). Group 0 is the [`crate::LtcLighting`] layer's ([`ltc_wgsl::LIGHTING_BINDINGS`]).
pub mod frame {
    /// The `Frame` uniform (`frame.wgsl`).
    pub const FRAME: u32 = 0;
    /// Per-draw light lists (CPU culling).
    pub const LIGHT_INDICES: u32 = 1;
    /// Per-tile light lists (GPU culling).
    pub const TILE_LISTS: u32 = 2;
    /// Point lights.
    pub const POINT_LIGHTS: u32 = 3;
    /// The scene's BVH for shadow rays and the shadow slots (`gpu::pack_bvh`; storage-buffer
    /// devices only).
    pub const SHADOW_BVH: u32 = 4;
    /// Denoised shadows' filtered sums (`shaders/denoise.wgsl`'s output; storage-buffer devices
    /// only).
    pub const SHADOW_SUMS: u32 = 5;
}
