// shadow.wgsl — area-light shadows by the ratio estimator (Heitz, Hill & McGuire, I3D 2018) for a
// convex triangle or quad light: the twin of ltc_core::shadow::shadow_ratio, sample for sample
// (the same numbers from the counter-based hash ltc_pcg4d, the same strategies, weights and
// rays; f32 where the reference uses f64 for the light sampler and the sums).
//
// Composed after ltc.wgsl. The stage that includes it defines the visibility query
//     fn ltc_shadow_visible(origin: vec3f, direction: vec3f, t_max: f32) -> bool
// (true if nothing blocks origin + t·direction for 0 < t < t_max): ltc-render's is a BVH
// traversal (bvh.wgsl), an engine's can be its own ray query or BVH.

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

// Twin: ltc_core::ground_truth::PolygonSampler for a convex triangle or quad (vertices relative
// to the shading point, local frame): its ear-clipping triangulation of such a polygon is
// (v3, v0, v1), (v1, v2, v3) for a quad and (v0, v1, v2) for a triangle.
struct LtcQuadSampler {
    a0: vec3f,
    b0: vec3f,
    c0: vec3f,
    a1: vec3f,
    b1: vec3f,
    c1: vec3f,
    w0: f32,     // the first triangle's solid angle (spherical) or area
    total: f32,  // both triangles' (the first's alone for a triangle)
    normal: vec3f,
    plane_d: f32,
    two: bool,       // a quad: the second triangle exists
    spherical: bool, // sampled by solid angle (else by area)
    valid: bool,     // it subtends a solid angle (PolygonSampler::new would give Some)
}

fn ltc_quad_sampler(v0: vec3f, v1: vec3f, v2: vec3f, v3: vec3f, count: u32) -> LtcQuadSampler {
    var s: LtcQuadSampler;
    let quad = count >= 4u;
    let n = select(3.0, 4.0, quad);
    let c = (v0 + v1 + v2 + select(vec3f(0.0), v3, quad)) / n;
    var area_vec = cross(v0 - c, v1 - c) + cross(v1 - c, v2 - c);
    if (quad) {
        area_vec += cross(v2 - c, v3 - c) + cross(v3 - c, v0 - c);
    } else {
        area_vec += cross(v2 - c, v0 - c);
    }
    s.normal = ltc_normalize_or_zero(area_vec);
    s.plane_d = dot(s.normal, c);
    s.two = quad;
    if (quad) {
        s.a0 = v3;
        s.b0 = v0;
        s.c0 = v1;
        s.a1 = v1;
        s.b1 = v2;
        s.c1 = v3;
    } else {
        s.a0 = v0;
        s.b0 = v1;
        s.c0 = v2;
    }
    var w0 = ltc_triangle_solid_angle(s.a0, s.b0, s.c0);
    var w1 = select(0.0, ltc_triangle_solid_angle(s.a1, s.b1, s.c1), quad);
    s.spherical = w0 + w1 >= LTC_MIN_SPHERICAL_SOLID_ANGLE;
    s.valid = !all(s.normal == vec3f(0.0)) && w0 + w1 > 0.0 && s.plane_d != 0.0;
    if (!s.spherical) {
        w0 = 0.5 * length(cross(s.b0 - s.a0, s.c0 - s.a0));
        w1 = select(0.0, 0.5 * length(cross(s.b1 - s.a1, s.c1 - s.a1)), quad);
    }
    s.w0 = w0;
    s.total = w0 + w1;
    return s;
}

fn ltc_quad_sampler_contains(s: LtcQuadSampler, w: vec3f) -> bool {
    return ltc_inside_triangle(s.a0, s.b0, s.c0, w) || (s.two && ltc_inside_triangle(s.a1, s.b1, s.c1, w));
}

// Twin: PolygonSampler::pdf (solid-angle density; 0 where w misses).
fn ltc_quad_sampler_pdf(s: LtcQuadSampler, w: vec3f) -> f32 {
    if (!ltc_quad_sampler_contains(s, w)) {
        return 0.0;
    }
    if (s.spherical) {
        return 1.0 / s.total;
    }
    let cos_l = dot(s.normal, w);
    let t = s.plane_d / cos_l;
    return t * t / (s.total * abs(cos_l));
}

// Twin: PolygonSampler::sample.
fn ltc_quad_sampler_sample(s: LtcQuadSampler, u: vec2f, pick: f32) -> vec3f {
    let second = s.two && !(pick * s.total < s.w0);
    let a = select(s.a0, s.a1, second);
    let b = select(s.b0, s.b1, second);
    let c = select(s.c0, s.c1, second);
    if (s.spherical) {
        return ltc_sample_spherical_triangle(normalize(a), normalize(b), normalize(c), u);
    }
    let su = sqrt(u.x);
    return normalize((1.0 - su) * a + su * (1.0 - u.y) * b + su * u.y * c);
}

// The visible fractions of the specular and diffuse lobes of the convex triangle or quad light
// `q` (world space; `count` 3 or 4) at the prepared point, from `samples` shadow rays leaving
// `origin` (the point, offset off its surface by the caller) with the numbers of `seed`
// (ltc_shadow_pixel_seed). Twin: ltc_core::shadow::shadow_ratio for a light that the point sees
// (the caller shades it first and asks only where the result is not 0).
fn ltc_shadow_ratio(p: LtcPrepared, q: LtcQuad, count: u32, origin: vec3f, seed: vec2u, samples: u32) -> LtcShadowRatio {
    var out = LtcShadowRatio(1.0, 1.0, 0u, 0u);
    let s = ltc_quad_sampler(
        p.to_local * (q.v[0] - p.position),
        p.to_local * (q.v[1] - p.position),
        p.to_local * (q.v[2] - p.position),
        p.to_local * (q.v[3] - p.position),
        count,
    );
    if (!s.valid) {
        return out; // no solid angle: nothing to sample
    }
    // The lobes as shading uses them, and M for sampling them (Ltc::try_from_inverse).
    let spec_m = ltc_inverse(p.spec_inv_m);
    let spec_det = abs(determinant(p.spec_inv_m));
    let diff_m = ltc_inverse(p.diff_inv_m);
    let diff_det = abs(determinant(p.diff_inv_m));
    // Samples dealt to each strategy: ⌈(n − j)/3⌉ for the j-th.
    let n0 = f32((samples + 2u) / 3u);
    let n1 = f32((max(samples, 1u) - 1u + 2u) / 3u);
    let n2 = f32((max(samples, 2u) - 2u + 2u) / 3u);
    let to_world = transpose(p.to_local);
    var num = vec2f(0.0);
    var den = vec2f(0.0);
    for (var i = 0u; i < samples; i++) {
        let r = ltc_shadow_numbers(seed, i);
        let strategy = i % 3u;
        var w: vec3f;
        if (strategy == 0u) {
            w = ltc_sample_lobe(spec_m, r.xy);
        } else if (strategy == 1u) {
            w = ltc_sample_lobe(diff_m, r.xy);
        } else {
            w = ltc_quad_sampler_sample(s, r.xy, r.z);
        }
        w = ltc_normalize_or_zero(w);
        if (!(w.z > 0.0) || !ltc_quad_sampler_contains(s, w)) {
            continue;
        }
        let d_spec = ltc_eval_lobe(p.spec_inv_m, spec_det, w);
        let d_diff = ltc_eval_lobe(p.diff_inv_m, diff_det, w);
        let pdf = n0 * d_spec + n1 * d_diff + n2 * ltc_quad_sampler_pdf(s, w);
        // (x − x == 0 is false for infinities and NaN: a finiteness test.)
        if (!(pdf > 0.0) || !(pdf - pdf == 0.0)) {
            continue;
        }
        let g = vec2f(d_spec, d_diff) / pdf;
        if (!(g.x + g.y > 0.0) || !all(g - g == vec2f(0.0))) {
            continue;
        }
        let dist = s.plane_d / dot(s.normal, w);
        if (!(dist > 0.0) || !(dist - dist == 0.0)) {
            continue;
        }
        // The ray's end: just short of the light, on the line from the shading point (the
        // reference's ray); aimed at from the caller's offset origin, so that the offset cannot
        // carry the ray past the light into its own geometry.
        let end = p.position + ltc_normalize_or_zero(to_world * w) * (dist * (1.0 - LTC_SHADOW_RAY_SHRINK));
        let seg = end - origin;
        let len = length(seg);
        out.rays += 1u;
        den += g;
        if (!(len > 0.0) || ltc_shadow_visible(origin, seg / len, len)) {
            num += g;
        } else {
            out.blocked += 1u;
        }
    }
    if (out.blocked > 0u) {
        let ratio = clamp(num / max(den, vec2f(1e-30)), vec2f(0.0), vec2f(1.0));
        out.specular = select(1.0, ratio.x, den.x > 0.0);
        out.diffuse = select(1.0, ratio.y, den.y > 0.0);
    }
    return out;
}
