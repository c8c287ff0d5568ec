// shadow.wgsl — area-light shadows by the ratio estimator (Heitz, Hill & McGuire, I3D 2018) for a
// polygon light, convex or not (ltc_shadow_estimate) or a disk, sphere, line or tube light
// (ltc_shape_shadow_estimate): the twin of ltc_core::shadow::shadow_sums and shape_shadow_sums, sample for sample
// (the same numbers from the counter-based hash ltc_pcg4d, the same strategies, weights and
// rays; f32 where the reference uses f64 for the light sampler and the sums).
//
// Composed after ltc.wgsl. The stage that includes it defines the visibility query and the
// light's vertices:
//     fn ltc_shadow_visible(origin: vec3f, direction: vec3f, t_max: f32) -> bool
// (true if nothing blocks origin + t·direction for 0 < t < t_max): ltc-render's is a BVH
// traversal (bvh.wgsl), an engine's can be its own ray query or BVH;
//     fn ltc_shadow_vertex(light: u32, k: u32) -> vec3f
// (vertex k of light `light`, world space): ltc-render's reads ltc_lights; and the light's
// triangles, the polygon sampler's:
//     fn ltc_shadow_triangles(light: u32, count: u32) -> u32
//     fn ltc_shadow_triangle(light: u32, k: u32, count: u32) -> vec3u
// (their count, and triangle k's vertex indices): for convex lights `count − 2` and
// ltc_fan_triangle(k, count); for a concave one the CPU sampler's ear clipping
// (ltc_core::ground_truth::polygon_triangles), which ltc-render uploads with its BVH.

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

// Twin: ltc_core::ground_truth::PolygonSampler for a polygon light of `count` ≤ 16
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
    triangles: u32, // ltc_shadow_triangles: count − 2 for a convex light's fan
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

// Triangle k's weight: its solid angle, or its area.
fn ltc_fan_weight(s: LtcPolygonSampler, k: u32, spherical: bool) -> f32 {
    let t = ltc_shadow_triangle(s.light, k, s.count);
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
    s.triangles = min(ltc_shadow_triangles(light, s.count), s.count - 2u);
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
    for (var k = 0u; k < s.triangles; k++) {
        solid += ltc_fan_weight(s, k, true);
    }
    s.spherical = solid >= LTC_MIN_SPHERICAL_SOLID_ANGLE;
    s.valid = !all(s.normal == vec3f(0.0)) && solid > 0.0 && s.plane_d != 0.0;
    s.total = solid;
    if (!s.spherical) {
        var area = 0.0;
        for (var k = 0u; k < s.triangles; k++) {
            area += ltc_fan_weight(s, k, false);
        }
        s.total = area;
    }
    return s;
}

// Twin: PolygonSampler::contains.
fn ltc_polygon_sampler_contains(s: LtcPolygonSampler, w: vec3f) -> bool {
    for (var k = 0u; k < s.triangles; k++) {
        let t = ltc_shadow_triangle(s.light, k, s.count);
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
    let triangles = max(s.triangles, 1u);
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
    let t = ltc_shadow_triangle(s.light, idx, s.count);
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
// (Ltc::try_from_inverse), how many strategies are dealt (`strategies`: 3, or 2 for a material
// without a diffuse lobe, ltc_shadow_strategies), their sample counts ⌈(n − j)/k⌉ (j = 0 the
// light, 1 the specular lobe, 2 the diffuse one; 0 for one not dealt), and the running sums.
struct LtcShadowState {
    spec_m: mat3x3f,
    spec_det: f32,
    diff_m: mat3x3f,
    diff_det: f32,
    strategies: u32,
    counts: vec3f,
    to_world: mat3x3f,
    num: vec2f,
    den: vec2f,
    rays: u32,
    blocked: u32,
}

// The strategies a material's samples are dealt to: the light, the specular lobe and, where the
// material has a diffuse lobe, the diffuse one (3); a metal (diffuse colour 0) deals only the
// first two (2). Twin: ltc_core::shadow's `strategies`.
fn ltc_shadow_strategies(m: LtcMaterial) -> u32 {
    return select(3u, 2u, all(m.base_color * (1.0 - m.metallic) == vec3f(0.0)));
}

fn ltc_shadow_state(p: LtcPrepared, samples: u32, strategies: u32) -> LtcShadowState {
    var st: LtcShadowState;
    st.spec_m = ltc_inverse(p.spec_inv_m);
    st.spec_det = abs(determinant(p.spec_inv_m));
    st.diff_m = ltc_inverse(p.diff_inv_m);
    st.diff_det = abs(determinant(p.diff_inv_m));
    let k = select(3u, 2u, strategies == 2u); // any other value: all three
    st.strategies = k;
    let j = vec3u(0u, 1u, 2u);
    let count = (vec3u(samples + k - 1u) - j) / k; // ⌈(n − j)/k⌉ where n > j (wraps, unselected, elsewhere)
    st.counts = vec3f(select(vec3u(0u), count, (vec3u(samples) > j) & (j < vec3u(k))));
    st.to_world = transpose(p.to_local);
    return st;
}

// Sample i's strategy: 0 the light's (the sampler's own), 1 the specular lobe's, 2 the diffuse
// one's.
fn ltc_shadow_strategy(st: ptr<function, LtcShadowState>, i: u32) -> u32 {
    return i % (*st).strategies;
}

// Sample i's direction for the two lobe strategies (1 specular, 2 diffuse).
fn ltc_shadow_lobe_sample(st: ptr<function, LtcShadowState>, i: u32, u: vec2f) -> vec3f {
    if (ltc_shadow_strategy(st, i) == 1u) {
        return ltc_sample_lobe((*st).spec_m, u);
    }
    return ltc_sample_lobe((*st).diff_m, u);
}

// One sample w (local, unit, above the horizon, on the light: the caller checked), whose light
// density is `light_pdf`, reaching the light at distance `dist`: its weights, its ray.
fn ltc_shadow_accumulate(p: LtcPrepared, st: ptr<function, LtcShadowState>, w: vec3f, light_pdf: f32, dist: f32, origin: vec3f) {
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
// (ltc_shadow_pixel_seed), dealt to `strategies` strategies (ltc_shadow_strategies of the
// point's material).
fn ltc_shadow_estimate(p: LtcPrepared, light: u32, count: u32, origin: vec3f, seed: vec2u, samples: u32, strategies: u32) -> LtcShadowState {
    let s = ltc_polygon_sampler(p, light, count);
    var st = ltc_shadow_state(p, samples, strategies);
    if (!s.valid) {
        return st; // no solid angle: nothing to sample
    }
    for (var i = 0u; i < samples; i++) {
        let r = ltc_shadow_numbers(seed, i);
        var w = ltc_shadow_lobe_sample(&st, i, r.xy);
        if (ltc_shadow_strategy(&st, i) == 0u) {
            w = ltc_polygon_sampler_sample(s, r.xy, r.z);
        }
        w = ltc_normalize_or_zero(w);
        if (w.z > 0.0 && ltc_polygon_sampler_contains(s, w)) {
            ltc_shadow_accumulate(p, &st, w, ltc_polygon_sampler_pdf_on(s, w), s.plane_d / dot(s.normal, w), origin);
        }
    }
    return st;
}

// The visible fractions of the specular and diffuse lobes of a polygon light (arguments
// as ltc_shadow_estimate's). Twin: ltc_core::shadow::shadow_ratio for a light that the point
// sees (the caller shades it first and asks only where the result is not 0).
fn ltc_shadow_ratio(p: LtcPrepared, light: u32, count: u32, origin: vec3f, seed: vec2u, samples: u32, strategies: u32) -> LtcShadowRatio {
    var st = ltc_shadow_estimate(p, light, count, origin, seed, samples, strategies);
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

// ---- Shape lights: the light's share drawn by the shape's own sampler ----
// Twin: ltc_core::shadow::shape_shadow_sums with ltc_core::ground_truth::shapes' samplers
// (DiskSampler, ConeSampler, CapsuleSampler), in f32 where they use f64, local frame (the point
// at the origin).

// A shape seen from the point: kind (LTC_SHAPE_*; 0 where there is nothing to aim at: a disk
// edge-on or from behind, one-sided, a point inside a sphere or tube or within a line's radius).
// Disk: centre c, half-axes u, v, unit normal n, dual basis du, dv, area. Sphere: centre c,
// radius r, cone axis n, basis du, dv, sin²σ, 1 − cos σ. Line, tube: ends c (a) and u (b), radius
// r, axis n, length, caps (tube), and what CapsuleSampler samples, the parts the point sees: the
// side's arc (middle normal du, a quarter turn on dv = n × du, v = (half-angle α, its area
// 2α·r·len, 0)), each end sphere's facing cap (1 − cos β: sin2 at a, one_minus_cos at b; 0 where
// not sampled) and area, all of them.
struct LtcShapeSampler {
    kind: u32,
    c: vec3f,
    u: vec3f,
    v: vec3f,
    n: vec3f,
    du: vec3f,
    dv: vec3f,
    area: f32,
    r: f32,
    len: f32,
    sin2: f32,
    one_minus_cos: f32,
    caps: bool,
}

fn ltc_shape_sampler(p: LtcPrepared, s: LtcShapeParams, two_sided: bool) -> LtcShapeSampler {
    var o: LtcShapeSampler;
    o.kind = 0u;
    if (s.kind == LTC_SHAPE_DISK) {
        o.c = p.to_local * (s.pa - p.position);
        o.u = p.to_local * s.pb;
        o.v = p.to_local * s.pc;
        let nn = cross(o.u, o.v);
        let len = length(nn);
        if (!(len > 0.0)) {
            return o;
        }
        o.n = nn / len;
        o.du = cross(o.v, o.n) / dot(o.u, cross(o.v, o.n));
        o.dv = cross(o.n, o.u) / dot(o.v, cross(o.n, o.u));
        o.area = LTC_PI * len;
        let side = -dot(o.n, o.c);
        if (side != 0.0 && (two_sided || side > 0.0)) {
            o.kind = s.kind;
        }
        return o;
    }
    if (s.kind == LTC_SHAPE_SPHERE) {
        o.c = p.to_local * (s.pa - p.position);
        o.r = s.radius;
        let d = length(o.c);
        if (!(d > o.r)) {
            return o;
        }
        o.n = o.c / d;
        o.sin2 = (o.r / d) * (o.r / d);
        let cos_max = sqrt(max((d - o.r) * (d + o.r), 0.0)) / d;
        o.one_minus_cos = o.sin2 / (1.0 + cos_max);
        let b = ltc_orthonormal_basis(o.n);
        o.du = b[0];
        o.dv = b[1];
        o.kind = s.kind;
        return o;
    }
    // Line or tube: a capsule (the line without its caps).
    o.c = p.to_local * (s.pa - p.position);
    o.u = p.to_local * (s.pb - p.position);
    o.r = s.radius;
    let d = o.u - o.c;
    let t = clamp(-dot(o.c, d) / dot(d, d), 0.0, 1.0);
    if (!(length(o.c + t * d) > o.r)) {
        return o;
    }
    o.len = length(d);
    o.n = d / o.len;
    // The side's arc, seen from the axis's nearest point's side.
    let towards = -(o.c - dot(o.c, o.n) * o.n);
    let delta = length(towards);
    var alpha = 0.0;
    if (delta > o.r) {
        o.du = towards / delta;
        alpha = acos(o.r / delta);
    } else {
        o.du = ltc_orthonormal_basis(o.n)[0];
    }
    o.dv = cross(o.n, o.du);
    let side = 2.0 * alpha * o.r * o.len;
    o.v = vec3f(alpha, side, 0.0);
    o.caps = s.kind == LTC_SHAPE_TUBE;
    o.sin2 = ltc_capsule_cap(o.c, -o.n, o.r, o.caps);
    o.one_minus_cos = ltc_capsule_cap(o.u, o.n, o.r, o.caps);
    o.area = side + LTC_TAU * o.r * o.r * (o.sin2 + o.one_minus_cos);
    if (o.area > 0.0) {
        o.kind = s.kind;
    }
    return o;
}

// 1 − cos β of the end sphere at `c` (its cap facing the origin, β = acos(r/|c|)); 0 without
// caps or where that cap lies wholly in the half inside the cylinder (cos γ ≤ −sin β, γ from the
// end's outward axis). Twin: CapsuleSampler::new's omc.
fn ltc_capsule_cap(c: vec3f, outward: vec3f, r: f32, caps: bool) -> f32 {
    let d = length(c);
    let cos_b = r / d;
    let cos_g = -dot(c, outward) / d;
    let hidden = cos_g <= -sqrt(max(1.0 - cos_b * cos_b, 0.0));
    return select(0.0, max((d - r) / d, 0.0), caps && !hidden);
}

// Roots t0 ≤ t1 of a t² + b t + c (stable form; Rust's signum: +1 for b = +0), (−1, −1) where
// none are real. Twin: ground_truth::shapes::quadratic.
fn ltc_quadratic(a: f32, b: f32, c: f32) -> vec2f {
    let disc = b * b - 4.0 * a * c;
    if (!(disc >= 0.0) || a == 0.0) {
        return vec2f(-1.0);
    }
    let sb = select(-1.0, 1.0, (bitcast<u32>(b) & 0x80000000u) == 0u);
    let q = -0.5 * (b + sb * sqrt(disc));
    let x = q / a;
    let y = c / q;
    return vec2f(min(x, y), max(x, y));
}

// The capsule's first hit along the unit w: (t, |n·w|), t ≤ 0 where w misses it.
// Twin: CapsuleSampler::hit.
fn ltc_capsule_hit(s: LtcShapeSampler, w: vec3f) -> vec2f {
    var best = vec2f(-1.0, 0.0);
    let wp = w - dot(w, s.n) * s.n;
    let ap = -s.c + dot(s.c, s.n) * s.n;
    let t0 = ltc_quadratic(dot(wp, wp), 2.0 * dot(wp, ap), dot(ap, ap) - s.r * s.r).x;
    let h = dot(t0 * w - s.c, s.n);
    if (t0 > 0.0 && h >= 0.0 && h <= s.len) {
        best = vec2f(t0, abs(dot((t0 * wp + ap) / s.r, w)));
    }
    if (s.caps) {
        for (var k = 0u; k < 2u; k++) {
            let centre = select(s.c, s.u, k == 1u);
            let sign = select(-1.0, 1.0, k == 1u);
            let t = ltc_quadratic(1.0, -2.0 * dot(w, centre), dot(centre, centre) - s.r * s.r).x;
            let nrm = (t * w - centre) / s.r;
            if (t > 0.0 && sign * dot(nrm, s.n) >= 0.0 && (best.x <= 0.0 || t < best.x)) {
                best = vec2f(t, abs(dot(nrm, w)));
            }
        }
    }
    return best;
}

// Distance to the emitter along the unit w (≤ 0: a miss) and the solid-angle density there.
fn ltc_shape_sampler_hit(s: LtcShapeSampler, w: vec3f) -> vec2f {
    if (s.kind == LTC_SHAPE_DISK) {
        let cos_l = dot(s.n, w);
        let t = dot(s.n, s.c) / cos_l;
        if (!(t > 0.0) || !(t - t == 0.0)) {
            return vec2f(-1.0, 0.0);
        }
        let rel = t * w - s.c;
        let x = dot(rel, s.du);
        let y = dot(rel, s.dv);
        if (x * x + y * y > 1.0) {
            return vec2f(-1.0, 0.0);
        }
        return vec2f(t, t * t / (s.area * abs(cos_l)));
    }
    if (s.kind == LTC_SHAPE_SPHERE) {
        // |w × axis|² ≤ sin²σ on the near side (ConeSampler::pdf's test; sin²σ = 1 − cos²σ).
        let x = cross(w, s.n);
        if (!(dot(w, s.n) > 0.0) || dot(x, x) > s.sin2) {
            return vec2f(-1.0, 0.0);
        }
        let b = dot(w, s.c);
        let cc = dot(s.c, s.c) - s.r * s.r;
        let q = b + sqrt(max(b * b - cc, 0.0));
        return vec2f(select(b, cc / q, q > 0.0), 1.0 / (LTC_TAU * s.one_minus_cos));
    }
    let h = ltc_capsule_hit(s, w);
    if (!(h.x > 0.0)) {
        return vec2f(-1.0, 0.0);
    }
    return vec2f(h.x, h.x * h.x / (s.area * h.y));
}

// Twin: ltc_core::ground_truth::shapes::cone_direction — uniform in the cone of half-angle σ
// about the unit `axis` (t1, t2 completing the basis): 1 − cos θ = u.x·(1 − cos σ), φ = 2π·u.y.
fn ltc_cone_direction(axis: vec3f, t1: vec3f, t2: vec3f, one_minus_cos: f32, u: vec2f) -> vec3f {
    let omc = u.x * one_minus_cos;
    let sin_t = sqrt(max(omc * (2.0 - omc), 0.0));
    let phi = LTC_TAU * u.y;
    return (1.0 - omc) * axis + sin_t * (cos(phi) * t1 + sin(phi) * t2);
}

// A direction towards the emitter from three uniform numbers (0 for a sample on a part the point
// does not see). Twin: each sampler's sample.
fn ltc_shape_sampler_sample(s: LtcShapeSampler, u: vec2f, pick: f32) -> vec3f {
    if (s.kind == LTC_SHAPE_DISK) {
        let d = ltc_concentric_disk(u);
        return ltc_normalize_or_zero(s.c + d.x * s.u + d.y * s.v);
    }
    if (s.kind == LTC_SHAPE_SPHERE) {
        return normalize(ltc_cone_direction(s.n, s.du, s.dv, s.one_minus_cos, u));
    }
    var q: vec3f;
    var nrm: vec3f;
    let caps = LTC_TAU * s.r * s.r;
    if (pick * s.area < s.v.y) {
        let phi = s.v.x * (2.0 * u.y - 1.0);
        nrm = cos(phi) * s.du + sin(phi) * s.dv;
        q = s.c + u.x * s.len * s.n + s.r * nrm;
    } else {
        // The facing cap of the end sphere picked by area, uniform in 1 − cos θ about the
        // direction from its centre to the origin.
        let at_a = pick * s.area < s.v.y + caps * s.sin2;
        let centre = select(s.u, s.c, at_a);
        let omc = select(s.one_minus_cos, s.sin2, at_a);
        let sign = select(1.0, -1.0, at_a);
        let to = -normalize(centre);
        let b = ltc_orthonormal_basis(to);
        nrm = ltc_cone_direction(to, b[0], b[1], omc, u);
        if (sign * dot(nrm, s.n) < 0.0) {
            return vec3f(0.0); // the half inside the cylinder
        }
        q = centre + s.r * nrm;
    }
    // Convex: a surface point is seen from the origin iff it faces it.
    return select(vec3f(0.0), ltc_normalize_or_zero(q), dot(nrm, -q) > 0.0);
}

// The estimator's running sums for a shape light with parameters `s` (world space, as
// lighting.wgsl's ltc_stored_shape_params gives them), arguments otherwise as
// ltc_shadow_estimate's. Twin: ltc_core::shadow::shape_shadow_sums.
fn ltc_shape_shadow_estimate(p: LtcPrepared, s: LtcShapeParams, two_sided: bool, origin: vec3f, seed: vec2u, samples: u32, strategies: u32) -> LtcShadowState {
    let sampler = ltc_shape_sampler(p, s, two_sided);
    var st = ltc_shadow_state(p, samples, strategies);
    if (sampler.kind == 0u) {
        return st; // nothing to aim at
    }
    for (var i = 0u; i < samples; i++) {
        let r = ltc_shadow_numbers(seed, i);
        var w = ltc_shadow_lobe_sample(&st, i, r.xy);
        if (ltc_shadow_strategy(&st, i) == 0u) {
            w = ltc_shape_sampler_sample(sampler, r.xy, r.z);
        }
        w = ltc_normalize_or_zero(w);
        if (w.z > 0.0) {
            let hit = ltc_shape_sampler_hit(sampler, w);
            if (hit.y > 0.0) {
                ltc_shadow_accumulate(p, &st, w, hit.y, hit.x, origin);
            }
        }
    }
    return st;
}
