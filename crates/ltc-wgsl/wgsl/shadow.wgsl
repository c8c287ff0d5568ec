// shadow.wgsl — area-light shadows by the ratio estimator (Heitz, Hill & McGuire, I3D 2018) for a
// convex polygon light: the twin of ltc_core::shadow::shadow_ratio, sample for sample
// (the same numbers from the counter-based hash ltc_pcg4d, the same strategies, weights and
// rays; f32 where the reference uses f64 for the light sampler and the sums).
//
// Composed after ltc.wgsl. The stage that includes it defines the visibility query and the
// light's vertices:
//     fn ltc_shadow_visible(origin: vec3f, direction: vec3f, t_max: f32) -> bool
// (true if nothing blocks origin + t·direction for 0 < t < t_max): ltc-render's is a BVH
// traversal (bvh.wgsl), an engine's can be its own ray query or BVH;
//     fn ltc_shadow_vertex(light: u32, k: u32) -> vec3f
// (vertex k of light `light`, world space): ltc-render's reads ltc_lights.

// Twin: ltc_core::shadow::SHADOW_STREAM.
const LTC_SHADOW_STREAM: u32 = 0x5ad01a71u;
// Twin: ltc_core::shadow::SHADOW_RAY_SHRINK.
const LTC_SHADOW_RAY_SHRINK: f32 = 1e-4;
// Twin: ltc_core::ground_truth::MIN_SPHERICAL_SOLID_ANGLE (below it the light is sampled by area).
const LTC_MIN_SPHERICAL_SOLID_ANGLE: f32 = 3e-4;

// Twin: ltc_core::shadow::ShadowRatio (visible fraction per lobe, rays cast, rays blocked).
struct LtcShadowRatio {
    specular: f32,
    diffuse: f32,
    rays: u32,
    blocked: u32,
}

// Twin: ltc_core::rng::pcg4d (Jarzynski & Olano 2020; u32 arithmetic wraps in WGSL as in Rust's
// wrapping_* calls).
fn ltc_pcg4d(v_in: vec4u) -> vec4u {
    var v = v_in * 1664525u + vec4u(1013904223u);
    v.x += v.y * v.w;
    v.y += v.z * v.x;
    v.z += v.x * v.y;
    v.w += v.y * v.z;
    v = v ^ (v >> vec4u(16u));
    v.x += v.y * v.w;
    v.y += v.z * v.x;
    v.z += v.x * v.y;
    v.w += v.y * v.z;
    return v;
}

// Twin: ltc_core::rng::unit_f32.
fn ltc_unit_float(x: u32) -> f32 {
    return f32(x >> 8u) * (1.0 / 16777216.0);
}

// Twin: ltc_core::shadow::pixel_seed, as its (low, high) words.
fn ltc_shadow_pixel_seed(seed: u32, pixel: u32, light: u32) -> vec2u {
    return vec2u(pixel, seed + light * 0x9e3779b9u);
}

// Twin: ltc_core::shadow::sample_numbers.
fn ltc_shadow_numbers(seed: vec2u, i: u32) -> vec3f {
    let h = ltc_pcg4d(vec4u(seed.x, seed.y, i, LTC_SHADOW_STREAM));
    return vec3f(ltc_unit_float(h.x), ltc_unit_float(h.y), ltc_unit_float(h.z));
}

// Twin: ltc_core::ltc::concentric_disk (Shirley–Chiu).
fn ltc_concentric_disk(u: vec2f) -> vec2f {
    let o = 2.0 * u - vec2f(1.0);
    if (o.x == 0.0 && o.y == 0.0) {
        return vec2f(0.0);
    }
    var r = o.y;
    var theta = 0.5 * LTC_PI - 0.25 * LTC_PI * (o.x / o.y);
    if (abs(o.x) > abs(o.y)) {
        r = o.x;
        theta = 0.25 * LTC_PI * (o.y / o.x);
    }
    return r * vec2f(cos(theta), sin(theta));
}

// Twin: ltc_core::Ltc::sample — a cosine sample (Malley) mapped by M.
fn ltc_sample_lobe(m: mat3x3f, u: vec2f) -> vec3f {
    let d = ltc_concentric_disk(u);
    let c = vec3f(d, sqrt(max(1.0 - dot(d, d), 0.0)));
    return normalize(m * c);
}

// Twin: ltc_core::Ltc::eval — the density D(w) of the LTC with inverse inv_m, |det inv_m| = det.
fn ltc_eval_lobe(inv_m: mat3x3f, det: f32, w: vec3f) -> f32 {
    let w0 = inv_m * w;
    let l = length(w0);
    let z = w0.z / l;
    if (!(z > 0.0)) {
        return 0.0;
    }
    return (z * LTC_FRAC_1_PI) * det / (l * l * l);
}

// Twin: ltc_core::numerics::angle_between_f64.
fn ltc_angle_between(a: vec3f, b: vec3f) -> f32 {
    return atan2(length(cross(a, b)), dot(a, b));
}

// Twin: ltc_core::ground_truth::triangle_solid_angle (Van Oosterom & Strackee).
fn ltc_triangle_solid_angle(a_in: vec3f, b_in: vec3f, c_in: vec3f) -> f32 {
    let a = normalize(a_in);
    let b = normalize(b_in);
    let c = normalize(c_in);
    return 2.0 * atan2(abs(dot(a, cross(b, c))), 1.0 + dot(a, b) + dot(b, c) + dot(c, a));
}

// Twin: ltc_core::ground_truth::inside_triangle (the cone spanned by a, b, c).
fn ltc_inside_triangle(a: vec3f, b: vec3f, c: vec3f, w: vec3f) -> bool {
    let s = dot(a, cross(b, c));
    if (s == 0.0) {
        return false;
    }
    return dot(w, cross(a, b)) * s >= 0.0 && dot(w, cross(b, c)) * s >= 0.0 && dot(w, cross(c, a)) * s >= 0.0;
}

// Twin: ltc_core::ground_truth::sample_spherical_triangle (Arvo 1995, pbrt-v4).
fn ltc_sample_spherical_triangle(a: vec3f, b: vec3f, c: vec3f, u: vec2f) -> vec3f {
    let n_ab = ltc_normalize_or_zero(cross(a, b));
    let n_bc = ltc_normalize_or_zero(cross(b, c));
    let n_ca = ltc_normalize_or_zero(cross(c, a));
    if (all(n_ab == vec3f(0.0)) || all(n_bc == vec3f(0.0)) || all(n_ca == vec3f(0.0))) {
        return a;
    }
    let alpha = ltc_angle_between(n_ab, -n_ca);
    let beta = ltc_angle_between(n_bc, -n_ab);
    let gamma = ltc_angle_between(n_ca, -n_bc);
    let a_pi = alpha + beta + gamma;
    let ap_pi = LTC_PI + u.x * (a_pi - LTC_PI);
    let sin_alpha = sin(alpha);
    let cos_alpha = cos(alpha);
    let sin_ap = sin(ap_pi);
    let cos_ap = cos(ap_pi);
    let sin_phi = sin_ap * cos_alpha - cos_ap * sin_alpha;
    let cos_phi = cos_ap * cos_alpha + sin_ap * sin_alpha;
    let k1 = cos_phi + cos_alpha;
    let k2 = sin_phi - sin_alpha * dot(a, b);
    let cos_bp = clamp((k2 + (k2 * cos_phi - k1 * sin_phi) * cos_alpha) / ((k2 * sin_phi + k1 * cos_phi) * sin_alpha), -1.0, 1.0);
    let sin_bp = ltc_safe_sqrt(1.0 - cos_bp * cos_bp);
    let cp = cos_bp * a + sin_bp * ltc_normalize_or_zero(c - dot(c, a) * a);
    let cos_theta = 1.0 - u.y * (1.0 - dot(cp, b));
    let sin_theta = ltc_safe_sqrt(1.0 - cos_theta * cos_theta);
    return normalize(cos_theta * b + sin_theta * ltc_normalize_or_zero(cp - dot(cp, b) * b));
}

// Twin: ltc_core::ground_truth::PolygonSampler for a convex polygon light of `count` ≤ 16
// vertices, read through the includer's `ltc_shadow_vertex(light, k)` (world space) and taken
// relative to the shading point in its local frame. Its ear clipping cuts a convex polygon into
// the fan t_k = (v[n−1], v[k], v[k+1]) for k < n − 3 and t_{n−3} = (v[n−3], v[n−2], v[n−1]) —
// for a quad (v3, v0, v1), (v1, v2, v3), for a triangle (v0, v1, v2) — sampled by solid angle
// (by area below LTC_MIN_SPHERICAL_SOLID_ANGLE), a triangle picked in proportion to its weight.
// No arrays: every vertex is read where it is used, in loops whose trip counts are the light's
// (measured on lavapipe: copying the vertices into a 16-slot array cost every light of the frame
// 2.6× the frame's shadows, whatever path it took).
struct LtcPolygonSampler {
    light: u32,
    count: u32,
    to_local: mat3x3f,
    position: vec3f,
    total: f32,
    normal: vec3f,
    plane_d: f32,
    spherical: bool, // sampled by solid angle (else by area)
    valid: bool,     // it subtends a solid angle (PolygonSampler::new would give Some)
}

// Vertex k of the sampler's light, relative to the point, local frame.
fn ltc_sampler_vertex(s: LtcPolygonSampler, k: u32) -> vec3f {
    return s.to_local * (ltc_shadow_vertex(s.light, k) - s.position);
}

// The vertex indices of fan triangle k of a convex `count`-gon.
fn ltc_fan_triangle(k: u32, count: u32) -> vec3u {
    if (k + 3u < count) {
        return vec3u(count - 1u, k, k + 1u);
    }
    return vec3u(count - 3u, count - 2u, count - 1u);
}

// Fan triangle k's weight: its solid angle, or its area.
fn ltc_fan_weight(s: LtcPolygonSampler, k: u32, spherical: bool) -> f32 {
    let t = ltc_fan_triangle(k, s.count);
    let a = ltc_sampler_vertex(s, t.x);
    let b = ltc_sampler_vertex(s, t.y);
    let c = ltc_sampler_vertex(s, t.z);
    if (spherical) {
        return ltc_triangle_solid_angle(a, b, c);
    }
    return 0.5 * length(cross(b - a, c - a));
}

fn ltc_polygon_sampler(p: LtcPrepared, light: u32, count: u32) -> LtcPolygonSampler {
    var s: LtcPolygonSampler;
    s.light = light;
    s.count = clamp(count, 3u, LTC_MAX_VERTICES);
    s.to_local = p.to_local;
    s.position = p.position;
    let n = s.count;
    var c = vec3f(0.0);
    for (var i = 0u; i < n; i++) {
        c += ltc_sampler_vertex(s, i);
    }
    c = c / f32(n);
    var area_vec = vec3f(0.0);
    for (var i = 0u; i < n; i++) {
        area_vec += cross(ltc_sampler_vertex(s, i) - c, ltc_sampler_vertex(s, (i + 1u) % n) - c);
    }
    s.normal = ltc_normalize_or_zero(area_vec);
    s.plane_d = dot(s.normal, c);
    var solid = 0.0;
    for (var k = 0u; k + 2u < n; k++) {
        solid += ltc_fan_weight(s, k, true);
    }
    s.spherical = solid >= LTC_MIN_SPHERICAL_SOLID_ANGLE;
    s.valid = !all(s.normal == vec3f(0.0)) && solid > 0.0 && s.plane_d != 0.0;
    s.total = solid;
    if (!s.spherical) {
        var area = 0.0;
        for (var k = 0u; k + 2u < n; k++) {
            area += ltc_fan_weight(s, k, false);
        }
        s.total = area;
    }
    return s;
}

// Twin: PolygonSampler::contains.
fn ltc_polygon_sampler_contains(s: LtcPolygonSampler, w: vec3f) -> bool {
    for (var k = 0u; k + 2u < s.count; k++) {
        let t = ltc_fan_triangle(k, s.count);
        if (ltc_inside_triangle(ltc_sampler_vertex(s, t.x), ltc_sampler_vertex(s, t.y), ltc_sampler_vertex(s, t.z), w)) {
            return true;
        }
    }
    return false;
}

// Twin: PolygonSampler::pdf, for a direction on the light (`contains`).
fn ltc_polygon_sampler_pdf_on(s: LtcPolygonSampler, w: vec3f) -> f32 {
    if (s.spherical) {
        return 1.0 / s.total;
    }
    let cos_l = dot(s.normal, w);
    let t = s.plane_d / cos_l;
    return t * t / (s.total * abs(cos_l));
}

// Twin: PolygonSampler::sample.
fn ltc_polygon_sampler_sample(s: LtcPolygonSampler, u: vec2f, pick: f32) -> vec3f {
    let triangles = s.count - 2u;
    var target_weight = pick * s.total;
    var idx = triangles - 1u;
    for (var k = 0u; k < triangles; k++) {
        let w = ltc_fan_weight(s, k, s.spherical);
        if (target_weight < w) {
            idx = k;
            break;
        }
        target_weight -= w;
    }
    let t = ltc_fan_triangle(idx, s.count);
    let a = ltc_sampler_vertex(s, t.x);
    let b = ltc_sampler_vertex(s, t.y);
    let c = ltc_sampler_vertex(s, t.z);
    if (s.spherical) {
        return ltc_sample_spherical_triangle(normalize(a), normalize(b), normalize(c), u);
    }
    let su = sqrt(u.x);
    return normalize((1.0 - su) * a + su * (1.0 - u.y) * b + su * u.y * c);
}

// What every sample needs of the point: the lobes as shading uses them, M for sampling them
// (Ltc::try_from_inverse), the strategies' sample counts ⌈(n − j)/3⌉ (j = 0 the light, 1 the
// specular lobe, 2 the diffuse one), and the running sums.
struct LtcShadowState {
    spec_m: mat3x3f,
    spec_det: f32,
    diff_m: mat3x3f,
    diff_det: f32,
    counts: vec3f,
    to_world: mat3x3f,
    num: vec2f,
    den: vec2f,
    rays: u32,
    blocked: u32,
}

fn ltc_shadow_state(p: LtcPrepared, samples: u32) -> LtcShadowState {
    var st: LtcShadowState;
    st.spec_m = ltc_inverse(p.spec_inv_m);
    st.spec_det = abs(determinant(p.spec_inv_m));
    st.diff_m = ltc_inverse(p.diff_inv_m);
    st.diff_det = abs(determinant(p.diff_inv_m));
    st.counts = vec3f(f32((samples + 2u) / 3u), f32((max(samples, 1u) + 1u) / 3u), f32(max(samples, 2u) / 3u));
    st.to_world = transpose(p.to_local);
    return st;
}

// Sample i's direction for the two lobe strategies (i % 3 = 1 specular, 2 diffuse; 0 is the
// light's, the sampler's own).
fn ltc_shadow_lobe_sample(st: ptr<function, LtcShadowState>, i: u32, u: vec2f) -> vec3f {
    if (i % 3u == 1u) {
        return ltc_sample_lobe((*st).spec_m, u);
    }
    return ltc_sample_lobe((*st).diff_m, u);
}

// One sample w (local, unit, above the horizon, on the light: the caller checked), whose light
// density is `light_pdf`, towards the light's plane (normal, plane_d): its weights, its ray.
fn ltc_shadow_accumulate(p: LtcPrepared, st: ptr<function, LtcShadowState>, w: vec3f, light_pdf: f32, normal: vec3f, plane_d: f32, origin: vec3f) {
    let d_spec = ltc_eval_lobe(p.spec_inv_m, (*st).spec_det, w);
    let d_diff = ltc_eval_lobe(p.diff_inv_m, (*st).diff_det, w);
    let pdf = dot((*st).counts, vec3f(light_pdf, d_spec, d_diff));
    // (x − x == 0 is false for infinities and NaN: a finiteness test.)
    if (!(pdf > 0.0) || !(pdf - pdf == 0.0)) {
        return;
    }
    let g = vec2f(d_spec, d_diff) / pdf;
    if (!(g.x + g.y > 0.0) || !all(g - g == vec2f(0.0))) {
        return;
    }
    let dist = plane_d / dot(normal, w);
    if (!(dist > 0.0) || !(dist - dist == 0.0)) {
        return;
    }
    // The ray's end: just short of the light, on the line from the shading point (the
    // reference's ray); aimed at from the caller's offset origin, so that the offset cannot
    // carry the ray past the light into its own geometry.
    let end = p.position + ltc_normalize_or_zero((*st).to_world * w) * (dist * (1.0 - LTC_SHADOW_RAY_SHRINK));
    let seg = end - origin;
    let len = length(seg);
    (*st).rays += 1u;
    (*st).den += g;
    if (!(len > 0.0) || ltc_shadow_visible(origin, seg / len, len)) {
        (*st).num += g;
    } else {
        (*st).blocked += 1u;
    }
}

fn ltc_shadow_finish(st: ptr<function, LtcShadowState>) -> LtcShadowRatio {
    var out = LtcShadowRatio(1.0, 1.0, (*st).rays, (*st).blocked);
    if ((*st).blocked > 0u) {
        let den = (*st).den;
        let ratio = clamp((*st).num / max(den, vec2f(1e-30)), vec2f(0.0), vec2f(1.0));
        out.specular = select(1.0, ratio.x, den.x > 0.0);
        out.diffuse = select(1.0, ratio.y, den.y > 0.0);
    }
    return out;
}

// The estimator's running sums for convex polygon light `light` (`count` vertices, 3 ≤ count ≤
// 16, read through `ltc_shadow_vertex`) at the prepared point, from `samples` shadow rays
// leaving `origin` (the point, offset off its surface by the caller) with the numbers of `seed`
// (ltc_shadow_pixel_seed).
fn ltc_shadow_estimate(p: LtcPrepared, light: u32, count: u32, origin: vec3f, seed: vec2u, samples: u32) -> LtcShadowState {
    let s = ltc_polygon_sampler(p, light, count);
    var st = ltc_shadow_state(p, samples);
    if (!s.valid) {
        return st; // no solid angle: nothing to sample
    }
    for (var i = 0u; i < samples; i++) {
        let r = ltc_shadow_numbers(seed, i);
        var w = ltc_shadow_lobe_sample(&st, i, r.xy);
        if (i % 3u == 0u) {
            w = ltc_polygon_sampler_sample(s, r.xy, r.z);
        }
        w = ltc_normalize_or_zero(w);
        if (w.z > 0.0 && ltc_polygon_sampler_contains(s, w)) {
            ltc_shadow_accumulate(p, &st, w, ltc_polygon_sampler_pdf_on(s, w), s.normal, s.plane_d, origin);
        }
    }
    return st;
}

// The visible fractions of the specular and diffuse lobes of a convex polygon light (arguments
// as ltc_shadow_estimate's). Twin: ltc_core::shadow::shadow_ratio for a light that the point
// sees (the caller shades it first and asks only where the result is not 0).
fn ltc_shadow_ratio(p: LtcPrepared, light: u32, count: u32, origin: vec3f, seed: vec2u, samples: u32) -> LtcShadowRatio {
    var st = ltc_shadow_estimate(p, light, count, origin, seed, samples);
    return ltc_shadow_finish(&st);
}

// The numerator and denominator sums per lobe, (specular num, den, diffuse num, den) over the
// samples: what a denoiser filters, numerator and denominator apart (Heitz et al. 2018, §5).
fn ltc_shadow_sums(st: LtcShadowState, samples: u32) -> vec4f {
    return vec4f(st.num.x, st.den.x, st.num.y, st.den.y) / f32(max(samples, 1u));
}

// The visible fractions (specular, diffuse) from (filtered) sums: 1 where a lobe's denominator is
// 0 (no information), else num/den in [0, 1]. Equal sums (no ray blocked around) give exactly 1.
fn ltc_shadow_ratio_from_sums(sums: vec4f) -> vec2f {
    let spec = select(1.0, clamp(sums.x / sums.y, 0.0, 1.0), sums.y > 0.0);
    let diff = select(1.0, clamp(sums.z / sums.w, 0.0, 1.0), sums.w > 0.0);
    return vec2f(spec, diff);
}
