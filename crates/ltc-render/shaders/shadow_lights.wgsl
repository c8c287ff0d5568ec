// shadow_lights.wgsl — the renderer's lights as ltc-wgsl's shadow.wgsl estimates them, shared by
// the forward pass (scene.wgsl, undenoised) and the estimate pass (shadow_estimate.wgsl): the
// vertex accessor shadow.wgsl asks its includer for, which lights are shadowed, and the estimate
// by light kind. Composed with the frame group's declarations (ltc_render::shaders).

// shadow.wgsl's access to a light's vertices (world space).
fn ltc_shadow_vertex(light: u32, k: u32) -> vec3f {
    return ltc_lights[light].vertices[k].xyz;
}

// Whether light `i` casts shadows: a convex polygon or a shape (disk, sphere, line, tube) — the
// lights that get shadow slots (ltc_render::gpu::pack_bvh).
fn shadow_light_shadowed(i: u32) -> bool {
    let flags = ltc_lights[i].flags;
    return (flags & LTC_LIGHT_CONVEX) != 0u || ((flags >> LTC_LIGHT_SHAPE_SHIFT) & 7u) != 0u;
}

// The ratio estimator's running sums for shadowed light `i` at the prepared point, from
// `samples` rays leaving `origin`. Twin: ltc_core::shadow::shadow_sums for a convex polygon,
// shape_shadow_sums for a shape (only with `shapes`: the pipeline has shape lights).
fn shadow_light_estimate(prep: LtcPrepared, i: u32, origin: vec3f, seed: vec2u, samples: u32, shapes: bool) -> LtcShadowState {
    let flags = ltc_lights[i].flags;
    let shape = (flags >> LTC_LIGHT_SHAPE_SHIFT) & 7u;
    if (shapes && shape != 0u) {
        let two_sided = (flags & LTC_LIGHT_TWO_SIDED) != 0u;
        return ltc_shape_shadow_estimate(prep, ltc_stored_shape_params(i, shape), two_sided, origin, seed, samples);
    }
    return ltc_shadow_estimate(prep, i, min(ltc_lights[i].count, LTC_MAX_VERTICES), origin, seed, samples);
}
