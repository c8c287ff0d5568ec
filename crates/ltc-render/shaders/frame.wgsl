// frame.wgsl — the renderer's per-frame uniform and light buffer, declared once and composed
// before the stages that use them (scene.wgsl, lights.wgsl, cull.wgsl; ltc_render::shaders).
// Binding numbers: ltc_render::renderer's frame layout (group 1: 0 frame, 1 lights, 2 light
// indices, 3 tile lists, 4 point lights, 5 and 6 the light-texture pyramids at
// ltc_render::shaders::LIGHT_TEXTURES).

// Twin: ltc_render::gpu::GpuFrame.
struct Frame {
    view_proj: mat4x4f,
    inv_view_proj: mat4x4f,
    camera_position: vec4f,
    viewport: vec4f,
    area_light_count: u32,
    point_light_count: u32,
    tile_size: u32,
    tiles_x: u32,
    tiles_y: u32,
    tile_capacity: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(1) @binding(0) var<uniform> frame: Frame;
@group(1) @binding(1) var<storage, read> lights: array<LtcLight>;
