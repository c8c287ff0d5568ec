// scene.wgsl — the forward shading pass, composed after ltc.wgsl, light_texture.wgsl and
// frame.wgsl (Frame, frame, lights).
//
// Pipeline specialization (ltc_render::PipelineKey → these override constants; the driver
// compiles one pipeline per key and drops the branches a constant disables):
override LTC_HORIZON: u32 = 0u;         // LTC_HORIZON_CLIP / _SPHERE / _SPHERE_TABLE
override LTC_EDGE: u32 = 0u;           // LTC_EDGE_POLYNOMIAL / _EXACT / _FAST (ltc_core::EdgeMode)
override LTC_DISNEY: bool = false;      // Disney-diffuse table instead of Lambert
override LTC_TWO_SIDED: bool = true;    // some light is two-sided
override LTC_TEXTURED: bool = false;    // some light is textured (prefiltered light textures)
override LTC_TILED: bool = false;       // light lists from the GPU tile pass (many lights)
override LTC_AREA_LIGHTS: bool = true;  // the scene has polygon lights
override LTC_POINT_LIGHTS: bool = false; // the scene has point lights
override LTC_CONVEX_QUADS: bool = true;  // some light takes the convex-quad path (LTC_LIGHT_CONVEX_QUAD)
override LTC_GENERAL_LIGHTS: bool = true; // some light takes the general path
override LTC_DEBUG_VIEW: u32 = 0u;      // 0 full, 1 specular, 2 diffuse, 3 normal, 4 light count

// Twin: ltc_render::gpu::GpuPointLight.
struct PointLight {
    position: vec4f,
    intensity: vec4f,
}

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

// Per-draw light lists (CPU culling), indexed by draw.light_offset.
@group(1) @binding(2) var<storage, read> light_indices: array<u32>;
// Per-tile light lists (GPU culling, cull.wgsl): tile t holds its count at t·(capacity+1),
// followed by the indices.
@group(1) @binding(3) var<storage, read> tile_lights: array<u32>;
@group(1) @binding(4) var<storage, read> point_lights: array<PointLight>;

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

// Can the light reach this point at all? The per-fragment cull (the per-draw and per-tile culls
// are coarser versions of it): beyond the light's range, or (one-sided) the point on or behind
// the light's plane; the per-path code then skips lights wholly on or below the tangent plane.
// Not a twin: it only skips lights whose ltc_shade_light result is 0 (up to the LTC's
// below-horizon leak, see the crate docs). Reads the light's fields from storage (no copy).
fn light_in_range(index: u32, p: vec3f, two_sided: bool) -> bool {
    let range = lights[index].range;
    let bounds = lights[index].bounds;
    if (range >= 0.0 && distance(bounds.xyz, p) - bounds.w > range) {
        return false;
    }
    return two_sided || dot(lights[index].normal.xyz, p - lights[index].vertices[0].xyz) > 0.0;
}

// Some vertex of the (general) light above the tangent plane.
fn light_above_horizon(light: LtcLight, p: vec3f, n: vec3f) -> bool {
    let count = min(light.count, LTC_MAX_VERTICES);
    for (var i = 0u; i < count; i++) {
        if (dot(light.vertices[i].xyz - p, n) > 0.0) {
            return true;
        }
    }
    return false;
}

struct Accum {
    specular: vec3f,
    diffuse: vec3f,
    count: u32,
}

fn shade_area(acc: ptr<function, Accum>, prep: LtcPrepared, index: u32, p: vec3f, n: vec3f, m: LtcMaterial) {
    let flags = lights[index].flags;
    let two_sided = LTC_TWO_SIDED && (flags & LTC_LIGHT_TWO_SIDED) != 0u;
    if (!light_in_range(index, p, two_sided)) {
        return;
    }
    var s: LtcShaded;
    let textured = LTC_TEXTURED && (flags & LTC_LIGHT_TEXTURED) != 0u;
    // The light's class: the same for every fragment of a draw that sees this light, so the
    // branch is uniform in practice; each path exists only if the scene has such a light.
    if (LTC_CONVEX_QUADS && (flags & LTC_LIGHT_CONVEX_QUAD) != 0u && !textured) {
        // Four vertices read by constant index from storage (a triangle repeats vertex 0).
        let v0 = lights[index].vertices[0].xyz;
        let v1 = lights[index].vertices[1].xyz;
        let v2 = lights[index].vertices[2].xyz;
        let v3 = select(lights[index].vertices[3].xyz, v0, lights[index].count < 4u);
        if (!(dot(v0 - p, n) > 0.0 || dot(v1 - p, n) > 0.0 || dot(v2 - p, n) > 0.0 || dot(v3 - p, n) > 0.0)) {
            return;
        }
        let q = LtcQuad(array<vec3f, 4>(v0, v1, v2, v3));
        s = ltc_shade_convex_quad(prep, q, lights[index].normal.xyz, lights[index].radiance.xyz, two_sided, m, LTC_HORIZON, LTC_EDGE, LTC_DISNEY);
    } else if (LTC_GENERAL_LIGHTS) {
        let light = lights[index];
        if (!light_above_horizon(light, p, n)) {
            return;
        }
        if (textured) {
            // Heitz et al. 2016 §5.3: each lobe × the prefiltered texture where its form-factor
            // vector points on the light (light.texture = its index in ltc_light_textures).
            let tex = ltc_light_textures[light.texture];
            s = ltc_shade_textured_light(prep, light, tex, m, LTC_HORIZON, LTC_EDGE, LTC_DISNEY, LTC_TWO_SIDED);
        } else {
            s = ltc_shade_light(prep, light, m, LTC_HORIZON, LTC_EDGE, LTC_DISNEY, LTC_TWO_SIDED);
        }
    } else {
        return;
    }
    (*acc).specular += s.specular;
    (*acc).diffuse += s.diffuse;
    (*acc).count += 1u;
}

// The point-light floor of the benchmark (ltc_shade_point_light).
fn shade_point(acc: ptr<function, Accum>, light: PointLight, p: vec3f, n: vec3f, v: vec3f, m: LtcMaterial) {
    let d = light.position.xyz - p;
    if (dot(n, d) <= 0.0) {
        return;
    }
    let s = ltc_shade_point_light(light.position.xyz, light.intensity.xyz, p, n, v, m);
    (*acc).specular += s.specular;
    (*acc).diffuse += s.diffuse;
    (*acc).count += 1u;
}

@fragment
fn fs_main(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4f {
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
    let p = in.world;
    let v = normalize(frame.camera_position.xyz - p);
    let roughness = clamp(material.roughness * mr.y, 0.0, 1.0);
    let metallic = clamp(material.metallic * mr.z, 0.0, 1.0);
    let m = LtcMaterial(base.xyz, metallic, roughness, material.dielectric_f0);

    var acc: Accum;
    acc.specular = vec3f(0.0);
    acc.diffuse = vec3f(0.0);
    acc.count = 0u;
    if (LTC_AREA_LIGHTS) {
        let prep = ltc_prepare(p, n, v, roughness, LTC_DISNEY);
        if (LTC_TILED) {
            let tile = vec2u(in.clip.xy) / frame.tile_size;
            let t = min(tile.y, frame.tiles_y - 1u) * frame.tiles_x + min(tile.x, frame.tiles_x - 1u);
            let start = t * (frame.tile_capacity + 1u);
            let count = min(tile_lights[start], frame.tile_capacity);
            for (var i = 0u; i < count; i++) {
                shade_area(&acc, prep, tile_lights[start + 1u + i], p, n, m);
            }
        } else {
            for (var i = 0u; i < draw.light_count; i++) {
                shade_area(&acc, prep, light_indices[draw.light_offset + i], p, n, m);
            }
        }
    }
    if (LTC_POINT_LIGHTS) {
        for (var i = 0u; i < frame.point_light_count; i++) {
            shade_point(&acc, point_lights[i], p, n, v, m);
        }
    }
    var color = acc.specular + acc.diffuse + emissive;
    switch LTC_DEBUG_VIEW {
        case 1u: { color = acc.specular; }
        case 2u: { color = acc.diffuse; }
        case 3u: { color = n * 0.5 + 0.5; }
        case 4u: { color = vec3f(f32(acc.count) / max(f32(frame.area_light_count + frame.point_light_count), 1.0)); }
        default: {}
    }
    return vec4f(color, 1.0);
}
