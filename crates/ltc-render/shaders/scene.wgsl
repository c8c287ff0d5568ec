// scene.wgsl — the forward shading pass, composed after ltc-wgsl's lighting source (ltc.wgsl,
// light_texture.wgsl, lighting.wgsl and the LtcLighting group's bindings in group 0) and
// frame.wgsl (Frame, frame).
//
// Pipeline specialization (ltc_render::PipelineKey → these override constants; the driver
// compiles one pipeline per key and drops the branches a constant disables):
override LTC_HORIZON: u32 = 0u;         // LTC_HORIZON_CLIP / _SPHERE / _SPHERE_TABLE
override LTC_EDGE: u32 = 0u;           // LTC_EDGE_POLYNOMIAL / _EXACT / _FAST (ltc_core::EdgeMode)
override LTC_DISNEY: bool = false;      // Disney-diffuse table instead of Lambert
override LTC_TWO_SIDED: bool = true;    // some light is two-sided
override LTC_TEXTURED: bool = false;    // some light is textured (prefiltered light textures)
override LTC_TEXTURED_GENERAL: bool = false; // some textured light is not a convex quad (the general textured path)
override LTC_TEXTURE_SAMPLER: bool = true; // light textures through the light atlas's sampler (else the exact bilinear)
override LTC_TILED: bool = false;       // light lists from the GPU tile pass (many lights)
override LTC_AREA_LIGHTS: bool = true;  // the scene has polygon lights
override LTC_POINT_LIGHTS: bool = false; // the scene has point lights
override LTC_CONVEX_QUADS: bool = true;  // some light takes the convex-quad path (LTC_LIGHT_CONVEX_QUAD)
override LTC_GENERAL_LIGHTS: bool = true; // some light takes the general path
override LTC_DISKS: bool = false;        // some light is a disk (or ellipse)
override LTC_ELLIPSES: bool = false;     // with LTC_DISKS: some disk is not a circle
override LTC_SPHERES: bool = false;      // some light is a sphere
override LTC_LINES: bool = false;        // some light is a line
override LTC_TUBES: bool = false;        // some light is a tube
override LTC_SHADOWS: bool = false;      // area-light shadows (RenderSettings::shadows, shadow.wgsl + bvh.wgsl)
override LTC_SHADOWS_DENOISED: bool = false; // with LTC_SHADOWS: the ratios from the estimate pass's sums, accumulated or denoised (shadow_estimate.wgsl, denoise.wgsl)
override LTC_DEBUG_VIEW: u32 = 0u;      // 0 full, 1 specular, 2 diffuse, 3 normal, 4 light count, 5 shadow ratio

// Twin: ltc_render::gpu::GpuMaterial.
struct Material {
    base_color: vec4f,
    emissive: vec4f,
    metallic: f32,
    roughness: f32,
    normal_scale: f32,
    dielectric_f0: f32,
    flags: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

// Twin: ltc_render::gpu::GpuDraw.
struct Draw {
    model: mat4x4f,
    normal_matrix: mat4x4f,
    light_offset: u32,
    light_count: u32,
    _pad0: u32,
    _pad1: u32,
}

const MATERIAL_NORMAL_MAP: u32 = 1u;
const MATERIAL_DOUBLE_SIDED: u32 = 2u;

// The frame group's light lists and point lights (group 1) are declared by the composer with
// their accessors light_index(k), tile_light(k) and point_light(i): storage buffers, or uniform
// arrays on WebGL2-class devices (ltc_render::shaders::LightStorage).

@group(2) @binding(0) var<uniform> material: Material;
@group(2) @binding(1) var base_color_tex: texture_2d<f32>;
@group(2) @binding(2) var metallic_roughness_tex: texture_2d<f32>;
@group(2) @binding(3) var normal_tex: texture_2d<f32>;
@group(2) @binding(4) var emissive_tex: texture_2d<f32>;
@group(2) @binding(5) var material_sampler: sampler;

@group(3) @binding(0) var<uniform> draw: Draw;

// Twin: ltc_render::gpu::GpuVertex.
struct VsIn {
    @location(0) position: vec3f,
    @location(1) normal: vec3f,
    @location(2) uv: vec2f,
    @location(3) tangent: vec4f,
}

struct VsOut {
    // Invariant: the depth prepass and the shading pass must produce identical depths.
    @builtin(position) @invariant clip: vec4f,
    @location(0) world: vec3f,
    @location(1) normal: vec3f,
    @location(2) uv: vec2f,
    @location(3) tangent: vec4f,
}

@vertex
fn vs_main(in: VsIn) -> VsOut {
    var out: VsOut;
    let world = draw.model * vec4f(in.position, 1.0);
    out.world = world.xyz;
    out.normal = (draw.normal_matrix * vec4f(in.normal, 0.0)).xyz;
    out.tangent = vec4f((draw.model * vec4f(in.tangent.xyz, 0.0)).xyz, in.tangent.w);
    out.uv = in.uv;
    out.clip = frame.view_proj * world;
    return out;
}

struct Accum {
    specular: vec3f,
    diffuse: vec3f,
    count: u32,
    unshadowed: vec3f, // specular + diffuse before the shadow ratios (the shadow-ratio view)
}

// The pipeline key's light paths as ltc_shade_stored_light's LTC_PATH_* bits (constants once the
// pipeline is specialized: the driver drops the paths the scene does not have).
fn key_paths() -> u32 {
    return select(0u, LTC_PATH_TWO_SIDED, LTC_TWO_SIDED) | select(0u, LTC_PATH_TEXTURED, LTC_TEXTURED)
        | select(0u, LTC_PATH_TEXTURED_GENERAL, LTC_TEXTURED_GENERAL)
        | select(0u, LTC_PATH_TEXTURE_SAMPLER, LTC_TEXTURE_SAMPLER)
        | select(0u, LTC_PATH_CONVEX_QUADS, LTC_CONVEX_QUADS) | select(0u, LTC_PATH_GENERAL, LTC_GENERAL_LIGHTS)
        | select(0u, LTC_PATH_DISKS, LTC_DISKS) | select(0u, LTC_PATH_SPHERES, LTC_SPHERES)
        | select(0u, LTC_PATH_LINES, LTC_LINES) | select(0u, LTC_PATH_TUBES, LTC_TUBES)
        | select(0u, LTC_PATH_ELLIPSES, LTC_ELLIPSES);
}

// Where a pixel's shadow rays leave from (just off its surface, on the side the eye sees), its
// index y·width + x (the pixel word of its seed) and the strategies its material's samples are
// dealt to (ltc_shadow_strategies).
struct ShadowOrigin {
    origin: vec3f,
    pixel: u32,
    strategies: u32,
}

// RenderSettings::shadows: an area light's lobes × their visible fractions
// (ltc-wgsl's shadow.wgsl through this scene's BVH, shadow_lights.wgsl's dispatch). Twin:
// ltc_render::cpu::render_shadowed (ltc_core::shadow::shadow_sums / shape_shadow_sums(..)
// .ratio().apply): the same seed per pixel and light, the same numbers; a light whose rays are
// all unblocked keeps its unshadowed value bit for bit.
fn shadow_area(s: LtcShaded, prep: LtcPrepared, i: u32, sh: ShadowOrigin) -> LtcShaded {
    let lit = any(s.specular != vec3f(0.0)) || any(s.diffuse != vec3f(0.0));
    if (!lit) {
        return s; // unlit: nothing to shadow
    }
    if (LTC_SHADOWS_DENOISED) {
        // The ratios of the denoised sums of this pixel and light (exactly 1 where no ray was
        // blocked around it: the numerator's sums are then the denominator's).
        let slot = shadow_slot(i);
        if (slot == LTC_NO_SHADOW_SLOT) {
            return s;
        }
        let r = ltc_shadow_ratio_from_sums(shadow_sums(slot, sh.pixel));
        return LtcShaded(s.specular * r.x, s.diffuse * r.y);
    }
    let seed = ltc_shadow_pixel_seed(frame.shadow_seed, sh.pixel, i);
    let shapes = (key_paths() & LTC_PATH_SHAPES) != 0u;
    var st = shadow_light_estimate(prep, i, sh.origin, seed, frame.shadow_samples, sh.strategies, shapes);
    let r = ltc_shadow_finish(&st);
    if (r.blocked == 0u) {
        return s;
    }
    return LtcShaded(s.specular * r.specular, s.diffuse * r.diffuse);
}

// Light `index` through ltc-wgsl's per-light function (lighting.wgsl), the one an engine's
// material calls through ltc_shade_lights; a light counts (debug view) when it contributes.
fn shade_area(acc: ptr<function, Accum>, prep: LtcPrepared, index: u32, n: vec3f, m: LtcMaterial, sh: ShadowOrigin) {
    var s = ltc_shade_stored_light(prep, index, n, m, LTC_HORIZON, LTC_EDGE, LTC_DISNEY, key_paths());
    (*acc).unshadowed += s.specular + s.diffuse;
    if (LTC_SHADOWS) {
        s = shadow_area(s, prep, index, sh);
    }
    (*acc).specular += s.specular;
    (*acc).diffuse += s.diffuse;
    (*acc).count += select(0u, 1u, any(s.specular + s.diffuse > vec3f(0.0)));
}

// A point light (ltc_shade_point_light; the point-light floor of the benchmark). With
// RenderSettings::shadows its one shadow ray decides (a hard shadow, exact: no estimate), aimed
// as the area lights' rays are, from the offset origin at the point just short of the light.
// Twin: ltc_render::cpu's point lights.
fn shade_point(acc: ptr<function, Accum>, light: PointLight, p: vec3f, n: vec3f, v: vec3f, m: LtcMaterial, sh: ShadowOrigin) {
    let d = light.position.xyz - p;
    if (dot(n, d) <= 0.0) {
        return;
    }
    let s = ltc_shade_point_light(light.position.xyz, light.intensity.xyz, p, n, v, m);
    (*acc).unshadowed += s.specular + s.diffuse;
    if (LTC_SHADOWS) {
        let seg = p + d * (1.0 - LTC_SHADOW_RAY_SHRINK) - sh.origin;
        let len = length(seg);
        if (len > 0.0 && !ltc_shadow_visible(sh.origin, seg / len, len)) {
            return;
        }
    }
    (*acc).specular += s.specular;
    (*acc).diffuse += s.diffuse;
    (*acc).count += 1u;
}

// What the fragment stages need of the surface under a fragment.
struct Surface {
    p: vec3f,
    n: vec3f,
    v: vec3f,
    m: LtcMaterial,
    emissive: vec3f,
    // Where shadow rays leave from, relative to p: just off the triangle's plane (from the
    // position's screen derivatives), towards the eye, by a scene-scaled epsilon (the CPU's
    // offset: cpu::shade_ray).
    shadow_offset: vec3f,
}

// The shading normal (normal map applied), material and view of a fragment. Called first in the
// entry points: its derivatives need uniform control flow.
fn surface(in: VsOut, front: bool) -> Surface {
    let geo = ltc_normalize_or_zero(cross(dpdx(in.world), dpdy(in.world)));
    var n = normalize(in.normal);
    if (!front) {
        n = -n; // a double-sided material seen from behind (single-sided ones are culled)
    }
    let base = material.base_color * textureSample(base_color_tex, material_sampler, in.uv);
    let mr = textureSample(metallic_roughness_tex, material_sampler, in.uv);
    let tn_raw = textureSample(normal_tex, material_sampler, in.uv).xyz;
    let emissive = material.emissive.xyz * textureSample(emissive_tex, material_sampler, in.uv).xyz;
    if ((material.flags & MATERIAL_NORMAL_MAP) != 0u) {
        // Tangent space from the interpolated tangent, Gram–Schmidt against the normal.
        var t = in.tangent.xyz - n * dot(n, in.tangent.xyz);
        let tl = length(t);
        if (tl > 1e-8) {
            t = t / tl;
            var sgn = in.tangent.w;
            if (!front) {
                sgn = -sgn;
            }
            let b = cross(n, t) * sgn;
            var tn = tn_raw * 2.0 - 1.0;
            tn = vec3f(tn.xy * material.normal_scale, tn.z);
            n = normalize(t * tn.x + b * tn.y + n * tn.z);
        }
    }
    var sf: Surface;
    sf.p = in.world;
    sf.n = n;
    sf.v = normalize(frame.camera_position.xyz - sf.p);
    let roughness = clamp(material.roughness * mr.y, 0.0, 1.0);
    let metallic = clamp(material.metallic * mr.z, 0.0, 1.0);
    sf.m = LtcMaterial(base.xyz, metallic, roughness, material.dielectric_f0);
    sf.emissive = emissive;
    let side = select(-1.0, 1.0, dot(geo, sf.v) >= 0.0);
    let p = sf.p;
    sf.shadow_offset = geo * side * (1e-4 * (1.0 + max(max(abs(p.x), abs(p.y)), abs(p.z))));
    return sf;
}

// Denoised shadows' G-buffer (ltc_render::passes::shadow_passes): what shadow_estimate.wgsl
// needs of each pixel's surface.
// (The position comes from the pass's depth buffer.)
struct GBufferOut {
    @location(0) normal: vec4f,        // shading normal (0: no surface), roughness
    @location(1) shadow_offset: vec4f, // Surface::shadow_offset, ltc_shadow_strategies (2 or 3)
}

@fragment
fn fs_gbuffer(in: VsOut, @builtin(front_facing) front: bool) -> GBufferOut {
    let sf = surface(in, front);
    return GBufferOut(vec4f(sf.n, sf.m.roughness), vec4f(sf.shadow_offset, f32(ltc_shadow_strategies(sf.m))));
}

@fragment
fn fs_main(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4f {
    let sf = surface(in, front);
    let p = sf.p;
    let n = sf.n;
    let v = sf.v;
    let m = sf.m;
    let roughness = m.roughness;
    let emissive = sf.emissive;

    var acc: Accum;
    acc.specular = vec3f(0.0);
    acc.diffuse = vec3f(0.0);
    acc.count = 0u;
    acc.unshadowed = vec3f(0.0);
    var sh: ShadowOrigin;
    if (LTC_SHADOWS) {
        sh.origin = p + sf.shadow_offset;
        sh.pixel = u32(in.clip.y) * u32(frame.viewport.x) + u32(in.clip.x);
        sh.strategies = ltc_shadow_strategies(m);
    }
    if (LTC_AREA_LIGHTS) {
        let prep = ltc_prepare(p, n, v, roughness, LTC_DISNEY);
        if (LTC_TILED) {
            let tile = vec2u(in.clip.xy) / frame.tile_size;
            let t = min(tile.y, frame.tiles_y - 1u) * frame.tiles_x + min(tile.x, frame.tiles_x - 1u);
            let start = t * (frame.tile_capacity + 1u);
            let count = min(tile_light(start), frame.tile_capacity);
            for (var i = 0u; i < count; i++) {
                shade_area(&acc, prep, tile_light(start + 1u + i), n, m, sh);
            }
        } else {
            for (var i = 0u; i < draw.light_count; i++) {
                shade_area(&acc, prep, light_index(draw.light_offset + i), n, m, sh);
            }
        }
    }
    if (LTC_POINT_LIGHTS) {
        for (var i = 0u; i < frame.point_light_count; i++) {
            shade_point(&acc, point_light(i), p, n, v, m, sh);
        }
    }
    var color = acc.specular + acc.diffuse + emissive;
    switch LTC_DEBUG_VIEW {
        case 1u: { color = acc.specular; }
        case 2u: { color = acc.diffuse; }
        case 3u: { color = n * 0.5 + 0.5; }
        case 4u: { color = vec3f(f32(acc.count) / max(f32(frame.area_light_count + frame.point_light_count), 1.0)); }
        case 5u: {
            // The lights' visible fraction: shadowed over unshadowed reflected light (RGB sums).
            let u = dot(acc.unshadowed, vec3f(1.0));
            color = vec3f(select(1.0, dot(acc.specular + acc.diffuse, vec3f(1.0)) / u, u > 0.0));
        }
        default: {}
    }
    return vec4f(color, 1.0);
}
