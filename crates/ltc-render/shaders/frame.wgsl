// frame.wgsl — the renderer's per-frame uniform, declared once and composed before the stages
// that use it (scene.wgsl, lights.wgsl, cull.wgsl; ltc_render::shaders). The lights, tables and
// light-texture pyramids are the LtcLighting group's (group 0, ltc_wgsl::LIGHTING_BINDINGS).
// Binding numbers of group 1: ltc_render::bindings::frame (0 frame, 1 light indices, 2 tile
// lists, 3 point lights, 4 the shadow BVH).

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
    shadow_samples: u32,  // shadow rays per pixel per shadowed light (RenderSettings::shadows)
    shadow_seed: u32,     // Shadows::seed + the frames accumulated before this one
    shadow_history: u32,  // still frames accumulated before this one (Shadows::accumulate)
}

@group(1) @binding(0) var<uniform> frame: Frame;

// The world position seen at the centre of `pixel` whose depth buffer holds `depth`.
fn frame_world_position(pixel: vec2u, depth: f32) -> vec3f {
    let ndc = vec2f(
        (f32(pixel.x) + 0.5) * frame.viewport.z * 2.0 - 1.0,
        1.0 - (f32(pixel.y) + 0.5) * frame.viewport.w * 2.0,
    );
    let w = frame.inv_view_proj * vec4f(ndc, depth, 1.0);
    return w.xyz / w.w;
}

// The frame group's point lights (declared by the composer per light storage).
// Twin: ltc_render::gpu::GpuPointLight.
struct PointLight {
    position: vec4f,
    intensity: vec4f,
}
