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

// Vertex k (of 12) of a sphere, line or tube light's outline seen from the eye. Twin:
// ltc_render::scene::facing_outline.
fn facing_outline(light: LtcLight, shape: u32, k: u32) -> vec3f {
    let p0 = light.vertices[LTC_SHAPE_SLOT];
    let a = p0.xyz;
    let r = p0.w;
    let eye = frame.camera_position.xyz;
    if (shape == LTC_SHAPE_SPHERE) {
        let d = a - eye;
        let dist = length(d);
        let e = ltc_orthonormal_basis(d / dist);
        let big = r * dist / sqrt(max(dist * dist - r * r, 1e-12));
        let t = 6.2831855 * f32(k) / 12.0;
        return a + (e[0] * cos(t) + e[1] * sin(t)) * big;
    }
    let b = light.vertices[LTC_SHAPE_SLOT + 1u].xyz;
    let axis = normalize(b - a);
    var side = cross(axis, 0.5 * (a + b) - eye);
    if (length(side) < 1e-6) {
        side = ltc_orthonormal_basis(axis)[0]; // seen end-on
    }
    side = normalize(side) * r;
    let along = axis * r;
    let t = 3.1415927 * f32(k % 6u) / 5.0;
    if (k < 6u) {
        return b + side * cos(t) + along * sin(t);
    }
    return a - side * cos(t) - along * sin(t);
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
    var world = light.vertices[k].xyz;
    let shape = (light.flags >> LTC_LIGHT_SHAPE_SHIFT) & 7u;
    if (shape >= LTC_SHAPE_SPHERE) {
        world = facing_outline(light, shape, k);
    }
    var out: LightOut;
    out.clip = frame.view_proj * vec4f(world, 1.0);
    out.world = world;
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
        // The exact bilinear (the few pixels a light covers; the CPU twin's arithmetic).
        return vec4f(light.radiance.xyz * ltc_light_texture_at(ltc_light_textures[light.texture], in.world, false), 1.0);
    }
    return vec4f(light.radiance.xyz, 1.0);
}
