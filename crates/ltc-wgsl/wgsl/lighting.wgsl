// lighting.wgsl — every light of an LtcLighting layer at one shading point: the function an
// engine's material calls (ltc_shade_lights). Composed after ltc.wgsl and light_texture.wgsl by
// ltc_wgsl::lighting_source, which also declares the layer's bindings (ltc_wgsl::LIGHTING_BINDINGS:
// the tables, the light-texture pyramids, ltc_lights and ltc_lighting) for the caller's group.
//
// Each light takes the path of its class (ltc_shade_stored_light, which ltc-render's own forward
// pass calls too): convex triangles and quads the register-resident convex-quad path (textured
// ones its textured variant, ltc_shade_textured_quad), shape lights the shape path, every other
// light the general one (textured: ltc_shade_textured_light); a light out of range or wholly
// below the tangent plane is skipped. The sum runs in light order.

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

// The light paths a caller compiles in (bits of `paths` below). ltc_shade_lights passes
// LTC_PATHS_ALL; ltc-render's forward pass passes the bits of its pipeline key (override
// constants), so the driver removes the paths a scene does not use.
const LTC_PATH_TWO_SIDED: u32 = 1u;     // two-sided lights may occur
const LTC_PATH_TEXTURED: u32 = 2u;      // textured lights may occur
const LTC_PATH_CONVEX_QUADS: u32 = 4u;  // convex triangles and quads take the quad path (textured: with LTC_PATH_TEXTURED)
const LTC_PATH_GENERAL: u32 = 8u;       // every other light takes the general path
const LTC_PATH_DISKS: u32 = 16u;        // disk and ellipse lights (shapes.wgsl)
const LTC_PATH_SPHERES: u32 = 32u;      // sphere lights
const LTC_PATH_LINES: u32 = 64u;        // line lights
const LTC_PATH_TUBES: u32 = 128u;       // tube lights
const LTC_PATH_SHAPES: u32 = 240u;      // every shape kind
const LTC_PATH_TEXTURED_GENERAL: u32 = 256u; // textured lights the general path takes (not convex quads), with LTC_PATH_TEXTURED
const LTC_PATH_TEXTURE_SAMPLER: u32 = 512u; // light textures through the atlas's sampler (else the exact bilinear from ltc_light_texels)
const LTC_PATH_ELLIPSES: u32 = 1024u; // with LTC_PATH_DISKS: some disk is not a circle (the identity lobe's cone; else a circle's closed forms only)
const LTC_PATHS_ALL: u32 = 2047u;

// Is `p` within light `i`'s range (none when range < 0)? Beyond it the light is ignored.
fn ltc_light_within_range(i: u32, p: vec3f) -> bool {
    let range = ltc_lights[i].range;
    if (range >= 0.0) {
        // Read only for a light with a range (the branch is the same for every lane).
        let bounds = ltc_lights[i].bounds;
        return distance(bounds.xyz, p) - bounds.w <= range;
    }
    return true;
}

// Can light `i` reach `p` at all? Beyond the light's range (range ≥ 0), or, one-sided, `p` on
// or behind the light's plane: then its result is 0 and it is skipped. Reads the light's fields
// from storage (no copy of the light).
fn ltc_light_in_range(i: u32, p: vec3f, two_sided: bool) -> bool {
    if (!ltc_light_within_range(i, p)) {
        return false;
    }
    return two_sided || dot(ltc_lights[i].normal.xyz, p - ltc_lights[i].vertices[0].xyz) > 0.0;
}

// Light `i` of ltc_lights at the prepared point (normal `n`), with the given horizon, edge and
// diffuse modes and `paths` (LTC_PATH_* bits): the one per-light function of ltc's WGSL, used by
// ltc_shade_lights and by ltc-render's forward pass. Each light takes the path of its class: a
// branch on its flags, the same for every fragment that sees it. A light out of range or wholly
// below the tangent plane gives 0.
fn ltc_shade_stored_light(prep: LtcPrepared, i: u32, n: vec3f, m: LtcMaterial, horizon: u32, edge: u32, disney: bool, paths: u32) -> LtcShaded {
    let flags = ltc_lights[i].flags;
    let p = prep.position;
    let two_sided = (paths & LTC_PATH_TWO_SIDED) != 0u && (flags & LTC_LIGHT_TWO_SIDED) != 0u;
    let none = LtcShaded(vec3f(0.0), vec3f(0.0));
    // The range only, not ltc_light_in_range's facing test: every path gives a one-sided light
    // seen from behind 0 by itself (the convex-quad paths through the integral's sign, the
    // general path and the disk through their facing), and the test's normal read, dot product
    // and branch cost 18% of a 16-light frame (lights bench, docs/BENCHMARKS.md). Tiles and
    // draws are culled by facing before (cull.wgsl, ltc_render::culling).
    if (!ltc_light_within_range(i, p)) {
        return none;
    }
    let shape = (flags >> LTC_LIGHT_SHAPE_SHIFT) & 7u;
    if (shape != 0u) {
        if ((paths & LTC_PATH_SHAPES) == 0u) {
            return none;
        }
        return ltc_shade_stored_shape(prep, i, shape, m, horizon, edge, disney, paths);
    }
    let textured = (paths & LTC_PATH_TEXTURED) != 0u && (flags & LTC_LIGHT_TEXTURED) != 0u;
    let sampler_path = (paths & LTC_PATH_TEXTURE_SAMPLER) != 0u;
    if ((paths & LTC_PATH_CONVEX_QUADS) != 0u && (flags & LTC_LIGHT_CONVEX_QUAD) != 0u) {
        // Four vertices read by constant index from storage (a triangle repeats vertex 0, as
        // LTC_LIGHT_CONVEX_QUAD requires: no count is read).
        let v0 = ltc_lights[i].vertices[0].xyz;
        let v1 = ltc_lights[i].vertices[1].xyz;
        let v2 = ltc_lights[i].vertices[2].xyz;
        let v3 = ltc_lights[i].vertices[3].xyz;
        if (!(dot(v0 - p, n) > 0.0 || dot(v1 - p, n) > 0.0 || dot(v2 - p, n) > 0.0 || dot(v3 - p, n) > 0.0)) {
            return none;
        }
        let q = LtcQuad(array<vec3f, 4>(v0, v1, v2, v3));
        let normal = ltc_lights[i].normal.xyz;
        let radiance = ltc_lights[i].radiance.xyz;
        if (textured) {
            return ltc_shade_textured_quad(prep, q, normal, radiance, two_sided, ltc_lights[i].texture, m, horizon, edge, disney, sampler_path);
        }
        return ltc_shade_convex_quad(prep, q, normal, radiance, two_sided, m, horizon, edge, disney);
    }
    if ((paths & LTC_PATH_GENERAL) == 0u) {
        return none;
    }
    let light = ltc_lights[i];
    var above = false;
    for (var k = 0u; k < min(light.count, LTC_MAX_VERTICES); k++) {
        above = above || dot(light.vertices[k].xyz - p, n) > 0.0;
    }
    if (!above) {
        return none;
    }
    let sided = (paths & LTC_PATH_TWO_SIDED) != 0u;
    if (textured && (paths & LTC_PATH_TEXTURED_GENERAL) != 0u) {
        // Heitz et al. 2016 §5.3: each lobe × the prefiltered texture where its form-factor
        // vector points on the light (light.texture = its index in ltc_light_textures). Its
        // own bit: a scene whose textured lights are all convex quads compiles it out.
        return ltc_shade_textured_light(prep, light, ltc_light_textures[light.texture], m, horizon, edge, disney, sided, sampler_path);
    }
    return ltc_shade_light(prep, light, m, horizon, edge, disney, sided);
}

// The parameters of shape light `i` (kind `shape`, stored at vertices[LTC_SHAPE_SLOT..]), read
// from storage by constant index.
fn ltc_stored_shape_params(i: u32, shape: u32) -> LtcShapeParams {
    let p0 = ltc_lights[i].vertices[LTC_SHAPE_SLOT];
    let p1 = ltc_lights[i].vertices[LTC_SHAPE_SLOT + 1u].xyz;
    let p2 = ltc_lights[i].vertices[LTC_SHAPE_SLOT + 2u].xyz;
    return LtcShapeParams(shape, p0.xyz, p1, p2, ltc_lights[i].normal.xyz, p0.w);
}

// Shape light `i` (kind `shape`) through shapes.wgsl's ltc_shade_shape.
fn ltc_shade_stored_shape(prep: LtcPrepared, i: u32, shape: u32, m: LtcMaterial, horizon: u32, edge: u32, disney: bool, paths: u32) -> LtcShaded {
    let two_sided = (ltc_lights[i].flags & LTC_LIGHT_TWO_SIDED) != 0u;
    let s = ltc_stored_shape_params(i, shape);
    return ltc_shade_shape(prep, s, ltc_lights[i].radiance.xyz, two_sided, m, horizon, edge, disney, paths);
}

// Every light of the layer at `position` (normal `normal`, unit view direction `view` towards
// the eye, material `m`): specular and diffuse radiance, linear RGB. Twin: the sum over lights of
// ltc_core::shade / shade_textured.
fn ltc_shade_lights(position: vec3f, normal: vec3f, view: vec3f, m: LtcMaterial) -> LtcShaded {
    let prep = ltc_prepare(position, normal, view, m.roughness, ltc_lighting.disney != 0u);
    var out = LtcShaded(vec3f(0.0), vec3f(0.0));
    let count = min(ltc_lighting.light_count, ltc_light_capacity());
    for (var i = 0u; i < count; i++) {
        let s = ltc_shade_stored_light(prep, i, normal, m, ltc_lighting.horizon, ltc_lighting.edge, ltc_lighting.disney != 0u, LTC_PATHS_ALL);
        out.specular += s.specular;
        out.diffuse += s.diffuse;
    }
    return out;
}
