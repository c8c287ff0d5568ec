// lighting.wgsl — every light of an LtcLighting layer at one shading point: the function an
// engine's material calls (ltc_shade_lights). Composed after ltc.wgsl and light_texture.wgsl by
// ltc_wgsl::lighting_source, which also declares the layer's bindings (ltc_wgsl::LIGHTING_BINDINGS:
// the tables, the light-texture pyramids, ltc_lights and ltc_lighting) for the caller's group.
//
// Each light takes the path of its class, as ltc-render's own forward pass does (scene.wgsl's
// shade_area): textured lights the textured path, untextured convex triangles and quads the
// register-resident convex-quad path, every other light the general one; a light wholly below
// the tangent plane is skipped. The sum runs in light order.

// The layer's parameters. Twin: ltc_render::lighting::GpuLightingParams.
struct LtcLightingParams {
    // Lights in ltc_lights to shade (the buffer may hold more: it grows by doubling).
    light_count: u32,
    // LTC_HORIZON_CLIP / _SPHERE / _SPHERE_TABLE.
    horizon: u32,
    // LTC_EDGE_POLYNOMIAL / _EXACT / _FAST.
    edge: u32,
    // 1: diffuse through the Disney-diffuse table (bound at ltc_diffuse_*); 0: Lambert.
    disney: u32,
}

// Light `i` of ltc_lights at the prepared point (normal `n`).
fn ltc_shade_stored_light(prep: LtcPrepared, i: u32, n: vec3f, m: LtcMaterial) -> LtcShaded {
    let flags = ltc_lights[i].flags;
    let p = prep.position;
    let horizon = ltc_lighting.horizon;
    let edge = ltc_lighting.edge;
    let disney = ltc_lighting.disney != 0u;
    let two_sided = (flags & LTC_LIGHT_TWO_SIDED) != 0u;
    let none = LtcShaded(vec3f(0.0), vec3f(0.0));
    if ((flags & LTC_LIGHT_CONVEX_QUAD) != 0u && (flags & LTC_LIGHT_TEXTURED) == 0u) {
        // Four vertices read by constant index (a triangle repeats vertex 0).
        let v0 = ltc_lights[i].vertices[0].xyz;
        let v1 = ltc_lights[i].vertices[1].xyz;
        let v2 = ltc_lights[i].vertices[2].xyz;
        let v3 = select(ltc_lights[i].vertices[3].xyz, v0, ltc_lights[i].count < 4u);
        if (!(dot(v0 - p, n) > 0.0 || dot(v1 - p, n) > 0.0 || dot(v2 - p, n) > 0.0 || dot(v3 - p, n) > 0.0)) {
            return none;
        }
        let q = LtcQuad(array<vec3f, 4>(v0, v1, v2, v3));
        return ltc_shade_convex_quad(prep, q, ltc_lights[i].normal.xyz, ltc_lights[i].radiance.xyz, two_sided, m, horizon, edge, disney);
    }
    let light = ltc_lights[i];
    var above = false;
    for (var k = 0u; k < min(light.count, LTC_MAX_VERTICES); k++) {
        above = above || dot(light.vertices[k].xyz - p, n) > 0.0;
    }
    if (!above) {
        return none;
    }
    if ((flags & LTC_LIGHT_TEXTURED) != 0u) {
        return ltc_shade_textured_light(prep, light, ltc_light_textures[light.texture], m, horizon, edge, disney, true);
    }
    return ltc_shade_light(prep, light, m, horizon, edge, disney, true);
}

// Every light of the layer at `position` (normal `normal`, unit view direction `view` towards
// the eye, material `m`): specular and diffuse radiance, linear RGB. Twin: the sum over lights of
// ltc_core::shade / shade_textured.
fn ltc_shade_lights(position: vec3f, normal: vec3f, view: vec3f, m: LtcMaterial) -> LtcShaded {
    let prep = ltc_prepare(position, normal, view, m.roughness, ltc_lighting.disney != 0u);
    var out = LtcShaded(vec3f(0.0), vec3f(0.0));
    let count = min(ltc_lighting.light_count, arrayLength(&ltc_lights));
    for (var i = 0u; i < count; i++) {
        let s = ltc_shade_stored_light(prep, i, normal, m);
        out.specular += s.specular;
        out.diffuse += s.diffuse;
    }
    return out;
}
