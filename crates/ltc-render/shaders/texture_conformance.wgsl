// texture_conformance.wgsl — composed after ltc.wgsl and light_texture.wgsl. Runs the textured-
// light twins on a battery of cases so that a test can compare them stage by stage with
// ltc_core::texture: ltc_inverse (glam's Mat3::inverse), ltc_fetch_point (fetch_point, and its second half ltc_fetch_point_at from the CPU's form-factor vector),
// ltc_lod_for_sigma (LightTexture::lod_for_sigma), ltc_texture_sample (LightTexture::sample; on
// the exact path, and on the sampler path through the atlas) and the fetch end to end. Each stage gets the CPU's input. Twin of the Rust structs
// ltc_render::conformance::{TexConfCase, TexConfResult}.

struct TexConfCase {
    // The CPU's LocalPolygon vertices (xyz).
    local: array<vec4f, LTC_MAX_VERTICES>,
    // The CPU's Ltc::inv_m and Ltc::m (columns, xyz).
    inv_m: array<vec4f, 3>,
    m: array<vec4f, 3>,
    // The CPU's TextureFrame in the local frame: origin, u_axis, v_axis (xyz).
    frame: array<vec4f, 3>,
    // Stage `sample`: uv (xy) and lod (z); stage `lod`: σ (w).
    sample: vec4f,
    // Stage `fetch at`: the CPU's form-factor vector of the clipped lobe (xyz).
    f: vec4f,
    // x = vertex count, y = index of the texture in ltc_light_textures, z = footprint bits.
    counts: vec4u,
}

struct TexConfResult {
    // ltc_inverse(CPU M⁻¹), columns.
    inverse: array<vec4f, 3>,
    // ltc_fetch_point(CPU M⁻¹, CPU M, CPU local, CPU frame, footprint): uv, σ, valid.
    fetch: vec4f,
    // ltc_fetch_point_at(CPU M, CPU M⁻¹·local, CPU f, CPU frame, footprint): uv, σ.
    fetch_at: vec4f,
    // ltc_fetch_form_factor(CPU M⁻¹, CPU local): the GPU's f (xyz), valid (w).
    f_gpu: vec4f,
    // x = ltc_lod_for_sigma(case σ), y = ltc_lod_for_sigma(the fetch's own σ).
    lod: vec4f,
    // ltc_texture_sample(case uv, case lod).
    sample: vec4f,
    // ltc_fetch_textured end to end.
    fetched: vec4f,
    // ltc_quad_fetch_point(CPU M, CPU M⁻¹·local as a quad, CPU f, CPU frame, footprint) for 3 or
    // 4 vertices (the textured convex-quad path's fetch point): uv, σ; zero otherwise.
    fetch_quad: vec4f,
    // ltc_texture_sample(case uv, case lod) through the atlas's sampler.
    sample_atlas: vec4f,
}

@group(1) @binding(0) var<storage, read> cases: array<TexConfCase>;
@group(1) @binding(1) var<storage, read_write> results: array<TexConfResult>;

@compute @workgroup_size(64)
fn texture_conformance(@builtin(global_invocation_id) gid: vec3u) {
    let idx = gid.x;
    if (idx >= arrayLength(&cases)) {
        return;
    }
    let c = cases[idx];
    var r: TexConfResult;
    let inv_m = mat3x3f(c.inv_m[0].xyz, c.inv_m[1].xyz, c.inv_m[2].xyz);
    let m = mat3x3f(c.m[0].xyz, c.m[1].xyz, c.m[2].xyz);
    let inv = ltc_inverse(inv_m);
    r.inverse[0] = vec4f(inv[0], 0.0);
    r.inverse[1] = vec4f(inv[1], 0.0);
    r.inverse[2] = vec4f(inv[2], 0.0);

    var local: LtcPolygon;
    let n = min(c.counts.x, LTC_MAX_VERTICES);
    for (var i = 0u; i < n; i++) {
        local.v[i] = c.local[i].xyz;
    }
    local.len = n;
    let frame = LtcTextureFrame(c.frame[0].xyz, c.frame[1].xyz, c.frame[2].xyz);
    let footprint = bitcast<f32>(c.counts.z);
    r.fetch = ltc_fetch_point(inv_m, m, &local, frame, footprint);
    r.fetch_at = ltc_fetch_point_at(m, abs(determinant(inv_m)), &local, c.f.xyz, frame, footprint);
    r.f_gpu = ltc_fetch_form_factor(inv_m, &local);

    let tex = ltc_light_textures[c.counts.y];
    r.lod = vec4f(
        ltc_lod_for_sigma(c.sample.w, tex.origin.w, tex.level_count),
        ltc_lod_for_sigma(r.fetch.z, tex.origin.w, tex.level_count),
        0.0,
        0.0,
    );
    r.sample = vec4f(ltc_texture_sample(tex, c.sample.xy, c.sample.z, false), 0.0);
    r.sample_atlas = vec4f(ltc_texture_sample(tex, c.sample.xy, c.sample.z, true), 0.0);
    r.fetched = vec4f(ltc_fetch_textured(tex, inv_m, m, &local, frame, false), 0.0);
    if (n == 3u || n == 4u) {
        let v3 = select(local.v[3], local.v[0], n == 3u);
        let q = LtcQuad(array<vec3f, 4>(local.v[0], local.v[1], local.v[2], v3));
        r.fetch_quad = vec4f(ltc_quad_fetch_point(m, abs(determinant(inv_m)), q, c.f.xyz, frame, footprint), 0.0);
    }
    results[idx] = r;
}
