// shadow_estimate.wgsl — denoised shadows, step 2 of 4 (ltc_render::passes::shadow_passes):
// from the G-buffer (scene.wgsl's fs_gbuffer), each pixel's ratio-estimator sums for every
// shadow slot (a polygon or shape light), shadow_lights.wgsl's estimate through the scene's BVH
// with the same seeds as the forward pass's undenoised estimate. Written to `shadow_sums_out`:
// the denoiser's guide (shading normal, distance to the eye; 0 where there is no surface) for
// each pixel, then slot k's sums at (k + 1)·pixels + pixel. Temporal accumulation
// (Shadows::accumulate): with frame.shadow_history = k > 0 still frames before this one, the
// buffer holds their running mean and this frame's sums join it with weight 1/(k + 1); with
// k = 0 they replace it. Composed after the lighting source, frame.wgsl and the frame group's
// declarations (ltc_render::shaders).

override LTC_DISNEY: bool = false; // Disney-diffuse table instead of Lambert (the shading pass's)
// The scene has shape lights (PipelineKey::SHAPES): without them the shape estimator is compiled
// out, as the shading pass leaves out the paths its scene does not use.
override LTC_SHADOW_SHAPES: bool = true;

// The G-buffer pass's depth (read as an unfilterable float texture, as cull.wgsl does: the
// position is reconstructed from it, so every backend can run this), shading normal +
// roughness, and shadow-ray origin offset with the strategies of the material (w).
@group(2) @binding(0) var gbuffer_depth: texture_2d<f32>;
@group(2) @binding(1) var gbuffer_normal: texture_2d<f32>;
@group(2) @binding(2) var gbuffer_offset: texture_2d<f32>;
@group(2) @binding(3) var<storage, read_write> shadow_sums_out: array<vec4f>;

@compute @workgroup_size(8, 8, 1)
fn cs_estimate(@builtin(global_invocation_id) id: vec3u) {
    let size = vec2u(frame.viewport.xy);
    if (id.x >= size.x || id.y >= size.y) {
        return;
    }
    let pixels = size.x * size.y;
    let pixel = id.y * size.x + id.x;
    let slots = shadow_slot_count();
    let nr = textureLoad(gbuffer_normal, id.xy, 0);
    let n = nr.xyz;
    let depth = textureLoad(gbuffer_depth, id.xy, 0).r;
    if (dot(n, n) == 0.0 || !(depth < 1.0)) {
        // No surface: no guide, no sums.
        shadow_sums_out[pixel] = vec4f(0.0);
        for (var k = 0u; k < slots; k++) {
            shadow_sums_out[(k + 1u) * pixels + pixel] = vec4f(0.0);
        }
        return;
    }
    let p = frame_world_position(id.xy, depth);
    let normal = normalize(n);
    let v = normalize(frame.camera_position.xyz - p);
    shadow_sums_out[pixel] = vec4f(normal, max(distance(frame.camera_position.xyz, p), 1e-6));
    let prep = ltc_prepare(p, normal, v, nr.w, LTC_DISNEY);
    let offset = textureLoad(gbuffer_offset, id.xy, 0);
    let origin = p + offset.xyz;
    let strategies = u32(round(offset.w)); // ltc_shadow_strategies of the pixel's material
    for (var k = 0u; k < slots; k++) {
        let i = shadow_slot_light(k);
        var sums = vec4f(0.0);
        let two_sided = (ltc_lights[i].flags & LTC_LIGHT_TWO_SIDED) != 0u;
        if (ltc_light_in_range(i, p, two_sided)) {
            let seed = ltc_shadow_pixel_seed(frame.shadow_seed, pixel, i);
            let st = shadow_light_estimate(prep, i, origin, seed, frame.shadow_samples, strategies, LTC_SHADOW_SHAPES);
            sums = ltc_shadow_sums(st, frame.shadow_samples);
        }
        let at = (k + 1u) * pixels + pixel;
        if (frame.shadow_history > 0u) {
            // The running mean (twin: ltc_core::ShadowSums::mean of the frames). Where no ray
            // was blocked the numerators and the denominators take the same steps: they stay
            // equal, and the ratio exactly 1.
            let mean = shadow_sums_out[at];
            sums = mean + (sums - mean) / f32(frame.shadow_history + 1u);
        }
        shadow_sums_out[at] = sums;
    }
}
