// shadow_lights.wgsl — the renderer's lights as ltc-wgsl's shadow.wgsl estimates them, shared by
// the forward pass (scene.wgsl, undenoised) and the estimate pass (shadow_estimate.wgsl): the
// vertex accessor shadow.wgsl asks its includer for and the estimate by light kind. Every area
// light casts shadows — polygons, convex (the fan of their vertices) or concave (their uploaded
// triangles: bvh.wgsl's ltc_shadow_triangle), and shapes — and every one has a shadow slot
// (ltc_render::Renderer::prepare_shadows). Composed with the frame group's declarations (ltc_render::shaders).

// shadow.wgsl's access to a light's vertices (world space).
fn ltc_shadow_vertex(light: u32, k: u32) -> vec3f {
    return ltc_lights[light].vertices[k].xyz;
}

// The ratio estimator's running sums for shadowed light `i` at the prepared point, from
// `samples` rays leaving `origin`, dealt to `strategies` strategies (ltc_shadow_strategies of the
// point's material). Twin: ltc_core::shadow::shadow_sums for a polygon, shape_shadow_sums for a
// shape (only with `shapes`: the pipeline has shape lights).
fn shadow_light_estimate(prep: LtcPrepared, i: u32, origin: vec3f, seed: vec2u, samples: u32, strategies: u32, shapes: bool) -> LtcShadowState {
    let flags = ltc_lights[i].flags;
    let shape = (flags >> LTC_LIGHT_SHAPE_SHIFT) & 7u;
    if (shapes && shape != 0u) {
        let two_sided = (flags & LTC_LIGHT_TWO_SIDED) != 0u;
        return ltc_shape_shadow_estimate(prep, ltc_stored_shape_params(i, shape), two_sided, origin, seed, samples, strategies);
    }
    return ltc_shadow_estimate(prep, i, min(ltc_lights[i].count, LTC_MAX_VERTICES), origin, seed, samples, strategies);
}
