// light_texture.wgsl — prefiltered light textures (Heitz et al. 2016 §5.3), composed after
// ltc.wgsl by the shaders that shade or draw textured lights (scene.wgsl, lights.wgsl, the
// texture conformance kernel). The four pyramid bindings it reads (ltc_light_textures,
// ltc_light_texels, ltc_light_atlas and its sampler) are generated for the caller's group and
// first binding from ltc_wgsl::LIGHT_TEXTURE_BINDINGS, with ltc_light_atlas_bilinear, the one
// function that samples the atlas (ltc_wgsl::light_texture_source composes them).
//
// Every textured light's pyramid is held twice, written by the compute prefilter
// (prefilter.wgsl):
// * in one storage buffer of vec4f texels (rgb; w is the prefilter's coverage flag): level k of
//   a light is `width × height` texels from `offset`, exactly ltc_core::texture::Level, sampled
//   by the same bilinear/trilinear arithmetic as ltc_core::texture::LightTexture::sample: the
//   exact path, the conformance reference;
// * in one RGBA float texture, the atlas: level k of a light is a `width × height` region at
//   its corner, read with one hardware-filtered sample per level (the sampler path, the
//   default: LTC_PATH_TEXTURE_SAMPLER). The ⅓-resolution levels are no mip chain, so the
//   trilinear's blend between two levels stays in the shader; the region's clamp reproduces the
//   exact path's clamp-to-edge, and the two differ by the hardware's weight precision and the
//   atlas's format (ltc_render::light_texture::Atlas gives the measured bound). A level's region
//   is computed from level 0's (ltc_atlas_level), not read from the level table: the lobe's
//   level differs from lane to lane, and a run-time-indexed read of the table is a per-lane
//   load (docs/BENCHMARKS.md, "Textured lights").

// Twin: ltc_core::texture's level bound — ltc_render::light_texture::MAX_LEVELS.
const LTC_MAX_TEXTURE_LEVELS: u32 = 12u;

// One textured light's texture. Twin: ltc_render::light_texture::GpuLightTexture (256 bytes).
struct LtcLightTexture {
    // World-space TextureFrame: origin (xyz), w = σ of level 0 in uv units (Level::sigma).
    origin: vec4f,
    // u_axis (xyz); w unused.
    u_axis: vec4f,
    // v_axis (xyz); w unused.
    v_axis: vec4f,
    level_count: u32,
    _pad: u32,
    // 1 / the atlas's size in texels (the sampler path's uv scale).
    atlas_texel: vec2f,
    // Per level: x = first texel in ltc_light_texels, y = width, z = height, w = its region's
    // corner in ltc_light_atlas, x | y << 16.
    levels: array<vec4u, LTC_MAX_TEXTURE_LEVELS>,
}

fn ltc_texel(level: vec4u, x: u32, y: u32) -> vec3f {
    return ltc_light_texels[level.x + y * level.y + x].xyz;
}

// Twin: ltc_core::texture's `bilinear` (uv clamped to [0,1]², texel centres at (i + ½)/size,
// indices clamped to the level; glam's lerp a·(1 − s) + b·s).
fn ltc_texture_bilinear(level: vec4u, uv: vec2f) -> vec3f {
    let p = clamp(uv, vec2f(0.0), vec2f(1.0)) * vec2f(f32(level.y), f32(level.z)) - 0.5;
    let i0 = floor(p);
    let f = p - i0;
    let x0 = min(u32(max(i0.x, 0.0)), level.y - 1u);
    let x1 = min(u32(max(i0.x + 1.0, 0.0)), level.y - 1u);
    let y0 = min(u32(max(i0.y, 0.0)), level.z - 1u);
    let y1 = min(u32(max(i0.y + 1.0, 0.0)), level.z - 1u);
    let top = ltc_texel(level, x0, y0) * (1.0 - f.x) + ltc_texel(level, x1, y0) * f.x;
    let bottom = ltc_texel(level, x0, y1) * (1.0 - f.x) + ltc_texel(level, x1, y1) * f.x;
    return top * (1.0 - f.y) + bottom * f.y;
}

// The bilinear of one level at `uv`: `sampler_path` true, one hardware-filtered sample of its
// atlas region (`atlas_texel` = 1 / the atlas's size), its uv clamped as ltc_texture_bilinear's
// to [0,1]² and then to the outer texels' centres, so that no neighbouring region leaks in and
// the borders clamp to the edge as the exact path's do; false, ltc_texture_bilinear.
fn ltc_texture_level(level: vec4u, atlas_texel: vec2f, uv: vec2f, sampler_path: bool) -> vec3f {
    if (sampler_path) {
        let size = vec2f(f32(level.y), f32(level.z));
        let p = clamp(clamp(uv, vec2f(0.0), vec2f(1.0)) * size, vec2f(0.5), size - 0.5);
        let corner = vec2f(f32(level.w & 0xffffu), f32(level.w >> 16u));
        return ltc_light_atlas_bilinear((corner + p) * atlas_texel);
    }
    return ltc_texture_bilinear(level, uv);
}

// Level `k`'s entry of a pyramid's level table as the sampler path needs it (y = width, z =
// height, w = its atlas corner, x | y << 16; x, the exact path's first texel, is 0), computed
// from level 0's entry `l0`: level j is ⌈w0/3^j⌉ × ⌈h0/3^j⌉ (⌈⌈w/3⌉/3⌉ = ⌈w/9⌉), the coarser
// levels in a row below level 0 (w0 ≥ h0) or a column beside it, one after the other. Twin:
// ltc_render::light_texture::level_region (the same f32 arithmetic; exact: 3^j is, and for
// sizes below 2^23 a quotient's rounding cannot cross an integer), the layout Atlas::pack uses.
// The loop's trip count is a constant: the compiler unrolls it, and no table is read per lane.
fn ltc_atlas_level(l0: vec4u, k: u32) -> vec4u {
    let below = l0.y >= l0.z;
    let size0 = vec2f(f32(l0.y), f32(l0.z));
    var along = 0u;
    var size = vec2u(l0.y, l0.z);
    var p = 1.0;
    for (var j = 1u; j < LTC_MAX_TEXTURE_LEVELS; j++) {
        p *= 3.0;
        let sj = vec2u(ceil(size0 / p));
        along += select(0u, select(sj.y, sj.x, below), j < k);
        size = select(size, sj, j == k);
    }
    let offset = select(select(vec2u(l0.y, along), vec2u(along, l0.z), below), vec2u(0u), k == 0u);
    let corner = vec2u(l0.w & 0xffffu, l0.w >> 16u) + offset;
    return vec4u(0u, size, corner.x | (corner.y << 16u));
}

// Twin: ltc_core::texture::LightTexture::sample (trilinear between levels ⌊lod⌋ and ⌊lod⌋ + 1),
// each level's bilinear by ltc_texture_level.
fn ltc_texture_sample(tex: LtcLightTexture, uv: vec2f, lod_in: f32, sampler_path: bool) -> vec3f {
    let count = min(tex.level_count, LTC_MAX_TEXTURE_LEVELS);
    let lod = clamp(lod_in, 0.0, f32(count - 1u));
    let k0 = u32(floor(lod));
    let k1 = min(k0 + 1u, count - 1u);
    let f = lod - f32(k0);
    var l0 = vec4u(0u);
    var l1 = vec4u(0u);
    if (sampler_path) {
        l0 = ltc_atlas_level(tex.levels[0], k0);
        l1 = ltc_atlas_level(tex.levels[0], k1);
    } else {
        l0 = tex.levels[k0];
        l1 = tex.levels[k1];
    }
    let a = ltc_texture_level(l0, tex.atlas_texel, uv, sampler_path);
    if (f == 0.0 || k0 == k1) {
        return a;
    }
    return a * (1.0 - f) + ltc_texture_level(l1, tex.atlas_texel, uv, sampler_path) * f;
}

// Twin: the `fetch` closure of ltc_core::texture::shade_textured: the prefiltered texture where
// the lobe (M⁻¹, M) looks, at the blur of its footprint; 0 when it sees nothing of the light.
fn ltc_fetch_textured(tex: LtcLightTexture, inv_m: mat3x3f, m: mat3x3f, local: ptr<function, LtcPolygon>, frame: LtcTextureFrame, sampler_path: bool) -> vec3f {
    let fp = ltc_fetch_point(inv_m, m, local, frame, LTC_DEFAULT_FOOTPRINT);
    if (fp.w == 0.0) {
        return vec3f(0.0);
    }
    return ltc_texture_sample(tex, fp.xy, ltc_lod_for_sigma(fp.z, tex.origin.w, tex.level_count), sampler_path);
}

// Twin: ltc_core::texture::shade_textured (after ltc_prepare): ltc_shade_light with each lobe
// multiplied by its texture fetch (through the atlas's sampler where `sampler_path`). A lobe
// whose result is 0 skips its fetch (the Rust twin skips it when the integral is 0; a zero
// product is zero either way).
fn ltc_shade_textured_light(p: LtcPrepared, light: LtcLight, tex: LtcLightTexture, m: LtcMaterial, horizon: u32, edge: u32, disney: bool, allow_two_sided: bool, sampler_path: bool) -> LtcShaded {
    var s = ltc_shade_light(p, light, m, horizon, edge, disney, allow_two_sided);
    let spec_lit = any(s.specular != vec3f(0.0));
    let diff_lit = any(s.diffuse != vec3f(0.0));
    if (!spec_lit && !diff_lit) {
        return s;
    }
    var local: LtcPolygon;
    _ = ltc_local_polygon(light, p.position, p.to_local, &local);
    let frame = LtcTextureFrame(
        p.to_local * (tex.origin.xyz - p.position),
        p.to_local * tex.u_axis.xyz,
        p.to_local * tex.v_axis.xyz,
    );
    if (spec_lit) {
        s.specular *= ltc_fetch_textured(tex, p.spec_inv_m, ltc_inverse(p.spec_inv_m), &local, frame, sampler_path);
    }
    if (diff_lit) {
        var diff_m = mat3x3f(vec3f(1.0, 0.0, 0.0), vec3f(0.0, 1.0, 0.0), vec3f(0.0, 0.0, 1.0));
        if (disney) {
            diff_m = ltc_inverse(p.diff_inv_m);
        }
        s.diffuse *= ltc_fetch_textured(tex, p.diff_inv_m, diff_m, &local, frame, sampler_path);
    }
    return s;
}

// ---- Textured convex quads: the register-resident path -----------------------------------------
// ltc_shade_textured_light runs the general path and then, per lobe, clips the polygon again
// for its fetch, all through function-local LtcPolygons, and reads the texture through an
// LtcLightTexture copied by value (a 12-level array indexed at run time): 4.6× a constant light
// on lavapipe. A textured convex triangle or quad takes this path instead: the convex-quad
// path's segments (ltc_shade_convex_quad), whose vector form factor, the z of which is the
// integral, is also where the lobe looks (the Rust twin computes that vector separately with
// the libm edges; the edge modes differ by ≤ 2.6e-7 relative per edge), the fetch point from
// the quad's four vertices by constant index, and the pyramid's levels read from storage.

// Twin: ltc_core::texture::LightTexture::sample, the texture `t` of ltc_light_textures read in
// place (no copy of its level array); each level's bilinear by ltc_texture_level.
fn ltc_texture_sample_stored(t: u32, uv: vec2f, lod_in: f32, sampler_path: bool) -> vec3f {
    let count = min(ltc_light_textures[t].level_count, LTC_MAX_TEXTURE_LEVELS);
    let lod = clamp(lod_in, 0.0, f32(count - 1u));
    let k0 = u32(floor(lod));
    let k1 = min(k0 + 1u, count - 1u);
    let f = lod - f32(k0);
    let texel = ltc_light_textures[t].atlas_texel;
    var l0 = vec4u(0u);
    var l1 = vec4u(0u);
    if (sampler_path) {
        l0 = ltc_atlas_level(ltc_light_textures[t].levels[0], k0);
        l1 = ltc_atlas_level(ltc_light_textures[t].levels[0], k1);
    } else {
        l0 = ltc_light_textures[t].levels[k0];
        l1 = ltc_light_textures[t].levels[k1];
    }
    let a = ltc_texture_level(l0, texel, uv, sampler_path);
    let b = ltc_texture_level(l1, texel, uv, sampler_path);
    return select(a * (1.0 - f) + b * f, a, f == 0.0 || k0 == k1);
}

// Twin: ltc_core::texture::fetch_point_at for a quad or a triangle (its vertex 3 repeating
// vertex 0, as LTC_LIGHT_CONVEX_QUAD packs it: told apart by that, not by a read of the light's
// count): the local quad `q`, M of the lobe, |det M⁻¹|, `f` the lobe's vector form factor of its
// clipped region. Returns (uv, σ).
fn ltc_quad_fetch_point(m: mat3x3f, det_inv_m: f32, q: LtcQuad, f: vec3f, frame: LtcTextureFrame, footprint: f32) -> vec3f {
    let tri = all(q.v[3] == q.v[0]);
    let e1 = q.v[1] - q.v[0];
    let e2 = q.v[2] - q.v[0];
    // The fan sum (the twin's loop: (v1 − v0) × (v2 − v0), then (v2 − v0) × (v3 − v0)).
    let a = select(cross(e1, e2) + cross(e2, q.v[3] - q.v[0]), cross(e1, e2), tri);
    let centroid = (q.v[0] + q.v[1] + q.v[2] + select(q.v[3], vec3f(0.0), tri)) / f32(select(4u, 3u, tri));
    return ltc_fetch_from_plane(m, det_inv_m, a, q.v[0], centroid, f, frame, footprint).xyz;
}

// One lobe's fetch: the pyramid `t` where the lobe (M⁻¹ `inv_m`, M `m`, its clipped region's
// vector form factor `f`) looks on the light, at the blur of its footprint.
fn ltc_quad_fetch(t: u32, inv_m: mat3x3f, m: mat3x3f, local: LtcQuad, f: vec3f, frame: LtcTextureFrame, sampler_path: bool) -> vec3f {
    let fp = ltc_quad_fetch_point(m, abs(determinant(inv_m)), local, f, frame, LTC_DEFAULT_FOOTPRINT);
    let s0 = ltc_light_textures[t].origin.w;
    return ltc_texture_sample_stored(t, fp.xy, ltc_lod_for_sigma(fp.z, s0, ltc_light_textures[t].level_count), sampler_path);
}

// Twin: ltc_core::texture::shade_textured for a light with LTC_LIGHT_CONVEX_QUAD and
// LTC_LIGHT_TEXTURED: world-space vertices `w` (a triangle repeats vertex 0),
// front normal, radiance, texture `t` (its index in ltc_light_textures). As
// ltc_shade_convex_quad, each lobe × its fetch (through the atlas's sampler where
// `sampler_path`) where the lobe's integral is positive. In clip mode the normal is not used
// (the sign of the integral is the facing's, as in ltc_shade_convex_quad).
fn ltc_shade_textured_quad(p: LtcPrepared, w: LtcQuad, normal: vec3f, radiance: vec3f, two_sided: bool, t: u32, m: LtcMaterial, horizon: u32, edge: u32, disney: bool, sampler_path: bool) -> LtcShaded {
    var local: LtcQuad;
    var facing = 1.0;
    if (horizon == LTC_HORIZON_CLIP) {
        local = ltc_quad_to_local(p, w);
    } else {
        let lq = ltc_local_quad(p, w, normal);
        facing = lq.facing;
        if (facing == 0.0 || (!two_sided && facing < 0.0)) {
            return LtcShaded(vec3f(0.0), vec3f(0.0));
        }
        local = lq.quad;
    }
    // Both lobes' clipped regions as segments (the surface's horizon once, then each lobe's);
    // their vector form factors give the clip mode's integrals (z) and every mode's fetch.
    let above = ltc_quad_clip(local);
    let fs = ltc_segs6_form_factor(ltc_segs5_clip(ltc_segs5_transform(p.spec_inv_m, above)), edge);
    var fd = ltc_segs5_form_factor(above, edge);
    if (disney) {
        fd = ltc_segs6_form_factor(ltc_segs5_clip(ltc_segs5_transform(p.diff_inv_m, above)), edge);
    }
    var i_spec = ltc_sided_lobe(fs.z, two_sided);
    var i_diff = ltc_sided_lobe(fd.z, two_sided);
    if (horizon != LTC_HORIZON_CLIP) {
        i_spec = ltc_sphere_integral(facing * ltc_quad_form_factor(ltc_quad_transform(p.spec_inv_m, local), edge), horizon);
        i_diff = ltc_sphere_integral(facing * ltc_quad_form_factor(ltc_quad_transform(p.diff_inv_m, local), edge), horizon);
    }
    var s = ltc_combine_lobes(p, m, radiance, i_spec, i_diff, disney);
    let frame = LtcTextureFrame(
        p.to_local * (ltc_light_textures[t].origin.xyz - p.position),
        p.to_local * ltc_light_textures[t].u_axis.xyz,
        p.to_local * ltc_light_textures[t].v_axis.xyz,
    );
    s.specular *= select(vec3f(0.0), ltc_quad_fetch(t, p.spec_inv_m, ltc_inverse(p.spec_inv_m), local, fs, frame, sampler_path), i_spec > 0.0);
    var diff_m = mat3x3f(vec3f(1.0, 0.0, 0.0), vec3f(0.0, 1.0, 0.0), vec3f(0.0, 0.0, 1.0));
    if (disney) {
        diff_m = ltc_inverse(p.diff_inv_m);
    }
    s.diffuse *= select(vec3f(0.0), ltc_quad_fetch(t, p.diff_inv_m, diff_m, local, fd, frame, sampler_path), i_diff > 0.0);
    return s;
}

// The texture of a textured light at a world point on it, finest level (what the light looks
// like where it is drawn; twin of ltc_render::cpu's drawing of visible textured lights).
fn ltc_light_texture_at(tex: LtcLightTexture, world: vec3f, sampler_path: bool) -> vec3f {
    let frame = LtcTextureFrame(tex.origin.xyz, tex.u_axis.xyz, tex.v_axis.xyz);
    return ltc_texture_level(tex.levels[0], tex.atlas_texel, ltc_texture_frame_uv(frame, world), sampler_path);
}
