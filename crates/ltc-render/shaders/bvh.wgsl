// bvh.wgsl — shadow rays through the scene's BVH: the visibility query ltc-wgsl's shadow.wgsl
// calls, ltc_shadow_visible. Twin: ltc_render::bvh::Bvh::occluded (obvhs's BVH2, the same
// triangles and the same ray–triangle test). Composed by ltc_render::shaders after the frame
// group's declaration of `shadow_bvh` (binding bindings::frame::SHADOW_BVH), whose layout is
// ltc_render::gpu::pack_bvh's:
//   [0]            header: node count, first triangle element, shadow slots, slot table's
//                  first element (u32 bit patterns)
//   [1 + 2k]       node k: min.xyz, prim_count (0: inner node, children at first_index, +1)
//   [2 + 2k]               max.xyz, first_index (leaf: its first triangle slot)
//   [base + 3j]    triangle slot j (leaf order): p0, p1, p2
//   [table + i]    x: light i's shadow slot (LTC_NO_SHADOW_SLOT: none), y: slot i's light
// A shadow slot is a light the denoised shadows keep sums for (the convex polygons).

// Twin: ltc_render::bvh::T_MIN.
const LTC_BVH_T_MIN: f32 = 1e-5;
// Twin: ltc_render::gpu::BVH_MAX_DEPTH (the CPU refuses deeper trees).
const LTC_BVH_STACK: u32 = 64u;

// Twin: ltc_render::bvh::ray_triangle (Möller–Trumbore, both faces), as a hit before t_max.
fn ltc_bvh_triangle_blocks(base: u32, o: vec3f, d: vec3f, t_max: f32) -> bool {
    let p0 = shadow_bvh[base].xyz;
    let e1 = shadow_bvh[base + 1u].xyz - p0;
    let e2 = shadow_bvh[base + 2u].xyz - p0;
    let h = cross(d, e2);
    let a = dot(e1, h);
    if (abs(a) < 1e-12) {
        return false;
    }
    let f = 1.0 / a;
    let s = o - p0;
    let u = f * dot(s, h);
    if (!(u >= 0.0 && u <= 1.0)) {
        return false;
    }
    let q = cross(s, e1);
    let v = f * dot(d, q);
    if (v < 0.0 || u + v > 1.0) {
        return false;
    }
    let t = f * dot(e2, q);
    return t > LTC_BVH_T_MIN && t < t_max;
}

// Whether nothing blocks o + t·d for T_MIN < t < t_max (d unit): a depth-first any-hit traversal
// that stops at the first blocker.
fn ltc_shadow_visible(o: vec3f, d: vec3f, t_max: f32) -> bool {
    let header = bitcast<vec4u>(shadow_bvh[0]);
    if (header.x == 0u || !(t_max > LTC_BVH_T_MIN)) {
        return true;
    }
    // A zero direction component gives an unbounded slab either way: its sign does not matter.
    let inv_d = 1.0 / select(d, vec3f(1e-30), abs(d) < vec3f(1e-30));
    var stack: array<u32, LTC_BVH_STACK>;
    var sp = 0u;
    var node = 0u;
    loop {
        let lo = shadow_bvh[1u + 2u * node];
        let hi = shadow_bvh[2u + 2u * node];
        let t0 = (lo.xyz - o) * inv_d;
        let t1 = (hi.xyz - o) * inv_d;
        let near = max(max(min(t0.x, t1.x), min(t0.y, t1.y)), max(min(t0.z, t1.z), 0.0));
        let far = min(min(max(t0.x, t1.x), max(t0.y, t1.y)), min(max(t0.z, t1.z), t_max));
        if (near <= far) {
            let count = bitcast<u32>(lo.w);
            let first = bitcast<u32>(hi.w);
            if (count == 0u) {
                // Inner node: the left child next, the right one later (a tree deeper than the
                // stack is refused by Renderer::prepare_shadows).
                stack[min(sp, LTC_BVH_STACK - 1u)] = first + 1u;
                sp += 1u;
                node = first;
                continue;
            }
            for (var j = 0u; j < count; j++) {
                if (ltc_bvh_triangle_blocks(header.y + 3u * (first + j), o, d, t_max)) {
                    return false;
                }
            }
        }
        if (sp == 0u) {
            break;
        }
        sp -= 1u;
        node = stack[min(sp, LTC_BVH_STACK - 1u)];
    }
    return true;
}

// Twin: ltc_render::gpu::NO_SHADOW_SLOT.
const LTC_NO_SHADOW_SLOT: u32 = 0xffffffffu;

// The number of shadow slots (denoised shadows).
fn shadow_slot_count() -> u32 {
    return bitcast<u32>(shadow_bvh[0].z);
}

// Light `i`'s shadow slot, or LTC_NO_SHADOW_SLOT.
fn shadow_slot(i: u32) -> u32 {
    if (shadow_slot_count() == 0u) {
        return LTC_NO_SHADOW_SLOT;
    }
    return bitcast<u32>(shadow_bvh[bitcast<u32>(shadow_bvh[0].w) + i].x);
}

// The light of shadow slot `k`.
fn shadow_slot_light(k: u32) -> u32 {
    return bitcast<u32>(shadow_bvh[bitcast<u32>(shadow_bvh[0].w) + k].y);
}

// shadow.wgsl's triangles of light `light` (`count` vertices): a convex light's are the fan of its
// vertices (ltc_fan_triangle), a concave one's the CPU sampler's triangulation that
// ltc_render::gpu::pack_bvh stores after the slot table (the table's z: first, w: count).
fn ltc_shadow_triangles(light: u32, count: u32) -> u32 {
    if (shadow_slot_count() == 0u) {
        return count - 2u;
    }
    let n = bitcast<u32>(shadow_bvh[bitcast<u32>(shadow_bvh[0].w) + light].w);
    return select(count - 2u, n, n > 0u);
}

fn ltc_shadow_triangle(light: u32, k: u32, count: u32) -> vec3u {
    if (shadow_slot_count() == 0u) {
        return ltc_fan_triangle(k, count);
    }
    let entry = shadow_bvh[bitcast<u32>(shadow_bvh[0].w) + light];
    if (bitcast<u32>(entry.w) == 0u) {
        return ltc_fan_triangle(k, count);
    }
    return bitcast<vec3u>(shadow_bvh[bitcast<u32>(entry.z) + k].xyz);
}
