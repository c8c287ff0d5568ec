// ltc.wgsl — the WGSL twin of ltc-core's LTC evaluation (Heitz, Dupuy, Hill, Neubelt 2016).
//
// Every function here has a Rust twin in crates/ltc-core with the same name minus the `ltc_`
// prefix, the same constants and the same order of operations; each comment names its twin.
// The conformance kernel (tests/tests/conformance.rs) runs these functions on the GPU and compares
// them stage by stage with the Rust twins; the naga tests (crates/ltc-render/tests/naga.rs,
// crates/ltc-wgsl/tests/) check the constants and struct layouts below against the Rust side.
//
// Conventions (ltc-core crate docs): right-handed local frame (T1, T2, N), T1 = view projected
// on the tangent plane; directions point away from the surface; a polygon light emits from its
// front, the side from which its vertices are counter-clockwise; roughness is perceptual √α.
//
// This file is a library without entry points and without binding declarations: the table
// bindings it reads (ltc_ggx_inv, ltc_ggx_mag, ltc_diffuse_inv, ltc_diffuse_mag, ltc_lut_sampler)
// are generated for the caller's group and first binding by ltc_wgsl::declarations from
// ltc_wgsl::TABLE_BINDINGS, the one table that knows them (ltc_wgsl::ltc_source composes both).

// Twin: ltc_core::MAX_VERTICES.
const LTC_MAX_VERTICES: u32 = 16u;
// Twin: ltc_core::MAX_CLIPPED_VERTICES (= (3/2)²·16: shading clips twice).
const LTC_MAX_CLIPPED_VERTICES: u32 = 36u;
// Twin: ltc_core::MAX_ONCE_CLIPPED_VERTICES (= 3/2·16, the largest input of one clip).
const LTC_MAX_ONCE_CLIPPED_VERTICES: u32 = 24u;
// Twin: ltc_core::edge::INV_TWO_PI (= 0.5 · FRAC_1_PI in f32).
const LTC_INV_TWO_PI: f32 = 0.15915494;
// f32 π, 2π and 1/π as Rust's std::f32::consts.
const LTC_PI: f32 = 3.1415927;
const LTC_TAU: f32 = 6.2831855;
const LTC_FRAC_1_PI: f32 = 0.31830987;

// Twin: ltc_core::EdgeMode (Polynomial, Exact, Fast), in the Rust enum's order.
const LTC_EDGE_POLYNOMIAL: u32 = 0u;
const LTC_EDGE_EXACT: u32 = 1u;
const LTC_EDGE_FAST: u32 = 2u;

// Twin: ltc_core::edge::THETA_OVER_SIN (θ/sin θ as a degree-9 polynomial in 1 − cos θ).
const LTC_THETA_OVER_SIN_0: f32 = 1.0;
const LTC_THETA_OVER_SIN_1: f32 = 0.33333537;
const LTC_THETA_OVER_SIN_2: f32 = 0.13326657;
const LTC_THETA_OVER_SIN_3: f32 = 0.057977803;
const LTC_THETA_OVER_SIN_4: f32 = 0.02016349;
const LTC_THETA_OVER_SIN_5: f32 = 0.030059176;
const LTC_THETA_OVER_SIN_6: f32 = -0.033552997;
const LTC_THETA_OVER_SIN_7: f32 = 0.05097576;
const LTC_THETA_OVER_SIN_8: f32 = -0.03259169;
const LTC_THETA_OVER_SIN_9: f32 = 0.011162824;

// Twin: ltc_core::HorizonMode (Clip, Sphere, SphereTable).
const LTC_HORIZON_CLIP: u32 = 0u;
const LTC_HORIZON_SPHERE: u32 = 1u;
const LTC_HORIZON_SPHERE_TABLE: u32 = 2u;

// Light flags (twin: ltc_render::gpu::LIGHT_* constants).
const LTC_LIGHT_TWO_SIDED: u32 = 1u;
const LTC_LIGHT_TEXTURED: u32 = 2u;
const LTC_LIGHT_HIDDEN: u32 = 4u;  // renderer only: not drawn by lights.wgsl
const LTC_LIGHT_CONVEX_QUAD: u32 = 8u;  // convex, ≤ 4 vertices: ltc_shade_convex_quad applies (a triangle repeats vertex 0 in vertices[3])
const LTC_LIGHT_CONVEX: u32 = 16u;      // a convex polygon (any count): shadow.wgsl's sampler applies
// Bits 8..10 of the flags: the light's shape kind (0: a polygon; shapes.wgsl). A shape light
// keeps its outline in vertices[0..count] (≤ 12) and its parameters in vertices[LTC_SHAPE_SLOT..+3]
// (twin: ltc_render::gpu::GpuLight::for_area).
const LTC_LIGHT_SHAPE_SHIFT: u32 = 8u;
const LTC_SHAPE_DISK: u32 = 1u;    // centre, half-axis u, half-axis v
const LTC_SHAPE_SPHERE: u32 = 2u;  // centre (radius in .w)
const LTC_SHAPE_LINE: u32 = 3u;    // end a (radius in .w), end b
const LTC_SHAPE_TUBE: u32 = 4u;    // end a (radius in .w), end b
const LTC_SHAPE_SLOT: u32 = 13u;

// The lookup tables (ltc_core::LtcTable planes) are RGBA textures, N×N, bilinear, clamp to
// edge; u = roughness, v = √(1 − cos θ) (ltc_core::LtcTable::coords). Their declarations are
// generated (ltc_wgsl::TABLE_BINDINGS).

// Capacity of LtcPolygon and the largest input of one clip. These two lines are the only ones
// the composer (ltc_wgsl::with_capacity) rewrites: a scene whose lights have at most
// 4 or 8 vertices gets (9, 6) or (18, 12) instead of (36, 24) — private arrays are the main cost
// of this shader on CPU-based drivers (lavapipe: 2.8× faster at 9 than at 36).
const LTC_CAPACITY: u32 = LTC_MAX_CLIPPED_VERTICES;
const LTC_ONCE_CAPACITY: u32 = LTC_MAX_ONCE_CLIPPED_VERTICES;

// A polygon in a function-local array (clipped and unclipped polygons share one type).
// Twin: ltc_core::ClippedPolygon / a vertex slice.
struct LtcPolygon {
    v: array<vec3f, LTC_CAPACITY>,
    len: u32,
}

// One polygon light as stored on the GPU. Twin: ltc_render::gpu::GpuLight (320 bytes).
struct LtcLight {
    // World-space vertices (xyz; w unused), the first `count` are valid.
    vertices: array<vec4f, LTC_MAX_VERTICES>,
    // Unit front normal (xyz) = ltc_core::Polygon::normal(); w unused.
    normal: vec4f,
    // Linear RGB radiance (xyz); w unused.
    radiance: vec4f,
    // Bounding sphere: centre (xyz), radius (w); for culling.
    bounds: vec4f,
    count: u32,
    flags: u32,
    // Culling range (distance from the bounding sphere), or a negative number for none.
    range: f32,
    // With LTC_LIGHT_TEXTURED: index of the light's texture (light_texture.wgsl); else 0.
    texture: u32,
}

// The local frame of a shading point. Twin: the return value of ltc_core::shade::shading_frame.
struct LtcFrame {
    to_local: mat3x3f,
    cos_theta: f32,
}


// Twin: ltc_core::Material; f0_dielectric is Material::dielectric_f0 (struct members here never
// end in a digit: naga's writers append `_` to such names, and naga_oil refuses a module whose
// members they would rename).
struct LtcMaterial {
    base_color: vec3f,
    metallic: f32,
    roughness: f32,
    f0_dielectric: f32,
}

// Twin: ltc_core::Shaded.
struct LtcShaded {
    specular: vec3f,
    diffuse: vec3f,
}

// Everything `shade` computes before it looks at the light: frame, position and the table
// lookups. Hoisted out of the per-light loop; ltc_shade_light(ltc_prepare(..), ..) is `shade`.
struct LtcPrepared {
    to_local: mat3x3f,
    position: vec3f,
    cos_theta: f32,
    spec_inv_m: mat3x3f,
    norm: f32,
    fresnel: f32,
    diff_inv_m: mat3x3f,
    diff_norm: f32,
}

// Twin: ltc_core::numerics::safe_sqrt.
fn ltc_safe_sqrt(x: f32) -> f32 {
    return sqrt(max(x, 0.0));
}

// Twin: glam's Vec3::normalize_or_zero (multiply by the reciprocal length when it is finite).
fn ltc_normalize_or_zero(v: vec3f) -> vec3f {
    let rcp = 1.0 / length(v);
    if (rcp > 0.0 && rcp <= 3.4028235e38) {
        return v * rcp;
    }
    return vec3f(0.0);
}

// Twin: ltc_core::numerics::orthonormal_basis (Duff et al. 2017). Returns (t, b).
fn ltc_orthonormal_basis(n: vec3f) -> array<vec3f, 2> {
    // copysign(1, n.z), which is −1 for n.z = −0.0 like Rust's f32::copysign.
    let sign = select(1.0, -1.0, (bitcast<u32>(n.z) & 0x80000000u) != 0u);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    return array<vec3f, 2>(
        vec3f(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        vec3f(b, sign + n.y * n.y * a, -n.y),
    );
}

// Twin: ltc_core::shade::shading_frame. Rows of `to_local` are (T1, T2, N).
fn ltc_shading_frame(n: vec3f, v: vec3f) -> LtcFrame {
    let cos_theta = dot(n, v);
    let t0 = v - n * cos_theta;
    // Second Gram–Schmidt pass (removes the component along n left by rounding).
    let t = t0 - n * dot(n, t0);
    let len2 = dot(t, t);
    // Below ~1e-12 the projection is rounding noise: any tangent is right (isotropic BRDF).
    var t1: vec3f;
    if (len2 > 1e-12) {
        t1 = t / sqrt(len2);
    } else {
        t1 = ltc_orthonormal_basis(n)[0];
    }
    let t2 = cross(n, t1);
    return LtcFrame(transpose(mat3x3f(t1, t2, n)), clamp(cos_theta, 0.0, 1.0));
}

// Twin: ltc_core::edge::edge_vector. θ·(a×b)/|a×b| with θ = atan2(|a×b|, a·b).
fn ltc_edge_vector(a: vec3f, b: vec3f) -> vec3f {
    // a × (b − a) = a × b, computed without the cancellation of a × b for short edges.
    let c = cross(a, b - a);
    let s = length(c);
    let theta = atan2(s, dot(a, b));
    // θ / sin θ, with its limit 1 at s = 0.
    var k = 1.0;
    if (s > 0.0) {
        k = theta / s;
    }
    return c * k;
}

// Twin: ltc_core::edge::fast_fit: Heitz & Hill 2017's rational fit of θ/sin θ at y = |cos θ|
// (for cos θ > 0; the obtuse side takes the supplement's).
fn ltc_fast_fit(y: f32) -> f32 {
    let p = 0.8543985 + (0.4965155 + 0.0145206 * y) * y;
    let q = 3.417594 + (4.1616724 + y) * y;
    return LTC_TAU * p / q;
}

// Twin: ltc_core::edge::edge_vector_fast (Heitz & Hill 2017 cubic rational fit of θ/sin θ).
fn ltc_edge_vector_fast(a: vec3f, b: vec3f) -> vec3f {
    let x = dot(a, b);
    let v = ltc_fast_fit(abs(x));
    // For x ≤ 0: θ/sin θ = π/sin θ − θ'/sin θ with θ' = π − θ, and sin θ = |c| (not √(1 − x²),
    // which cancels near antipodal edges and made the edge up to ~1.5× too long).
    let c = cross(a, b - a);
    var theta_sintheta = v;
    if (!(x > 0.0)) {
        theta_sintheta = LTC_PI / max(length(c), 1e-30) - v;
    }
    return c * theta_sintheta;
}

// Twin: ltc_core::edge::theta_over_sin (Estrin's scheme, the same order of operations).
fn ltc_theta_over_sin(x: f32) -> f32 {
    let x2 = x * x;
    let x4 = x2 * x2;
    let p01 = LTC_THETA_OVER_SIN_0 + LTC_THETA_OVER_SIN_1 * x;
    let p23 = LTC_THETA_OVER_SIN_2 + LTC_THETA_OVER_SIN_3 * x;
    let p45 = LTC_THETA_OVER_SIN_4 + LTC_THETA_OVER_SIN_5 * x;
    let p67 = LTC_THETA_OVER_SIN_6 + LTC_THETA_OVER_SIN_7 * x;
    let p89 = LTC_THETA_OVER_SIN_8 + LTC_THETA_OVER_SIN_9 * x;
    let p03 = p01 + p23 * x2;
    let p47 = p45 + p67 * x2;
    return p03 + (p47 + p89 * x4) * x4;
}

// Twin: ltc_core::edge::edge_vector_poly: θ/sin θ without atan2 (for obtuse angles,
// π/sin θ − θ'/sin θ' with the supplement θ' = π − θ).
// Branch-free (GPU lanes of one edge loop disagree on the sign of d): one polynomial at
// 1 − |d| (= 1 − d or 1 + d exactly, Rust's two arguments) and a select.
fn ltc_edge_vector_poly(a: vec3f, b: vec3f) -> vec3f {
    let c = cross(a, b - a);
    let d = dot(a, b);
    let g = ltc_theta_over_sin(1.0 - abs(d));
    let k = select(LTC_PI / max(length(c), 1e-30) - g, g, d > 0.0);
    return c * k;
}

// Twin: ltc_core::EdgeMode::edge_vector. `edge` is one of LTC_EDGE_*.
fn ltc_edge(a: vec3f, b: vec3f, edge: u32) -> vec3f {
    if (edge == LTC_EDGE_FAST) {
        return ltc_edge_vector_fast(a, b);
    }
    if (edge == LTC_EDGE_EXACT) {
        return ltc_edge_vector(a, b);
    }
    return ltc_edge_vector_poly(a, b);
}

// Twin: ltc_core::edge::form_factor_vector. `edge` is one of LTC_EDGE_*.
fn ltc_form_factor_vector(v: ptr<function, LtcPolygon>, edge: u32) -> vec3f {
    let n = (*v).len;
    if (n < 3u) {
        return vec3f(0.0);
    }
    var sum = vec3f(0.0);
    let first = ltc_normalize_or_zero((*v).v[0]);
    var a = first;
    for (var i = 0u; i < n; i++) {
        var b = first;
        if (i + 1u != n) {
            b = ltc_normalize_or_zero((*v).v[i + 1u]);
        }
        sum += ltc_edge(a, b, edge);
        a = b;
    }
    return -LTC_INV_TWO_PI * sum;
}

// Twin: ltc_core::clip_to_horizon (Sutherland–Hodgman against z > 0; z = 0 counts as below).
fn ltc_clip_to_horizon(input: ptr<function, LtcPolygon>, out: ptr<function, LtcPolygon>) {
    (*out).len = 0u;
    let n = min((*input).len, LTC_ONCE_CAPACITY);
    for (var i = 0u; i < n; i++) {
        let a = (*input).v[i];
        var j = i + 1u;
        if (j == n) {
            j = 0u;
        }
        let b = (*input).v[j];
        let a_in = a.z > 0.0;
        let b_in = b.z > 0.0;
        if (a_in) {
            (*out).v[(*out).len] = a;
            (*out).len += 1u;
        }
        if (a_in != b_in) {
            // a.z and b.z have opposite signs (or one is 0), so a.z − b.z ≠ 0; the convex
            // combination stays accurate for a vertex near the shading point.
            let d = a.z - b.z;
            var p = (-b.z / d) * a + (a.z / d) * b;
            p.z = 0.0;
            (*out).v[(*out).len] = p;
            (*out).len += 1u;
        }
    }
}

// Twin: ltc_core::edge::sphere_form_factor_polar (Snyder 1996; Lagarde & de Rousiers 2014 §4.7.3).
fn ltc_sphere_form_factor_polar(cos_theta_in: f32, sin2_sigma: f32) -> f32 {
    let cos_theta = clamp(cos_theta_in, -1.0, 1.0);
    let sin2 = clamp(sin2_sigma, 0.0, 1.0);
    let sin_sigma = sqrt(sin2);
    if (cos_theta >= sin_sigma) {
        return sin2 * cos_theta; // wholly above the horizon
    }
    if (cos_theta <= -sin_sigma) {
        return 0.0; // wholly below
    }
    let x = ltc_safe_sqrt(1.0 / sin2 - 1.0); // cot σ
    let sin_theta = ltc_safe_sqrt(1.0 - cos_theta * cos_theta);
    let y = clamp(-x * cos_theta / sin_theta, -1.0, 1.0);
    let s = sin_theta * ltc_safe_sqrt(1.0 - y * y);
    let e = (cos_theta * acos(y) - x * s) * sin2 + atan2(s, x);
    return max(e * LTC_FRAC_1_PI, 0.0);
}

// Twin: ltc_core::edge::sphere_form_factor (analytic horizon-clipped sphere).
fn ltc_sphere_form_factor(f: vec3f) -> f32 {
    let len = length(f);
    if (!(len > 0.0)) {
        return 0.0;
    }
    let sin2 = min(len, 1.0);
    return ltc_sphere_form_factor_polar(f.z / len, sin2);
}

// The sampler coordinate of table coordinates `uv` (the LUT scale/bias of ltc_core::LtcTable's
// bilinear lookup: uv·(N−1)/N + 1/(2N)).
fn ltc_lut_uv(uv: vec2f, size: vec2u) -> vec2f {
    let n = vec2f(size);
    let scale = (n - 1.0) / n;
    let bias = 0.5 / n;
    return clamp(uv, vec2f(0.0), vec2f(1.0)) * scale + bias;
}

// Twin: ltc_core::LtcTable::coords.
fn ltc_table_coords(roughness: f32, cos_theta: f32) -> vec2f {
    return vec2f(clamp(roughness, 0.0, 1.0), sqrt(1.0 - clamp(cos_theta, 0.0, 1.0)));
}

// Twin: ltc_core::LtcTable::sphere_form_factor (the sphere channel, mag.w, of the GGX table).
fn ltc_sphere_form_factor_table(f: vec3f) -> f32 {
    let len = length(f);
    if (!(len > 0.0)) {
        return 0.0;
    }
    // |F| ≤ 1 for a form factor; rounding may exceed it (clamped as the analytic version).
    let sin2 = min(len, 1.0);
    let uv = vec2f(f.z / len * 0.5 + 0.5, sin2);
    let st = ltc_lut_uv(uv, textureDimensions(ltc_ggx_mag));
    return sin2 * textureSampleLevel(ltc_ggx_mag, ltc_lut_sampler, st, 0.0).w;
}

// Twin: ltc_core::Ltc::inverse_from_packed: rows [[m00, 0, m02], [0, 1, 0], [m20, 0, m22]].
fn ltc_inverse_from_packed(p: vec4f) -> mat3x3f {
    return mat3x3f(vec3f(p.x, 0.0, p.y), vec3f(0.0, 1.0, 0.0), vec3f(p.z, 0.0, p.w));
}

// Twin: the singular-matrix fallback of ltc_core::shade::specular_ltc
// (Ltc::try_from_inverse(..).unwrap_or(Ltc::IDENTITY)).
fn ltc_checked_inverse(m: mat3x3f) -> mat3x3f {
    let det = determinant(m);
    if (!(abs(det) > 1e-20)) {
        return mat3x3f(vec3f(1.0, 0.0, 0.0), vec3f(0.0, 1.0, 0.0), vec3f(0.0, 0.0, 1.0));
    }
    return m;
}

// Twin: ltc_core::shade::LocalPolygon::new. Writes the vertices to `out` and returns the
// facing (LocalPolygon's two fields; WGSL keeps them apart because naga's SPIR-V backend cannot
// pass a pointer to a struct member). `light.normal` holds Polygon::normal() from the CPU.
// Twin: ltc_core::shade::facing_from_nearest. The side of the light's plane (+1 in front, −1
// behind, 0 where −n·nearest is within its rounding bound 3ε·Σ|n_i·nearest_i|).
fn ltc_facing(normal: vec3f, nearest: vec3f) -> f32 {
    let side = -dot(normal, nearest);
    let terms = dot(abs(normal), abs(nearest));
    if (abs(side) <= 3.0 * 1.1920929e-7 * terms) {
        return 0.0;
    }
    return sign(side);
}

fn ltc_local_polygon(light: LtcLight, position: vec3f, to_local: mat3x3f, out: ptr<function, LtcPolygon>) -> f32 {
    let n = min(light.count, min(LTC_MAX_VERTICES, LTC_ONCE_CAPACITY));
    var nearest = vec3f(0.0);
    var best = 3.4028235e38;
    for (var i = 0u; i < n; i++) {
        let rel = light.vertices[i].xyz - position;
        let d = dot(rel, rel);
        if (d < best) {
            best = d;
            nearest = rel;
        }
        (*out).v[i] = to_local * rel;
    }
    (*out).len = n;
    // Signed distance from the light's plane, from the nearest vertex; within its own rounding
    // bound 3ε·Σ|n_i·nearest_i| the side is not resolvable (f32::EPSILON = 1.1920929e-7).
    return ltc_facing(light.normal.xyz, nearest);
}

// Twin: ltc_core::Ltc::integrate: transform by M⁻¹, clip to the cosine's horizon, form factor
// .z. Input: up to LTC_MAX_ONCE_CLIPPED_VERTICES (a polygon already clipped at the surface).
fn ltc_integrate(inv_m: mat3x3f, v: ptr<function, LtcPolygon>, edge: u32) -> f32 {
    var t: LtcPolygon;
    let n = min((*v).len, LTC_ONCE_CAPACITY);
    for (var i = 0u; i < n; i++) {
        t.v[i] = inv_m * (*v).v[i];
    }
    t.len = n;
    var clipped: LtcPolygon;
    ltc_clip_to_horizon(&t, &clipped);
    return ltc_form_factor_vector(&clipped, edge).z;
}

// Twin: ltc_core::Ltc::form_factor_vector: the unclipped vector form factor of M⁻¹P.
fn ltc_transformed_form_factor_vector(inv_m: mat3x3f, v: ptr<function, LtcPolygon>, edge: u32) -> vec3f {
    var t: LtcPolygon;
    let n = min((*v).len, min(LTC_MAX_VERTICES, LTC_ONCE_CAPACITY));
    for (var i = 0u; i < n; i++) {
        t.v[i] = inv_m * (*v).v[i];
    }
    t.len = n;
    return ltc_form_factor_vector(&t, edge);
}

// Twin: ltc_core::shade::integrate_light (its LocalPolygon as `local` + `facing`).
// `horizon` is one of LTC_HORIZON_*.
fn ltc_integrate_light(inv_m: mat3x3f, local: ptr<function, LtcPolygon>, facing: f32, two_sided: bool, horizon: u32, edge: u32) -> f32 {
    if (facing == 0.0 || (!two_sided && facing < 0.0)) {
        return 0.0;
    }
    if (horizon == LTC_HORIZON_CLIP) {
        // Clip at the surface's horizon first (the BRDF is zero below it; a fitted LTC need not
        // be), then ltc_integrate clips at the cosine's horizon.
        var above: LtcPolygon;
        ltc_clip_to_horizon(local, &above);
        return max(facing * ltc_integrate(inv_m, &above, edge), 0.0);
    }
    let f = facing * ltc_transformed_form_factor_vector(inv_m, local, edge);
    if (horizon == LTC_HORIZON_SPHERE_TABLE) {
        return ltc_sphere_form_factor_table(f);
    }
    return ltc_sphere_form_factor(f);
}

// Twin: the part of ltc_core::shade::shade before the light: shading_frame + specular_ltc
// (GGX and, when `disney`, the Disney-diffuse table).
fn ltc_prepare(position: vec3f, normal: vec3f, view: vec3f, roughness_in: f32, disney: bool) -> LtcPrepared {
    let frame = ltc_shading_frame(normal, view);
    let roughness = clamp(roughness_in, 0.0, 1.0);
    let uv = ltc_table_coords(roughness, frame.cos_theta);
    let st = ltc_lut_uv(uv, textureDimensions(ltc_ggx_inv));
    let inv = textureSampleLevel(ltc_ggx_inv, ltc_lut_sampler, st, 0.0);
    let mag = textureSampleLevel(ltc_ggx_mag, ltc_lut_sampler, st, 0.0);
    var p: LtcPrepared;
    p.to_local = frame.to_local;
    p.position = position;
    p.cos_theta = frame.cos_theta;
    p.spec_inv_m = ltc_checked_inverse(ltc_inverse_from_packed(inv));
    p.norm = mag.x;
    p.fresnel = mag.y;
    p.diff_inv_m = mat3x3f(vec3f(1.0, 0.0, 0.0), vec3f(0.0, 1.0, 0.0), vec3f(0.0, 0.0, 1.0));
    p.diff_norm = 1.0;
    if (disney) {
        let dst = ltc_lut_uv(uv, textureDimensions(ltc_diffuse_inv));
        let dinv = textureSampleLevel(ltc_diffuse_inv, ltc_lut_sampler, dst, 0.0);
        p.diff_inv_m = ltc_checked_inverse(ltc_inverse_from_packed(dinv));
        p.diff_norm = textureSampleLevel(ltc_diffuse_mag, ltc_lut_sampler, dst, 0.0).x;
    }
    return p;
}

// Twin: ltc_core::Material::f0 (glam lerp: a·(1 − s) + b·s).
fn ltc_material_f0(m: LtcMaterial) -> vec3f {
    return vec3f(m.f0_dielectric) * (1.0 - m.metallic) + m.base_color * m.metallic;
}

// The clip-mode body of ltc_integrate_light for a light already clipped at the surface's
// horizon (`above` = ltc_clip_to_horizon(local)); `identity` skips M⁻¹ and the second clip,
// which leave a polygon with all z ≥ 0 unchanged bit for bit (its z = 0 vertices are re-emitted
// exactly as crossings). Lets ltc_shade_light clip once for both lobes.
fn ltc_integrate_above(inv_m: mat3x3f, above: ptr<function, LtcPolygon>, facing: f32, identity: bool, edge: u32) -> f32 {
    if (identity) {
        return max(facing * ltc_form_factor_vector(above, edge).z, 0.0);
    }
    return max(facing * ltc_integrate(inv_m, above, edge), 0.0);
}

// Twin: ltc_core::shade::combine_lobes — radiance from the two lobes' LTC integrals: specular
// with Schlick through the table (F0·norm + (1 − F0)·fresnel, Hill & Heitz 2016), diffuse with
// the diffuse table's norm (Disney) or 1 (Lambert).
fn ltc_combine_lobes(p: LtcPrepared, m: LtcMaterial, radiance: vec3f, i_spec: f32, i_diff: f32, disney: bool) -> LtcShaded {
    let f0 = ltc_material_f0(m);
    let spec_weight = f0 * p.norm + (vec3f(1.0) - f0) * p.fresnel;
    var diffuse_weight = i_diff;
    if (disney) {
        diffuse_weight = p.diff_norm * i_diff;
    }
    return LtcShaded(radiance * spec_weight * i_spec, radiance * (m.base_color * (1.0 - m.metallic)) * diffuse_weight);
}

// Twin: ltc_core::shade::shade (after ltc_prepare): specular (GGX LTC, Schlick through the
// table's norm/fresnel, Hill & Heitz 2016) plus diffuse (Lambert = identity LTC, or Disney).
// `allow_two_sided` = false (a pipeline constant when no light of the scene is two-sided) lets
// the compiler drop the back-face path; with true the light's flag decides, as in Rust.
// Equal to calling ltc_integrate_light per lobe; in clip mode the surface-horizon clip is done
// once for both lobes (the same input gives the same output).
fn ltc_shade_light(p: LtcPrepared, light: LtcLight, m: LtcMaterial, horizon: u32, edge: u32, disney: bool, allow_two_sided: bool) -> LtcShaded {
    var local: LtcPolygon;
    let facing = ltc_local_polygon(light, p.position, p.to_local, &local);
    let two_sided = allow_two_sided && (light.flags & LTC_LIGHT_TWO_SIDED) != 0u;
    if (facing == 0.0 || (!two_sided && facing < 0.0)) {
        return LtcShaded(vec3f(0.0), vec3f(0.0));
    }
    var i_spec: f32;
    var i_diff: f32;
    if (horizon == LTC_HORIZON_CLIP) {
        // Two arrays only: `local` → clip → `above`; diffuse from `above`; then M⁻¹·above is
        // written back into `local` and clipped into `above` for the specular lobe (the steps
        // and arithmetic of ltc_integrate, with its buffers reused).
        var above: LtcPolygon;
        ltc_clip_to_horizon(&local, &above);
        i_diff = ltc_integrate_above(p.diff_inv_m, &above, facing, !disney, edge);
        let n = min(above.len, LTC_ONCE_CAPACITY);
        for (var i = 0u; i < n; i++) {
            local.v[i] = p.spec_inv_m * above.v[i];
        }
        local.len = n;
        ltc_clip_to_horizon(&local, &above);
        i_spec = max(facing * ltc_form_factor_vector(&above, edge).z, 0.0);
    } else {
        i_spec = ltc_integrate_light(p.spec_inv_m, &local, facing, two_sided, horizon, edge);
        i_diff = ltc_integrate_light(p.diff_inv_m, &local, facing, two_sided, horizon, edge);
    }
    return ltc_combine_lobes(p, m, light.radiance.xyz, i_spec, i_diff, disney);
}

// A point light of `intensity` at `position`: GGX (height-correlated Smith, Schlick) + Lambert,
// evaluated analytically — the floor of what a light can cost, used by the benchmarks' point-light
// scenes and kernels. Not a twin (no area).
fn ltc_shade_point_light(position: vec3f, intensity: vec3f, p: vec3f, n: vec3f, v: vec3f, m: LtcMaterial) -> LtcShaded {
    let d = position - p;
    let dist2 = dot(d, d);
    let l = d * inverseSqrt(dist2);
    let ndl = dot(n, l);
    if (ndl <= 0.0) {
        return LtcShaded(vec3f(0.0), vec3f(0.0));
    }
    let h = normalize(l + v);
    let ndh = max(dot(n, h), 0.0);
    let ndv = max(dot(n, v), 1e-4);
    let vdh = max(dot(v, h), 0.0);
    let a = m.roughness * m.roughness;
    let a2 = max(a * a, 1e-8);
    let t = ndh * ndh * (a2 - 1.0) + 1.0;
    let dist = a2 / (LTC_PI * t * t);
    let vis = 0.5 / (ndl * sqrt(ndv * ndv * (1.0 - a2) + a2) + ndv * sqrt(ndl * ndl * (1.0 - a2) + a2));
    let f0 = ltc_material_f0(m);
    let w = pow(1.0 - vdh, 5.0);
    let fres = f0 + (vec3f(1.0) - f0) * w;
    let e = intensity * (ndl / dist2);
    return LtcShaded(e * fres * (dist * vis), e * (m.base_color * (1.0 - m.metallic)) * LTC_FRAC_1_PI);
}

// ---- The convex-quad path: triangles and convex quads, in registers. -------------------------
// Twin: ltc_core::shade::shade (same steps: frame, local polygon and facing, surface-horizon clip
// shared by both lobes, M⁻¹, cosine-horizon clip, edge sums), with the fixed-size segment
// clipping of ltc_core::batch (`clip_segments`): clipping a convex polygon keeps, of each edge,
// its part above the plane (a point if none) plus one closing edge from where the boundary
// leaves the half-space to where it re-enters, so a quad is 4 segments, 5 after one clip and 6
// after two — every array below has a fixed size and constant indices, there is no loop, and
// no branch on the polygon's position (see ltc_segs5_integrate). A triangle is a quad whose last vertex repeats the first (a zero-length
// edge contributes 0). Equal to ltc_shade_light up to rounding (the conformance kernel checks).

struct LtcQuad {
    v: array<vec3f, 4>,
}

// Segments of a clipped convex polygon: start s[i] → end e[i].
struct LtcSegs5 {
    s: array<vec3f, 5>,
    e: array<vec3f, 5>,
}

struct LtcSegs6 {
    s: array<vec3f, 6>,
    e: array<vec3f, 6>,
}

// One segment a → b clipped at z > 0, with the running exit/entry points of the closing edge.
struct LtcClippedSeg {
    s: vec3f,
    e: vec3f,
    exit: vec3f,
    entry: vec3f,
}

// Twin: one step of ltc_core::batch's clip_segments (the crossing as in ltc_clip_to_horizon).
fn ltc_clip_segment(a: vec3f, b: vec3f, exit: vec3f, entry: vec3f) -> LtcClippedSeg {
    let a_in = a.z > 0.0;
    let b_in = b.z > 0.0;
    let crossing = a_in != b_in;
    // d ≠ 0 wherever the segment crosses; elsewhere the crossing is not used.
    let d = select(1.0, a.z - b.z, crossing);
    var p = (-b.z / d) * a + (a.z / d) * b;
    p.z = 0.0;
    let q = select(a, p, crossing);
    return LtcClippedSeg(
        select(q, a, a_in),
        select(q, b, b_in),
        select(exit, q, a_in && !b_in),
        select(entry, q, b_in && !a_in),
    );
}

// The edge vector of the segment (s, e), any lengths (LtcSegs* endpoints are not unit): that of
// the unit vectors ŝ, ê (ltc_edge) without normalizing either: ŝ × ê = r·(s × e) and
// ŝ·ê = r·(s·e) with one r = 1/(|s||e|) for both ends; atan2 (exact edges) takes the
// unnormalized pair as it is. s × e is taken as s × (e − s) when |s| ≤ |e| and as (s − e) × e
// otherwise: the difference's rounding is then relative to the longer end, which the cross
// product with the shorter one keeps at ε/sin θ (and at ε for a short edge of equal ends, as
// ltc_edge's a × (b − a)); s × (e − s) with |s| ≫ |e| would lose e to the rounding of e − s
// (a light's vertex 1e-4 from the point: 0.5% off, conformance kernel's "near vertex" cases).
// Two normalizations cost two divisions and six products more per segment (kernel bench,
// lavapipe: the convex-quad path 1.07× → 1.05× the paper's shader, docs/BENCHMARKS.md). A zero
// end gives 0, as normalize_or_zero's zero vector does.
fn ltc_segment_edge(s: vec3f, e: vec3f, edge: u32) -> vec3f {
    let ls = length(s);
    let le = length(e);
    let l = ls * le;
    let r = select(0.0, 1.0 / l, l > 0.0);
    let s_shorter = ls <= le;
    let c = cross(select(s - e, s, s_shorter), select(e, e - s, s_shorter));
    if (edge == LTC_EDGE_EXACT) {
        let sn = length(c);
        return c * select(r, atan2(sn, dot(s, e)) / sn, sn > 0.0);
    }
    let d = dot(s, e) * r;
    var g: f32;
    if (edge == LTC_EDGE_FAST) {
        g = ltc_fast_fit(abs(d));
    } else {
        g = ltc_theta_over_sin(1.0 - abs(d));
    }
    // θ/sin θ; for obtuse edges π/sin θ − g with sin θ = r·|s × (e − s)| (as ltc_edge).
    let k = select(LTC_PI / max(length(c) * r, 1e-30) - g, g, d > 0.0);
    return c * (r * k);
}

// z of ltc_segment_edge.
fn ltc_segment_z(s: vec3f, e: vec3f, edge: u32) -> f32 {
    return ltc_segment_edge(s, e, edge).z;
}

// Twin: ltc_core::edge::form_factor_vector of the 4 vertices (each normalized once).
fn ltc_quad_form_factor(q: LtcQuad, edge: u32) -> vec3f {
    let u0 = ltc_normalize_or_zero(q.v[0]);
    let u1 = ltc_normalize_or_zero(q.v[1]);
    let u2 = ltc_normalize_or_zero(q.v[2]);
    let u3 = ltc_normalize_or_zero(q.v[3]);
    let sum = ltc_edge(u0, u1, edge) + ltc_edge(u1, u2, edge) + ltc_edge(u2, u3, edge) + ltc_edge(u3, u0, edge);
    return -LTC_INV_TWO_PI * sum;
}

fn ltc_quad_transform(m: mat3x3f, q: LtcQuad) -> LtcQuad {
    return LtcQuad(array<vec3f, 4>(m * q.v[0], m * q.v[1], m * q.v[2], m * q.v[3]));
}

// The quad clipped at z > 0 as 5 segments (4 clipped edges + the closing one).
fn ltc_quad_clip(q: LtcQuad) -> LtcSegs5 {
    var r: LtcSegs5;
    let c0 = ltc_clip_segment(q.v[0], q.v[1], q.v[0], q.v[0]);
    let c1 = ltc_clip_segment(q.v[1], q.v[2], c0.exit, c0.entry);
    let c2 = ltc_clip_segment(q.v[2], q.v[3], c1.exit, c1.entry);
    let c3 = ltc_clip_segment(q.v[3], q.v[0], c2.exit, c2.entry);
    r.s = array<vec3f, 5>(c0.s, c1.s, c2.s, c3.s, c3.exit);
    r.e = array<vec3f, 5>(c0.e, c1.e, c2.e, c3.e, c3.entry);
    return r;
}

fn ltc_segs5_transform(m: mat3x3f, g: LtcSegs5) -> LtcSegs5 {
    var r: LtcSegs5;
    r.s = array<vec3f, 5>(m * g.s[0], m * g.s[1], m * g.s[2], m * g.s[3], m * g.s[4]);
    r.e = array<vec3f, 5>(m * g.e[0], m * g.e[1], m * g.e[2], m * g.e[3], m * g.e[4]);
    return r;
}

fn ltc_segs5_form_factor_z(g: LtcSegs5, edge: u32) -> f32 {
    let sum = ltc_segment_z(g.s[0], g.e[0], edge) + ltc_segment_z(g.s[1], g.e[1], edge)
        + ltc_segment_z(g.s[2], g.e[2], edge) + ltc_segment_z(g.s[3], g.e[3], edge)
        + ltc_segment_z(g.s[4], g.e[4], edge);
    return -LTC_INV_TWO_PI * sum;
}

// 5 segments (a clipped convex quad, transformed) clipped again: 6 segments.
fn ltc_segs5_clip(g: LtcSegs5) -> LtcSegs6 {
    var r: LtcSegs6;
    let c0 = ltc_clip_segment(g.s[0], g.e[0], g.s[0], g.s[0]);
    let c1 = ltc_clip_segment(g.s[1], g.e[1], c0.exit, c0.entry);
    let c2 = ltc_clip_segment(g.s[2], g.e[2], c1.exit, c1.entry);
    let c3 = ltc_clip_segment(g.s[3], g.e[3], c2.exit, c2.entry);
    let c4 = ltc_clip_segment(g.s[4], g.e[4], c3.exit, c3.entry);
    r.s = array<vec3f, 6>(c0.s, c1.s, c2.s, c3.s, c4.s, c4.exit);
    r.e = array<vec3f, 6>(c0.e, c1.e, c2.e, c3.e, c4.e, c4.entry);
    return r;
}

fn ltc_segs6_form_factor_z(g: LtcSegs6, edge: u32) -> f32 {
    let sum = ltc_segment_z(g.s[0], g.e[0], edge) + ltc_segment_z(g.s[1], g.e[1], edge)
        + ltc_segment_z(g.s[2], g.e[2], edge) + ltc_segment_z(g.s[3], g.e[3], edge)
        + ltc_segment_z(g.s[4], g.e[4], edge) + ltc_segment_z(g.s[5], g.e[5], edge);
    return -LTC_INV_TWO_PI * sum;
}

// The vector form factors of LtcSegs5 / LtcSegs6 (their z: ltc_segs5_form_factor_z /
// ltc_segs6_form_factor_z, the same sums): what a textured quad's fetch looks along.

fn ltc_segs5_form_factor(g: LtcSegs5, edge: u32) -> vec3f {
    let sum = ltc_segment_edge(g.s[0], g.e[0], edge) + ltc_segment_edge(g.s[1], g.e[1], edge)
        + ltc_segment_edge(g.s[2], g.e[2], edge) + ltc_segment_edge(g.s[3], g.e[3], edge)
        + ltc_segment_edge(g.s[4], g.e[4], edge);
    return -LTC_INV_TWO_PI * sum;
}

fn ltc_segs6_form_factor(g: LtcSegs6, edge: u32) -> vec3f {
    let sum = ltc_segment_edge(g.s[0], g.e[0], edge) + ltc_segment_edge(g.s[1], g.e[1], edge)
        + ltc_segment_edge(g.s[2], g.e[2], edge) + ltc_segment_edge(g.s[3], g.e[3], edge)
        + ltc_segment_edge(g.s[4], g.e[4], edge) + ltc_segment_edge(g.s[5], g.e[5], edge);
    return -LTC_INV_TWO_PI * sum;
}

// The signed LTC integral of a quad already clipped at the surface's horizon (5 segments): M⁻¹,
// then the cosine's clip (5 → 6 segments), always: unlike the Rust twin, which skips a clip where
// every vertex is above, a GPU runs the lanes of a group in lockstep and a branch that some lanes
// take costs all of them both sides (kernel bench, lavapipe: 1.33× the paper's shader with the
// skip branches, 0.90× without).
fn ltc_segs5_integrate(inv_m: mat3x3f, g: LtcSegs5, edge: u32) -> f32 {
    return ltc_segs6_form_factor_z(ltc_segs5_clip(ltc_segs5_transform(inv_m, g)), edge);
}

// Twin: ltc_core::shade::shade for a light with the flag LTC_LIGHT_CONVEX_QUAD: its world-space
// vertices `w` (a triangle repeats vertex 0), front normal and radiance. `identity_diffuse`:
// Lambert (p.diff_inv_m is the identity; no transform, no second clip).
//
// In clip mode (the default) the normal is not used, so a caller's read of it is dead code: a
// planar polygon's signed integral has the sign of its facing (M⁻¹ keeps the orientation: every
// table's det M⁻¹ > 0, ltc_core::LtcTable::try_new), so a one-sided light's lobe is max(I, 0)
// and a two-sided one's |I|, as in the paper's shader. That equals the twin's
// max(facing · I, 0) except where the point lies on the light's plane within rounding: there
// the twin's facing is 0 and this is the rounding-sized integral of an edge-on polygon
// (conformance kernel, "on plane" cases). Not reading the normal is one storage read per light
// less (kernel bench, lavapipe: 1.06× → 0.92× the paper's shader at 8 lights per point,
// docs/BENCHMARKS.md); a back-facing one-sided light is integrated (to 0) instead of skipped
// (the renderer culls those per tile and per draw: cull.wgsl, ltc_render::culling).
fn ltc_shade_convex_quad(p: LtcPrepared, w: LtcQuad, normal: vec3f, radiance: vec3f, two_sided: bool, m: LtcMaterial, horizon: u32, edge: u32, disney: bool) -> LtcShaded {
    if (horizon == LTC_HORIZON_CLIP) {
        // The surface's horizon once for both lobes, branch-free (see ltc_segs5_integrate); a quad
        // wholly above it becomes its 4 edges and a zero-length closing one.
        let above = ltc_quad_clip(ltc_quad_to_local(p, w));
        let i_spec = ltc_segs5_integrate(p.spec_inv_m, above, edge);
        var i_diff: f32;
        if (disney) {
            i_diff = ltc_segs5_integrate(p.diff_inv_m, above, edge);
        } else {
            // Lambert: the identity leaves the clipped polygon above the cosine's horizon.
            i_diff = ltc_segs5_form_factor_z(above, edge);
        }
        return ltc_combine_lobes(p, m, radiance, ltc_sided_lobe(i_spec, two_sided), ltc_sided_lobe(i_diff, two_sided), disney);
    }
    // The sphere modes integrate the unclipped quad's vector form factor, whose direction needs
    // the facing.
    let lq = ltc_local_quad(p, w, normal);
    let facing = lq.facing;
    if (facing == 0.0 || (!two_sided && facing < 0.0)) {
        return LtcShaded(vec3f(0.0), vec3f(0.0));
    }
    let fs = facing * ltc_quad_form_factor(ltc_quad_transform(p.spec_inv_m, lq.quad), edge);
    let fd = facing * ltc_quad_form_factor(ltc_quad_transform(p.diff_inv_m, lq.quad), edge);
    return ltc_combine_lobes(p, m, radiance, ltc_sphere_integral(fs, horizon), ltc_sphere_integral(fd, horizon), disney);
}

// A convex polygon's clip-mode lobe from its signed integral `i` (see ltc_shade_convex_quad):
// max(i, 0) for a one-sided light, |i| for a two-sided one.
fn ltc_sided_lobe(i: f32, two_sided: bool) -> f32 {
    return select(max(i, 0.0), abs(i), two_sided);
}

// A convex quad light in the shading point's local frame, and its facing (ltc_local_polygon,
// unrolled: the nearest vertex, first of equals).
struct LtcLocalQuad {
    quad: LtcQuad,
    facing: f32,
}

// The world-space quad `w` in the shading point's local frame.
fn ltc_quad_to_local(p: LtcPrepared, w: LtcQuad) -> LtcQuad {
    return LtcQuad(array<vec3f, 4>(p.to_local * (w.v[0] - p.position), p.to_local * (w.v[1] - p.position),
        p.to_local * (w.v[2] - p.position), p.to_local * (w.v[3] - p.position)));
}

fn ltc_local_quad(p: LtcPrepared, w: LtcQuad, normal: vec3f) -> LtcLocalQuad {
    let r0 = w.v[0] - p.position;
    let r1 = w.v[1] - p.position;
    let r2 = w.v[2] - p.position;
    let r3 = w.v[3] - p.position;
    let d0 = dot(r0, r0);
    let d1 = dot(r1, r1);
    let d2 = dot(r2, r2);
    let d3 = dot(r3, r3);
    // The nearest vertex (first of equals, as the loop of ltc_local_polygon).
    var nearest = r0;
    var best = d0;
    if (d1 < best) { best = d1; nearest = r1; }
    if (d2 < best) { best = d2; nearest = r2; }
    if (d3 < best) { best = d3; nearest = r3; }
    return LtcLocalQuad(ltc_quad_to_local(p, w), ltc_facing(normal, nearest));
}

// Twin: ltc_core::shade::sphere_integral.
fn ltc_sphere_integral(f: vec3f, horizon: u32) -> f32 {
    if (horizon == LTC_HORIZON_SPHERE_TABLE) {
        return ltc_sphere_form_factor_table(f);
    }
    return ltc_sphere_form_factor(f);
}

// ---- Textured lights (Heitz et al. 2016 §5.3). Twin: ltc_core::texture. ----------------------
// Pure functions only; the pyramid lives in a storage buffer declared by light_texture.wgsl.

// Twin: ltc_core::texture::LEVEL_GROWTH, and its f32 natural log (`LEVEL_GROWTH.ln()`).
const LTC_LEVEL_GROWTH: f32 = 3.0;
const LTC_LN_LEVEL_GROWTH: f32 = 1.0986123;
// Twin: ltc_core::texture::DEFAULT_FOOTPRINT.
const LTC_DEFAULT_FOOTPRINT: f32 = 0.5;
// f32::MIN_POSITIVE.
const LTC_F32_MIN_POSITIVE: f32 = 1.1754944e-38;

// Twin: ltc_core::texture::TextureFrame (here in the shading point's local frame).
struct LtcTextureFrame {
    origin: vec3f,
    u_axis: vec3f,
    v_axis: vec3f,
}

// Twin: glam's Mat3::inverse (cofactor columns scaled by 1/det, transposed); gives
// ltc_core::Ltc::m from M⁻¹ as Ltc::try_from_inverse does.
fn ltc_inverse(m: mat3x3f) -> mat3x3f {
    let tmp0 = cross(m[1], m[2]);
    let tmp1 = cross(m[2], m[0]);
    let tmp2 = cross(m[0], m[1]);
    let det = dot(m[2], tmp2);
    let inv_det = 1.0 / det;
    return transpose(mat3x3f(tmp0 * inv_det, tmp1 * inv_det, tmp2 * inv_det));
}

// Twin: ltc_core::texture::TextureFrame::uv (the dual basis of (u_axis, v_axis) in the plane).
fn ltc_texture_frame_uv(f: LtcTextureFrame, x: vec3f) -> vec2f {
    let a = f.u_axis;
    let b = f.v_axis;
    let aa = dot(a, a);
    let ab = dot(a, b);
    let bb = dot(b, b);
    let det = aa * bb - ab * ab;
    let d = x - f.origin;
    let da = dot(d, a);
    let db = dot(d, b);
    return vec2f((bb * da - ab * db) / det, (aa * db - ab * da) / det);
}

// Twin: ltc_core::texture::fetch_point. Where the lobe (M⁻¹, M) looks on the light's plane:
// the vector form factor of the clipped, transformed polygon (exact edges, surface horizon then
// cosine horizon, as the integral), intersected with the transformed plane and mapped back by M;
// blur σ = footprint · distance / √area in that space (uv units). Returns (uv, σ, 1), or 0 when
// the lobe sees nothing of the light (the Rust `None`).
fn ltc_fetch_point(inv_m: mat3x3f, m: mat3x3f, local: ptr<function, LtcPolygon>, frame: LtcTextureFrame, footprint: f32) -> vec4f {
    let f = ltc_fetch_form_factor(inv_m, local);
    if (f.w == 0.0) {
        return vec4f(0.0);
    }
    return ltc_fetch_point_at(m, abs(determinant(inv_m)), local, f.xyz, frame, footprint);
}

// The first half of ltc_fetch_point: the lobe's vector form factor over the region the integral
// sees — clipped at the surface's horizon, transformed, clipped at the cosine's horizon, exact
// edges. Returns (f, 1), or 0 when fewer than 3 vertices survive.
fn ltc_fetch_form_factor(inv_m: mat3x3f, local: ptr<function, LtcPolygon>) -> vec4f {
    var above: LtcPolygon;
    ltc_clip_to_horizon(local, &above);
    var ta: LtcPolygon;
    let na = min(above.len, LTC_ONCE_CAPACITY);
    for (var i = 0u; i < na; i++) {
        ta.v[i] = inv_m * above.v[i];
    }
    ta.len = na;
    ltc_clip_to_horizon(&ta, &above);
    if (above.len < 3u) {
        return vec4f(0.0);
    }
    return vec4f(ltc_form_factor_vector(&above, LTC_EDGE_EXACT), 1.0);
}

// The second half of ltc_fetch_point (a stage of its own for the conformance kernel). Twin:
// ltc_core::texture::fetch_point_at, closed form: with `a` the light's area vector in the local
// frame (fan sum), the ray along g = M f meets the light's plane at g (a·v₀)/(a·g); the
// transformed plane's distance is |a·v₀|/|Mᵀa| and its area |det M⁻¹| |Mᵀa|/2 (`det_inv_m` =
// |det M⁻¹|); no polygon is transformed.
fn ltc_fetch_point_at(m: mat3x3f, det_inv_m: f32, local: ptr<function, LtcPolygon>, f: vec3f, frame: LtcTextureFrame, footprint: f32) -> vec4f {
    let n = min((*local).len, LTC_CAPACITY);
    let v0 = (*local).v[0];
    var a = vec3f(0.0);
    var sum = v0;
    for (var i = 1u; i < n; i++) {
        sum += (*local).v[i];
        if (i + 1u < n) {
            a += cross((*local).v[i] - v0, (*local).v[i + 1u] - v0);
        }
    }
    return ltc_fetch_from_plane(m, det_inv_m, a, v0, sum / f32(n), f, frame, footprint);
}

// The plane part of ltc_fetch_point_at, from the light's area vector `a`, a vertex `v0` and the
// centroid (the fallback where `f` runs along the plane). Returns (uv, σ, 1).
fn ltc_fetch_from_plane(m: mat3x3f, det_inv_m: f32, a: vec3f, v0: vec3f, centroid: vec3f, f: vec3f, frame: LtcTextureFrame, footprint: f32) -> vec4f {
    let g = m * f;
    let k = length(transpose(m) * a);
    let offset = dot(a, v0);
    let along = dot(a, g);
    let hit = abs(along) > 1e-12 * length(f) * k && (offset / along) > 0.0;
    let x = select(centroid, g * (offset / along), hit);
    let uv = ltc_texture_frame_uv(frame, x);
    let dist = offset / max(k, LTC_F32_MIN_POSITIVE);
    let area = 0.5 * det_inv_m * k;
    let sigma = footprint * abs(dist) / sqrt(max(area, LTC_F32_MIN_POSITIVE));
    return vec4f(uv, sigma, 1.0);
}

// Twin: ltc_core::texture::LightTexture::lod_for_sigma: log₃(σ/σ₀) clamped to the pyramid
// (`s0` = the finest level's σ, `levels` its level count).
fn ltc_lod_for_sigma(sigma: f32, s0_in: f32, levels: u32) -> f32 {
    let s0 = max(s0_in, LTC_F32_MIN_POSITIVE);
    return clamp(log(max(sigma / s0, 1.0)) / LTC_LN_LEVEL_GROWTH, 0.0, f32(levels - 1u));
}
