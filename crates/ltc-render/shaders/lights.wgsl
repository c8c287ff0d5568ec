// lights.wgsl — draws the polygon lights themselves (their radiance) into the HDR target,
// composed after ltc-wgsl's lighting source and frame.wgsl (a textured light shows its finest
// level). One instance per light, a triangle fan of up to 14 triangles pulled from the light
// buffer; unused fan triangles collapse to a point and rasterize nothing.
// The back of a one-sided light is drawn black: it is an opaque panel that emits nothing there.

struct LightOut {
    @builtin(position) clip: vec4f,
    @location(0) @interpolate(flat) light: u32,
    @location(1) world: vec3f,
}

@vertex
fn vs_light(@builtin(vertex_index) vi: u32, @builtin(instance_index) li: u32) -> LightOut {
    let light = ltc_lights[li];
    let tri = vi / 3u;
    let corner = vi % 3u;
    var k = 0u;
    if (corner == 1u) {
        k = tri + 1u;
    } else if (corner == 2u) {
        k = tri + 2u;
    }
    if (tri + 2u >= light.count || (light.flags & LTC_LIGHT_HIDDEN) != 0u) {
        k = 0u; // degenerate: all three corners at vertex 0
    }
    var out: LightOut;
    out.clip = frame.view_proj * vec4f(light.vertices[k].xyz, 1.0);
    out.world = light.vertices[k].xyz;
    out.light = li;
    return out;
}

@fragment
fn fs_light(in: LightOut, @builtin(front_facing) front: bool) -> @location(0) vec4f {
    let light = ltc_lights[in.light];
    if (!front && (light.flags & LTC_LIGHT_TWO_SIDED) == 0u) {
        return vec4f(0.0, 0.0, 0.0, 1.0);
    }
    if ((light.flags & LTC_LIGHT_TEXTURED) != 0u) {
        return vec4f(light.radiance.xyz * ltc_light_texture_at(ltc_light_textures[light.texture], in.world), 1.0);
    }
    return vec4f(light.radiance.xyz, 1.0);
}
