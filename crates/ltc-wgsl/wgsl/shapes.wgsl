// shapes.wgsl — disk (ellipse), sphere, line and tube lights with LTCs (Heitz & Hill 2017).
// Twin of ltc_core::shapes: the same steps in the same order (see its module docs for the
// method and where it approximates). Composed with ltc.wgsl (the segment clip of the convex-quad
// path, the edge integrals, the sphere formulas) and lighting.wgsl (the LTC_PATH_* bits). No
// LtcPolygon: every outline is integrated from registers (see "Streamed outlines"), so the
// shape path needs no polygon buffers and costs what its own kind's code costs.

// A shape light relative to nothing yet: kind (LTC_SHAPE_*), parameters in world space (disk:
// centre, half-axes u, v, unit normal; sphere: centre, radius; line, tube: ends, radius).
// (Member names never end in a digit: see LtcMaterial.)
struct LtcShapeParams {
    kind: u32,
    pa: vec3f,
    pb: vec3f,
    pc: vec3f,
    normal: vec3f,
    radius: f32,
}

// Twin: ltc_core::shapes::TUBE_ARC_POINTS.
const LTC_TUBE_ARC_POINTS: u32 = 3u;
// Twin: ltc_core::shapes::ELLIPSE_POLYGON_VERTICES.
const LTC_ELLIPSE_POLYGON_VERTICES: u32 = 16u;

// Twin: ltc_core::shapes::segment_distance.
fn ltc_segment_distance(a: vec3f, b: vec3f) -> f32 {
    let d = b - a;
    let t = clamp(-dot(a, d) / dot(d, d), 0.0, 1.0);
    return length(a + t * d);
}

// Twin: ltc_core::shapes::third_angle_sin_cos — (sin, cos) of acos(a)/3 to ~1e-4 (the cone
// root's starting point; its Newton step polishes it).
fn ltc_third_angle_sin_cos(a: f32) -> vec2f {
    let x = abs(a);
    let p = 1.5707288 + x * (-0.2121144 + x * (0.074261 + x * -0.0187293));
    let acos_x = sqrt(max(1.0 - x, 0.0)) * p;
    var phi = acos_x;
    if (a < 0.0) {
        phi = 3.1415927 - acos_x;
    }
    let y = phi * (1.0 / 3.0);
    let y2 = y * y;
    let sn = y * (1.0 - y2 * (1.0 / 6.0 - y2 * (1.0 / 120.0 - y2 * (1.0 / 5040.0))));
    let cs = 1.0 - y2 * (0.5 - y2 * (1.0 / 24.0 - y2 * (1.0 / 720.0)));
    return vec2f(sn, cs);
}

// Twin: ltc_core::shapes::cone_root.
fn ltc_cone_root(t: f32, m: f32, e: f32, lo_in: f32, hi_in: f32) -> f32 {
    var lo = min(lo_in, hi_in);
    var hi = hi_in;
    let t3 = t * (1.0 / 3.0);
    let p = m - t * t3;
    let q = t3 * (2.0 * t3 * t3 - m) - e;
    let r = sqrt(max(-p * (1.0 / 3.0), 0.0));
    var arg = 1.0;
    if (r > 0.0) {
        arg = clamp(-0.5 * q / (r * r * r), -1.0, 1.0);
    }
    let sc = ltc_third_angle_sin_cos(arg);
    let s3 = sc.x;
    let c3 = sc.y;
    let largest = 2.0 * r * c3 - t3;
    let z = 2.0 * r * (-0.5 * c3 - 0.8660254 * s3) - t3;
    var x = largest;
    if (-z > largest && z < 0.0) {
        let gamma = e / z;
        let beta = (gamma - m) / z;
        let root = sqrt(max(beta * beta - 4.0 * gamma, 0.0));
        if (beta <= 0.0) {
            x = 0.5 * (root - beta);
        } else {
            x = -2.0 * gamma / (beta + root);
        }
    }
    if (!(x > lo && x < hi)) {
        x = select(lo, hi, x >= hi);
    }
    let kx = ((x + t) * x + m) * x - e;
    let dk = (3.0 * x + 2.0 * t) * x + m;
    if (kx > 0.0) {
        hi = x;
    } else {
        lo = x;
    }
    let next = x - kx / dk;
    return select(0.5 * (lo + hi), next, next >= lo && next <= hi);
}

// Twin: ltc_core::shapes::Cone — the ellipse scaled to |c| = 1, e = det(u, v, c)², the root
// x = −μ of the dual cone's characteristic polynomial and K′(x); `ok` false for an ellipse
// centred on the origin or seen edge-on.
struct LtcCone {
    c: vec3f,
    u: vec3f,
    v: vec3f,
    e: f32,
    x: f32,
    dk: f32,
    ok: bool,
}

// Twin: ltc_core::shapes::unit_scale — the power of two k with k²·cc in [1, 4) (exact
// scaling), or 0 for cc zero, infinite or NaN.
fn ltc_unit_scale(cc: f32) -> f32 {
    if (!(cc > 0.0 && cc <= 3.4028235e38)) {
        return 0.0;
    }
    let e = i32(bitcast<u32>(cc) >> 23u) - 127;
    return bitcast<f32>(u32(127 - (e >> 1u)) << 23u);
}

// Twin: ltc_core::shapes::cone.
fn ltc_cone(c_in: vec3f, u_in: vec3f, v_in: vec3f) -> LtcCone {
    var r: LtcCone;
    r.ok = false;
    let k = ltc_unit_scale(dot(c_in, c_in));
    if (!(k > 0.0)) {
        return r;
    }
    let c = c_in * k;
    let u = u_in * k;
    let v = v_in * k;
    let n = cross(u, v);
    let nn = dot(n, n);
    let det = dot(c, n);
    let e = det * det;
    if (!(e > 0.0) || !(nn > 0.0)) {
        return r;
    }
    let cc = dot(c, c);
    let t = dot(u, u) + dot(v, v) - cc;
    let uc = cross(u, c);
    let vc = cross(v, c);
    let m = nn - dot(uc, uc) - dot(vc, vc);
    let x = ltc_cone_root(t, m, e, e / nn, cc);
    r = LtcCone(c, u, v, e, x, max(3.0 * x * x + 2.0 * t * x + m, x * x), true);
    return r;
}

// Twin: ltc_core::shapes::Cone::axis — the cone's unit axis (the null vector of S + xI, the
// largest cross product of two of its rows) on the ellipse's side; zero for a doubly degenerate S.
fn ltc_cone_axis(k: LtcCone) -> vec3f {
    let c = k.c;
    let u = k.u;
    let v = k.v;
    let x = k.x;
    let r0 = u.x * u + v.x * v - c.x * c + x * vec3f(1.0, 0.0, 0.0);
    let r1 = u.y * u + v.y * v - c.y * c + x * vec3f(0.0, 1.0, 0.0);
    let r2 = u.z * u + v.z * v - c.z * c + x * vec3f(0.0, 0.0, 1.0);
    let a = cross(r0, r1);
    let b = cross(r0, r2);
    let d = cross(r1, r2);
    let la = dot(a, a);
    let lb = dot(b, b);
    let ld = dot(d, d);
    var axis = d;
    if (la >= lb && la >= ld) {
        axis = a;
    } else if (lb >= ld) {
        axis = b;
    }
    if (dot(axis, c) < 0.0) {
        axis = -axis;
    }
    return ltc_normalize_or_zero(axis);
}

// Twin: ltc_core::shapes::ellipse_form_factor (the equivalent-sphere vector form factor).
fn ltc_ellipse_form_factor(c_in: vec3f, u_in: vec3f, v_in: vec3f) -> vec3f {
    let k = ltc_cone(c_in, u_in, v_in);
    if (!k.ok) {
        return vec3f(0.0);
    }
    let ff = min(sqrt(k.e / (k.x * k.dk)), 1.0);
    let axis = ltc_cone_axis(k);
    if (any(axis != vec3f(0.0))) {
        return ff * axis;
    }
    return ff * k.c;
}

// Twin: ltc_core::shapes::cone_section — the ellipse where the plane ⊥ the cone's axis cuts
// the cone of directions of (c, u, v): centre √x·â, conjugate half-axes the columns of the
// pivoted Cholesky factor of S restricted to that plane (its last entry from det = e/x); `ok`
// false where the cone is degenerate or the section not finite (the caller keeps (c, u, v)).
struct LtcSection {
    c: vec3f,
    u: vec3f,
    v: vec3f,
    ok: bool,
}

fn ltc_cone_section(c_in: vec3f, u_in: vec3f, v_in: vec3f) -> LtcSection {
    return ltc_section_of_cone(ltc_cone(c_in, u_in, v_in), c_in, u_in, v_in);
}

// The same from the ellipse's cone `k` (of c_in, u_in, v_in).
fn ltc_section_of_cone(k: LtcCone, c_in: vec3f, u_in: vec3f, v_in: vec3f) -> LtcSection {
    var r = LtcSection(c_in, u_in, v_in, false);
    if (!k.ok) {
        return r;
    }
    let a = ltc_cone_axis(k);
    if (all(a == vec3f(0.0))) {
        return r;
    }
    let basis = ltc_orthonormal_basis(a);
    let c = k.c;
    let u = k.u;
    let v = k.v;
    let u1 = dot(u, basis[0]);
    let u2 = dot(u, basis[1]);
    let v1 = dot(v, basis[0]);
    let v2 = dot(v, basis[1]);
    let c1 = dot(c, basis[0]);
    let c2 = dot(c, basis[1]);
    var s00 = u1 * u1 + v1 * v1 - c1 * c1;
    let s11 = u2 * u2 + v2 * v2 - c2 * c2;
    let s01 = u1 * u2 + v1 * v2 - c1 * c2;
    var b1 = basis[0];
    var b2 = basis[1];
    if (s11 > s00) {
        b1 = basis[1];
        b2 = basis[0];
        s00 = s11;
    }
    let rx = sqrt(k.x);
    let l00 = sqrt(s00);
    let l11 = sqrt(k.e) / (rx * l00);
    let w1 = l00 * b1 + (s01 / l00) * b2;
    let big = 3.4028235e38;
    if (l00 > 0.0 && abs(l11) <= big && all(abs(w1) <= vec3f(big))) {
        r = LtcSection(rx * a, w1, l11 * b2, true);
    }
    return r;
}

// Twin: ltc_core::shapes::ellipse_form_factor_z — the z of ltc_ellipse_form_factor for an
// ellipse wholly above z = 0, from the adjugate of S + xI (no eigenvector).
fn ltc_ellipse_form_factor_z(c_in: vec3f, u_in: vec3f, v_in: vec3f) -> f32 {
    return ltc_cone_form_factor_z(ltc_cone(c_in, u_in, v_in));
}

// The same from the ellipse's cone (shared with its section where a lobe may need both).
fn ltc_cone_form_factor_z(k: LtcCone) -> f32 {
    if (!k.ok) {
        return 0.0;
    }
    let c = k.c;
    let u = k.u;
    let v = k.v;
    let s00 = u.x * u.x + v.x * v.x - c.x * c.x + k.x;
    let s11 = u.y * u.y + v.y * v.y - c.y * c.y + k.x;
    let s01 = u.x * u.y + v.x * v.y - c.x * c.y;
    let adj = max(s00 * s11 - s01 * s01, 0.0);
    return min(sqrt(k.e * adj / k.x) / k.dk, 1.0);
}

// Twin: ltc_core::shapes::CIRCLE_TOLERANCE.
const LTC_CIRCLE_TOLERANCE: f32 = 4e-6;

// Twin: ltc_core::shapes::is_circle.
fn ltc_is_circle(u: vec3f, v: vec3f) -> bool {
    let uu = dot(u, u);
    return abs(uu - dot(v, v)) <= LTC_CIRCLE_TOLERANCE * uu && abs(dot(u, v)) <= LTC_CIRCLE_TOLERANCE * uu;
}

// Twin: ltc_core::shapes::circle_form_factor_z — the z of a circle's vector form factor (wholly
// above z = 0) in closed form, from the disk's view factors to elements parallel and
// perpendicular to it, written without cancellation.
fn ltc_circle_form_factor_z(c: vec3f, u: vec3f, v: vec3f) -> f32 {
    let n = cross(u, v);
    let nn = dot(n, n);
    if (!(nn > 0.0)) {
        return 0.0;
    }
    let r2 = 0.5 * (dot(u, u) + dot(v, v));
    let dn = dot(c, n);
    let t = dn / nn;
    let h2 = dn * t;
    let par = c - t * n;
    let rho2 = dot(par, par);
    let rho = sqrt(rho2);
    let r = sqrt(r2);
    let s = sqrt((h2 + (rho - r) * (rho - r)) * (h2 + (rho + r) * (rho + r)));
    if (!(s > 0.0)) {
        return 0.0;
    }
    let k = h2 + r2 - rho2;
    let x = select(4.0 * h2 * rho2 / (s - k), s + k, k >= 0.0);
    let f = (x * select(1.0, -1.0, dn < 0.0) * n.z + 2.0 * abs(dn) * par.z) / (s * (s + h2 + rho2 + r2));
    return clamp(f, 0.0, 1.0);
}

// Twin: ltc_core::shapes::lambert_ellipse — the identity lobe's integral of an ellipse wholly
// above z = 0: a circle's closed form, else its cone.
// `ellipses` false (LTC_PATH_ELLIPSES not set: every disk is a circle, ltc_core's
// Disk::is_circle, so ltc_is_circle holds in every shading frame) takes the circle's closed form
// without the test: on a driver that runs both sides of a branch under a mask (lavapipe), the
// cone's code would cost every circle.
fn ltc_lambert_ellipse(c: vec3f, u: vec3f, v: vec3f, ellipses: bool) -> f32 {
    if (!ellipses || ltc_is_circle(u, v)) {
        return ltc_circle_form_factor_z(c, u, v);
    }
    return ltc_ellipse_form_factor_z(c, u, v);
}

// Twin: ltc_core::shapes::circle_section — ltc_cone_section for a circle (u ⊥ v, |u| = |v|), in
// closed form up to a scale: the cone's axis bisects the two rim generators in the plane of the
// point and the circle's axis; c′ = hP²n̂ + (P² − 4R²)c∥, u′ = R((P² − 4ρ²)ê − 4ρh n̂),
// v′ = 2RP√(L+L−)ŵ, all divided by P², with P − 2ρ and P − 2R taken as sums of
// h²/(L± + |ρ ± R|).
fn ltc_circle_section(c_in: vec3f, u_in: vec3f, v_in: vec3f) -> LtcSection {
    var r = LtcSection(c_in, u_in, v_in, false);
    let k = ltc_unit_scale(dot(c_in, c_in));
    if (!(k > 0.0)) {
        return r;
    }
    let c = c_in * k;
    let u = u_in * k;
    let v = v_in * k;
    let uu = dot(u, u);
    let nh = ltc_normalize_or_zero(cross(u, v));
    if (all(nh == vec3f(0.0))) {
        return r;
    }
    let rad = sqrt(0.5 * (uu + dot(v, v)));
    let h = dot(c, nh);
    let par = c - h * nh;
    let rho = length(par);
    var e = ltc_normalize_or_zero(par);
    if (all(e == vec3f(0.0))) {
        e = u * (1.0 / sqrt(uu));
    }
    let w = cross(nh, e);
    let h2 = h * h;
    let m = abs(rho - rad);
    let l1 = sqrt(h2 + (rho + rad) * (rho + rad));
    let l2 = sqrt(h2 + m * m);
    let a1 = h2 / (l1 + rho + rad);
    let b2 = h2 / (l2 + m);
    let far = rho >= rad;
    let p_rho = select(a1 + l2 + m, a1 + b2, far);
    let p_r = select(a1 + b2, a1 + l2 + m, far);
    let p = l1 + l2;
    let inv = 1.0 / (p * p);
    let c2 = h * nh + (p_r * (p + 2.0 * rad) * inv) * par;
    let u2 = rad * ((p_rho * (p + 2.0 * rho) * inv) * e - (4.0 * rho * h * inv) * nh);
    let v2 = (2.0 * rad * sqrt(l1 * l2) / p) * w;
    let big = vec3f(3.4028235e38);
    let ok = all(abs(c2) <= big) && all(abs(u2) <= big) && all(abs(v2) <= big)
        && dot(c2, c2) > 0.0 && dot(u2, u2) > 0.0 && dot(v2, v2) > 0.0;
    if (ok) {
        r = LtcSection(c2, u2, v2, true);
    }
    return r;
}

// Twin: ltc_core::shapes::inverse_quadratic_integral — ∫_{y0}^{y1} dy/(a0 − m y²) with
// p = (y, w), w² = 1 − y², q = a0 − m: the series near a circle, atan's difference by atan2
// (m < 0), else the logarithms ±ln(P²/(q + m w²)).
fn ltc_inverse_quadratic_integral(a0: f32, m: f32, q: f32, p0: vec2f, p1: vec2f) -> f32 {
    let mu = m / a0;
    let d = 1.0 - mu * p0.x * p1.x;
    let dy = p1.x - p0.x;
    let delta = dy / d;
    let z = mu * delta * delta;
    if (d > 0.0 && abs(z) < 0.0625) {
        return delta / a0 * (1.0 + z * (1.0 / 3.0 + z * (0.2 + z * (1.0 / 7.0 + z * (1.0 / 9.0)))));
    }
    if (mu < 0.0) {
        let k = sqrt(-mu);
        return atan2(k * dy, d) / (k * a0);
    }
    let ra = sqrt(a0);
    let rm = sqrt(m);
    return (ltc_log_ratio(ra, rm, m, q, p1) - ltc_log_ratio(ra, rm, m, q, p0)) / (2.0 * ra * rm);
}

fn ltc_log_ratio(ra: f32, rm: f32, m: f32, q: f32, p: vec2f) -> f32 {
    let pp = ra + rm * abs(p.x);
    let l = log(pp * pp / (q + m * p.y * p.y));
    return select(l, -l, p.x < 0.0);
}

// Twin: ltc_core::shapes::straddling_circle_lambert — the Lambert lobe's integral of the part
// above z = 0 of a straddling circle, exact: on its closed-form section (c′ ⊥ u′ ⊥ v′), the arc's
// ∮(q × dq)_z/|q|² in three elementary integrals, closed by the horizon's signed azimuth
// atan τ0 − atan τ1. 0 where the section is degenerate or the result not finite.
fn ltc_straddling_circle_lambert(c_in: vec3f, u_in: vec3f, v_in: vec3f) -> f32 {
    let sec = ltc_circle_section(c_in, u_in, v_in);
    if (!sec.ok) {
        return 0.0;
    }
    let c = sec.c;
    let u = sec.u;
    var v = sec.v;
    if (dot(cross(u, v), c) > 0.0) {
        v = -v;
    }
    let arc = ltc_visible_arc(c.z, u.z, v.z);
    if (!arc.valid) {
        return 0.0;
    }
    let cos_a = arc.cos_a;
    let sin_a = arc.sin_a;
    let c0 = arc.start.x;
    let s0 = arc.start.y;
    let c1 = arc.end.x;
    let s1 = arc.end.y;
    let cc = dot(c, c);
    let a2 = dot(u, u);
    let b2 = dot(v, v);
    let a = cc + a2;
    let b = cc + b2;
    let m = a2 - b2;
    let n0 = cross(u, v).z;
    let n1 = cross(c, v).z;
    let n2 = -cross(c, u).z;
    let rab = sqrt(a * b);
    let half_pi = 1.5707964;
    let tau = 6.2831855;
    let raw = atan2(rab * 2.0 * sin_a * cos_a, a * c0 * c1 + b * s0 * s1);
    var span = raw;
    if (cos_a < 0.0) {
        if (raw <= half_pi) {
            span = raw + tau;
        }
    } else if (raw >= -half_pi) {
        span = max(raw, 0.0);
    } else {
        span = raw + tau;
    }
    let j0 = span / rab;
    let jc = ltc_inverse_quadratic_integral(a, m, b, vec2f(s0, c0), vec2f(s1, c1));
    let js = ltc_inverse_quadratic_integral(b, -m, a, vec2f(c1, s1), vec2f(c0, s0));
    let t0 = (n1 * s0 - n2 * c0) / cc;
    let t1 = (n1 * s1 - n2 * c1) / cc;
    let chord = atan2(t0 - t1, 1.0 + t0 * t1);
    let f = -(n0 * j0 + n1 * jc + n2 * js + chord) / tau;
    return select(0.0, f, abs(f) <= 3.4028235e38);
}

// Twin: ltc_core::shapes::ellipse_above.
fn ltc_ellipse_above(c: vec3f, u: vec3f, v: vec3f) -> bool {
    return c.z > 0.0 && c.z * c.z > u.z * u.z + v.z * v.z;
}

// ---- Streamed outlines ---------------------------------------------------------------------------
// The outlines below (a tube's 10 vertices, an ellipse's visible part of 16) are integrated edge
// by edge as they are built, with no array at all: each edge is clipped at the surface's horizon
// as one segment (ltc_clip_segment, as in ltc_quad_clip), the segment goes straight into the
// Lambert sum and, through M⁻¹, into the cosine's clip of each lobe; the closing segments (from
// where a chain leaves z > 0 to where it re-enters) come last. Every value lives in registers
// whatever the driver unrolls: function-local arrays indexed in loops are what made this path
// 18-20× the quad path on lavapipe. The outlines are convex as seen from the origin and a linear
// map keeps them so (one exit, one entry per clip), and the same segments in the same order as
// ltc_quad_clip / ltc_segs5_clip give the result of the Rust twin's clip up to rounding.

// One clip at z > 0 of a chain of segments, summing the z of their edge vectors.
struct LtcChain {
    exit: vec3f,
    entry: vec3f,
    sum: f32,
}

fn ltc_chain_add(ch: LtcChain, a: vec3f, b: vec3f, edge: u32) -> LtcChain {
    let c = ltc_clip_segment(a, b, ch.exit, ch.entry);
    return LtcChain(c.exit, c.entry, ch.sum + ltc_segment_z(c.s, c.e, edge));
}

// The chain's integral: its segments and the closing one, −Σ/2π.
fn ltc_chain_close(ch: LtcChain, edge: u32) -> f32 {
    return -LTC_INV_TWO_PI * (ch.sum + ltc_segment_z(ch.exit, ch.entry, edge));
}

// An outline being integrated: the surface's clip (its sum is the Lambert lobe) and the cosine's
// clip of the specular lobe and, for Disney diffuse, of the diffuse lobe.
struct LtcOutlineStream {
    surface: LtcChain,
    spec: LtcChain,
    diff: LtcChain,
}

// The surface-clipped segment (s, e) into both lobes' cosine clips.
fn ltc_stream_lobes(o: LtcOutlineStream, p: LtcPrepared, s: vec3f, e: vec3f, edge: u32, disney: bool) -> LtcOutlineStream {
    var r = o;
    r.spec = ltc_chain_add(o.spec, p.spec_inv_m * s, p.spec_inv_m * e, edge);
    if (disney) {
        r.diff = ltc_chain_add(o.diff, p.diff_inv_m * s, p.diff_inv_m * e, edge);
    }
    return r;
}

// The outline's first edge a → b (the cosine clips start at its clipped start, as
// ltc_segs5_clip's do).
fn ltc_stream_begin(p: LtcPrepared, a: vec3f, b: vec3f, edge: u32, disney: bool) -> LtcOutlineStream {
    let c = ltc_clip_segment(a, b, a, a);
    let s = p.spec_inv_m * c.s;
    let d = p.diff_inv_m * c.s;
    let o = LtcOutlineStream(
        LtcChain(c.exit, c.entry, ltc_segment_z(c.s, c.e, edge)),
        LtcChain(s, s, 0.0),
        LtcChain(d, d, 0.0),
    );
    return ltc_stream_lobes(o, p, c.s, c.e, edge, disney);
}

// The next edge a → b.
fn ltc_stream_edge(o: LtcOutlineStream, p: LtcPrepared, a: vec3f, b: vec3f, edge: u32, disney: bool) -> LtcOutlineStream {
    let c = ltc_clip_segment(a, b, o.surface.exit, o.surface.entry);
    var r = o;
    r.surface = LtcChain(c.exit, c.entry, o.surface.sum + ltc_segment_z(c.s, c.e, edge));
    return ltc_stream_lobes(r, p, c.s, c.e, edge, disney);
}

// Both lobes' integrals (x: specular, y: diffuse) of the streamed outline of orientation `sign`,
// each max(·, 0) (ltc_integrate_above).
fn ltc_stream_close(o: LtcOutlineStream, p: LtcPrepared, sign: f32, edge: u32, disney: bool) -> vec2f {
    let x = ltc_stream_lobes(o, p, o.surface.exit, o.surface.entry, edge, disney);
    var i = vec2f(ltc_chain_close(x.spec, edge), ltc_chain_close(o.surface, edge));
    if (disney) {
        i.y = ltc_chain_close(x.diff, edge);
    }
    return max(sign * i, vec2f(0.0));
}

// The unclipped vector form factors of both lobes' M⁻¹-transformed outline (the sphere modes),
// edge by edge, each vertex normalized once per lobe.
struct LtcVectorStream {
    spec_first: vec3f,
    spec_prev: vec3f,
    spec: vec3f,
    diff_first: vec3f,
    diff_prev: vec3f,
    diff: vec3f,
}

fn ltc_vector_begin(p: LtcPrepared, a: vec3f) -> LtcVectorStream {
    let s = ltc_normalize_or_zero(p.spec_inv_m * a);
    let d = ltc_normalize_or_zero(p.diff_inv_m * a);
    return LtcVectorStream(s, s, vec3f(0.0), d, d, vec3f(0.0));
}

fn ltc_vector_edge(o: LtcVectorStream, p: LtcPrepared, b: vec3f, edge: u32) -> LtcVectorStream {
    let s = ltc_normalize_or_zero(p.spec_inv_m * b);
    let d = ltc_normalize_or_zero(p.diff_inv_m * b);
    return LtcVectorStream(o.spec_first, s, o.spec + ltc_edge(o.spec_prev, s, edge), o.diff_first, d, o.diff + ltc_edge(o.diff_prev, d, edge));
}

// Both lobes through the horizon-clipped sphere of their vector form factors.
fn ltc_vector_close(o: LtcVectorStream, sign: f32, horizon: u32, edge: u32) -> vec2f {
    let fs = (-LTC_INV_TWO_PI * sign) * (o.spec + ltc_edge(o.spec_prev, o.spec_first, edge));
    let fd = (-LTC_INV_TWO_PI * sign) * (o.diff + ltc_edge(o.diff_prev, o.diff_first, edge));
    return vec2f(ltc_sphere_integral(fs, horizon), ltc_sphere_integral(fd, horizon));
}

// ---- Outlines ---------------------------------------------------------------------------------

// Twin: ltc_core::shapes::horizon_normal — the unit normal of the image under M⁻¹ of the
// surface's horizon plane, on the side of M⁻¹z (z for the identity).
fn ltc_horizon_normal(inv_m: mat3x3f) -> vec3f {
    var h = cross(inv_m[0], inv_m[1]);
    if (dot(h, inv_m[2]) < 0.0) {
        h = -h;
    }
    let n = ltc_normalize_or_zero(h);
    return select(n, vec3f(0.0, 0.0, 1.0), all(n == vec3f(0.0)));
}

// Twin: ltc_core::shapes::ellipse_visible_polygon — the part on the positive side of the plane
// through the origin with unit normal `h` of an ellipse that straddles it, as
// LTC_ELLIPSE_POLYGON_VERTICES vertices facing the origin, built on the section of its cone
// (ltc_cone_section; c, u, v below are the section's): `first` and `last` exactly on the plane, between them 14 area-keeping vertices c + s·(cos t·u + sin t·v), t
// stepping by (cos_d, sin_d) from (ct, st) (the vertices are generated where they are used, see
// ltc_visible_ellipse_lobes); `valid` false where the ellipse is wholly below (the Rust twin's 0
// vertices).
struct LtcVisibleEllipse {
    c: vec3f,
    u: vec3f,
    v: vec3f,
    s: f32,
    cos_d: f32,
    sin_d: f32,
    ct: f32,
    st: f32,
    first: vec3f,
    last: vec3f,
    valid: bool,
}

fn ltc_ellipse_visible_polygon(c_in: vec3f, u_in: vec3f, v_in: vec3f, h: vec3f) -> LtcVisibleEllipse {
    return ltc_section_visible_polygon(ltc_cone_section(c_in, u_in, v_in), h);
}

// The same from the ellipse's section (ltc_section_of_cone, when the caller has the cone).
fn ltc_section_visible_polygon(section: LtcSection, h: vec3f) -> LtcVisibleEllipse {
    var e: LtcVisibleEllipse;
    let c = section.c;
    let u = section.u;
    var v = section.v;
    if (dot(cross(u, v), c) > 0.0) {
        v = -v;
    }
    let arc = ltc_visible_arc(dot(h, c), dot(h, u), dot(h, v));
    e.valid = arc.valid;
    e.ct = arc.start.x;
    e.st = arc.start.y;
    let m = f32(LTC_ELLIPSE_POLYGON_VERTICES - 2u);
    let step = 2.0 * acos(arc.cos_a) / (m + 1.0);
    e.sin_d = sin(step);
    e.cos_d = cos(step);
    var ratio = 1.0;
    if (e.sin_d > 1e-4) {
        ratio = step / e.sin_d;
    }
    e.s = (sqrt(1.0 + (m - 1.0) * (m + 1.0) * ratio) - 1.0) / (m - 1.0);
    e.c = c;
    e.u = u;
    e.v = v;
    let first = c + e.ct * u + e.st * v;
    e.first = first - dot(h, first) * h;
    let last = c + arc.end.x * u + arc.end.y * v;
    e.last = last - dot(h, last) * h;
    return e;
}

// Twin: ltc_core::shapes::VisibleArc — the arc t ∈ [φ − α, φ + α] of c + u cos t + v sin t on
// the positive side of the plane with unit normal h, from h·c, h·u, h·v: cos α, sin α and the
// (cos, sin) of its start and end; `valid` false where the ellipse is wholly on the other side.
struct LtcVisibleArc {
    cos_a: f32,
    sin_a: f32,
    start: vec2f,
    end: vec2f,
    valid: bool,
}

fn ltc_visible_arc(hc: f32, hu: f32, hv: f32) -> LtcVisibleArc {
    let a = length(vec2f(hu, hv));
    let cos_a = clamp(-hc / a, -1.0, 1.0);
    let sin_a = sqrt(max(1.0 - cos_a * cos_a, 0.0));
    let cos_p = hu / a;
    let sin_p = hv / a;
    return LtcVisibleArc(cos_a, sin_a, vec2f(cos_p * cos_a + sin_p * sin_a, sin_p * cos_a - cos_p * sin_a),
        vec2f(cos_p * cos_a - sin_p * sin_a, sin_p * cos_a + cos_p * sin_a), hc > -a);
}

// The angle (cos, sin) of one step further along the visible arc.
fn ltc_arc_step(e: LtcVisibleEllipse, cs: vec2f) -> vec2f {
    return vec2f(cs.x * e.cos_d - cs.y * e.sin_d, cs.y * e.cos_d + cs.x * e.sin_d);
}

fn ltc_arc_vertex(e: LtcVisibleEllipse, cs: vec2f) -> vec3f {
    return e.c + e.s * (cs.x * e.u + cs.y * e.v);
}

// Vertex k (1..=LTC_ELLIPSE_POLYGON_VERTICES) of the visible part once the angle `cs` has
// stepped to it: an arc vertex, the far end (k = N − 1, exactly on the plane), then the first
// again (k = N, the closing edge).
fn ltc_arc_next(e: LtcVisibleEllipse, cs: vec2f, k: u32) -> vec3f {
    var next = ltc_arc_vertex(e, cs);
    if (k == LTC_ELLIPSE_POLYGON_VERTICES - 1u) {
        next = e.last;
    }
    if (k == LTC_ELLIPSE_POLYGON_VERTICES) {
        next = e.first;
    }
    return next;
}

// The visible parts of an ellipse for two lobes, each built in its lobe's cosine space and
// integrated through the cosine's clip (the part above z = 0 passes through, as the Rust twin's
// clip does), vertex by vertex in lockstep (each max(·, 0)): x from `main`, y from `second`
// where `has_second` (else 0): through the cosine's clip where `second_clip`, else (the Lambert
// lobe's part, built above z = 0 in the surface's own space) the z of its form factor as it is
// (the Rust twin's clip differs only where an area-keeping vertex next to an end dips below z = 0:
// within the visible-part stage's tolerance). The vertices are generated as they are used: no array, and one
// loop (the closing edges included) whose iterations a driver skips when no invocation of the
// group needs the polygon. Where `has_second` is a constant false (spheres and tube caps: their
// Lambert lobe is exact) the loop integrates one chain.
fn ltc_visible_ellipse_lobes(main_e: LtcVisibleEllipse, second_e: LtcVisibleEllipse, has_second: bool, second_clip: bool, edge: u32) -> vec2f {
    var main = LtcChain(main_e.first, main_e.first, 0.0);
    var second = LtcChain(second_e.first, second_e.first, 0.0);
    var sum = 0.0;
    var prev_n = ltc_normalize_or_zero(second_e.first);
    var cs = vec2f(main_e.ct, main_e.st);
    var cs2 = vec2f(second_e.ct, second_e.st);
    var prev = main_e.first;
    var prev2 = second_e.first;
    for (var k = 1u; k <= LTC_ELLIPSE_POLYGON_VERTICES; k++) {
        cs = ltc_arc_step(main_e, cs);
        let next = ltc_arc_next(main_e, cs, k);
        main = ltc_chain_add(main, prev, next, edge);
        prev = next;
        if (has_second) {
            cs2 = ltc_arc_step(second_e, cs2);
            let next2 = ltc_arc_next(second_e, cs2, k);
            if (second_clip) {
                second = ltc_chain_add(second, prev2, next2, edge);
            } else {
                let next_n = ltc_normalize_or_zero(next2);
                sum += ltc_edge(prev_n, next_n, edge).z;
                prev_n = next_n;
            }
            prev2 = next2;
        }
    }
    var i = vec2f(ltc_chain_close(main, edge), 0.0);
    if (has_second) {
        i.y = select(-LTC_INV_TWO_PI * sum, ltc_chain_close(second, edge), second_clip);
    }
    return max(i, vec2f(0.0));
}

// The three arc vertices of ltc_cap_arc.
struct LtcArc {
    a: vec3f,
    b: vec3f,
    c: vec3f,
}

// Twin: ltc_core::shapes::cap_arc — the three arc vertices of the cap centred at `e` (half-angle
// formulas, area-keeping radius).
fn ltc_cap_arc(e: vec3f, r: f32, away: vec3f, w_dir: vec3f, half: f32, plus: vec3f, dir: f32) -> LtcArc {
    let e2 = dot(e, e);
    let k = max(e2 - r * r, 0.0) / e2;
    let centre = e * k;
    let rho = r * sqrt(k);
    let out_dir = ltc_normalize_or_zero(away - dot(away, e) / e2 * e);
    let y = dot(plus - centre, out_dir);
    let len = length(vec2f(half, y));
    var cos_b = 1.0;
    if (len > 0.0) {
        cos_b = clamp(y / len, -1.0, 1.0);
    }
    let ch = sqrt(0.5 * (1.0 + cos_b));
    let sh = sqrt(0.5 * (1.0 - cos_b));
    // Δ / sin Δ (Δ = β/2 ∈ [0, π/2]) by the edge integral's polynomial, as the Rust twin.
    let ratio = ltc_theta_over_sin(1.0 - ch);
    let s = rho * 0.5 * (sqrt(1.0 + 8.0 * ratio) - 1.0);
    let side = (s * sh * dir) * w_dir;
    let mid = centre + (s * ch) * out_dir;
    return LtcArc(mid + side, centre + s * out_dir, mid - side);
}

// A tube's outline and its orientation: +1 where it faces the origin as built, −1 where the
// Rust twin reverses it (a reversed polygon's form factor is the negated one, so the sign is
// applied to the integrals instead of reversing the vertices).
struct LtcCapsuleOutline {
    sa_minus: vec3f,
    sb_minus: vec3f,
    cap_b: LtcArc,
    sb_plus: vec3f,
    sa_plus: vec3f,
    cap_a: LtcArc,
    sign: f32,
}

// Twin: ltc_core::shapes::capsule_outline (the capsule's silhouette facing the origin): the
// vertices sa − w, sb − w, the cap arc at b, sb + w, sa + w, the cap arc at a.
fn ltc_capsule_outline(a: vec3f, b: vec3f, r: f32) -> LtcCapsuleOutline {
    let t = normalize(b - a);
    let foot = a - dot(a, t) * t;
    let d2 = dot(foot, foot);
    let w_dir = normalize(cross(t, foot));
    let shift = -(r * r / d2) * foot;
    let half = r * sqrt(max(d2 - r * r, 0.0) / d2);
    let w = half * w_dir;
    let sa = a + shift;
    let sb = b + shift;
    let cb = ltc_cap_arc(b, r, t, w_dir, half, sb + w, -1.0);
    let ca = ltc_cap_arc(a, r, -t, w_dir, half, sa + w, 1.0);
    return LtcCapsuleOutline(sa - w, sb - w, cb, sb + w, sa + w, ca, select(1.0, -1.0, dot(cross(t, w), a + b) > 0.0));
}

// A line's outline and its orientation (as LtcCapsuleOutline).
struct LtcLineOutline {
    quad: LtcQuad,
    sign: f32,
}

// Twin: ltc_core::shapes::line_outline (the quad between the silhouette generators).
fn ltc_line_outline(a_in: vec3f, b_in: vec3f, r: f32) -> LtcLineOutline {
    let t = normalize(b_in - a_in);
    let foot = a_in - dot(a_in, t) * t;
    let d2 = dot(foot, foot);
    let cw = cross(t, foot);
    let cl = length(cw);
    if (!(cl > 0.0 && cl < 3.4028235e38)) {
        return LtcLineOutline(LtcQuad(array<vec3f, 4>(a_in, a_in, a_in, a_in)), 1.0);
    }
    let shift = -(r * r / d2) * foot;
    let half = r * sqrt(max(d2 - r * r, 0.0) / d2);
    let a = a_in + shift;
    let b = b_in + shift;
    let w = half * (cw / cl);
    let q = LtcQuad(array<vec3f, 4>(a - w, b - w, b + w, a + w));
    return LtcLineOutline(q, select(1.0, -1.0, dot(cross(t, w), a + b) > 0.0));
}

// Twin: ltc_core::shapes::sphere_circle — the tangent circle of the sphere (c, r) seen from the
// origin: centre, half-axes, and the sphere's own vector form factor.
struct LtcCircle {
    c: vec3f,
    u: vec3f,
    v: vec3f,
    exact: vec3f,
}

fn ltc_sphere_circle(c: vec3f, r: f32) -> LtcCircle {
    let d2 = dot(c, c);
    let d = sqrt(d2);
    let cos2 = max((d - r) * (d + r) / d2, 0.0);
    let e = ltc_orthonormal_basis(c / d);
    let rd = r * sqrt(cos2);
    return LtcCircle(c * cos2, rd * e[0], rd * e[1], c * (r * r / (d2 * d)));
}

// ---- Integrals (twin: ltc_core::shapes::integrate_prepared) -----------------------------------

// Both lobes' integrals (x: specular, y: diffuse), each clamped to [0, 1].
fn ltc_clamp_lobes(i: vec2f) -> vec2f {
    return clamp(i, vec2f(0.0), vec2f(1.0));
}

// The point inside the emitter: the whole hemisphere (Prepared::Hemisphere).
fn ltc_hemisphere_lobe(inv_m: mat3x3f, identity: bool, horizon: u32) -> f32 {
    if (identity) {
        return 1.0;
    }
    let n = ltc_normalize_or_zero(cross(inv_m * vec3f(1.0, 0.0, 0.0), inv_m * vec3f(0.0, 1.0, 0.0)));
    return ltc_sphere_integral(n, horizon);
}

// Both lobes (x: specular, y: diffuse, each clamped to [0, 1]) of an ellipse (a disk, a sphere's
// or a tube cap's tangent circle); `exact`: a sphere's own vector form factor (`has_exact`),
// exact for the Lambert lobe. Clip: each lobe's cone where the ellipse is above both horizons
// (exact); where it straddles a horizon, its visible part built in the lobe's own cosine space
// about the straddled horizon (the surface's mapped by M⁻¹, else the cosine's) — one loop
// serves the specular lobe and, where the surface's horizon is straddled, the diffuse one (the
// Disney lobe's own cosine-straddling case takes a second loop).
fn ltc_ellipse_lobes(p: LtcPrepared, c: vec3f, u: vec3f, v: vec3f, exact: vec3f, has_exact: bool, horizon: u32, edge: u32, disney: bool, ellipses: bool) -> vec2f {
    var i = vec2f(0.0);
    let exact_diffuse = has_exact && !disney;
    let sc = p.spec_inv_m * c;
    let su = p.spec_inv_m * u;
    let sv = p.spec_inv_m * v;
    let dc = p.diff_inv_m * c;
    let du = p.diff_inv_m * u;
    let dv = p.diff_inv_m * v;
    if (horizon != LTC_HORIZON_CLIP) {
        // The equivalent sphere.
        i.x = ltc_sphere_integral(ltc_ellipse_form_factor(sc, su, sv), horizon);
        if (!exact_diffuse) {
            i.y = ltc_sphere_integral(ltc_ellipse_form_factor(dc, du, dv), horizon);
        }
    } else {
        let above = ltc_ellipse_above(c, u, v);
        let spec_above = ltc_ellipse_above(sc, su, sv);
        // The specular lobe's cone: its exact z, or its section where it straddles a horizon.
        let spec_cone = ltc_cone(sc, su, sv);
        i.x = ltc_cone_form_factor_z(spec_cone);
        if (!disney) {
            // Lambert: the identity keeps an ellipse above the surface above the cosine (a
            // sphere's is its exact formula, below: not computed at all where `has_exact` is a
            // constant, see ltc_shade_shape).
            if (!has_exact) {
                i.y = ltc_lambert_ellipse(c, u, v, ellipses);
            }
        } else {
            i.y = ltc_ellipse_form_factor_z(dc, du, dv);
        }
        if (!above || !spec_above) {
            // The specular lobe's visible part about the straddled horizon (the surface's
            // mapped by its M⁻¹, else its own cosine's) and, where the surface's is straddled,
            // the diffuse lobe's unless exact (Lambert: in the surface's space; Disney: about
            // the surface's horizon mapped by the Disney lobe's M⁻¹).
            let z = vec3f(0.0, 0.0, 1.0);
            let e = ltc_section_visible_polygon(ltc_section_of_cone(spec_cone, sc, su, sv),
                select(z, ltc_horizon_normal(p.spec_inv_m), !above));
            // Lambert's part of a straddling circle in closed form (exact; without ellipses
            // compiled in, a constant: no second polygon at all), an ellipse's as its polygon.
            let straddled = !above && !has_exact && !disney;
            let lambert_circle = straddled && (!ellipses || ltc_is_circle(u, v));
            let sum_lambert = straddled && !lambert_circle;
            let disney_here = !above && disney;
            let has_second = sum_lambert || disney_here;
            var e2 = e;
            if (disney_here) {
                e2 = ltc_ellipse_visible_polygon(dc, du, dv, ltc_horizon_normal(p.diff_inv_m));
            } else if (sum_lambert) {
                e2 = ltc_ellipse_visible_polygon(c, u, v, z);
            }
            if (lambert_circle) {
                i.y = ltc_straddling_circle_lambert(c, u, v);
            }
            var r = vec2f(0.0);
            if (e.valid || (has_second && e2.valid)) {
                r = ltc_visible_ellipse_lobes(e, e2, has_second, disney_here, edge);
            }
            i.x = select(0.0, r.x, e.valid);
            if (has_second) {
                i.y = select(0.0, r.y, e2.valid);
            }
        }
        if (disney && above && !ltc_ellipse_above(dc, du, dv)) {
            let e = ltc_ellipse_visible_polygon(dc, du, dv, vec3f(0.0, 0.0, 1.0));
            i.y = 0.0;
            if (e.valid) {
                i.y = ltc_visible_ellipse_lobes(e, e, false, false, edge).x;
            }
        }
    }
    if (exact_diffuse) {
        i.y = ltc_sphere_integral(exact, horizon);
    }
    return ltc_clamp_lobes(i);
}

// Both lobes of a line's quad (orientation `sign`): clipped at the surface once, then as
// ltc_shade_convex_quad.
fn ltc_line_lobes(p: LtcPrepared, o: LtcLineOutline, horizon: u32, edge: u32, disney: bool) -> vec2f {
    var i: vec2f;
    if (horizon == LTC_HORIZON_CLIP) {
        let above = ltc_quad_clip(o.quad);
        i.x = ltc_segs5_integrate(p.spec_inv_m, above, edge);
        if (disney) {
            i.y = ltc_segs5_integrate(p.diff_inv_m, above, edge);
        } else {
            i.y = ltc_segs5_form_factor_z(above, edge);
        }
        i = max(o.sign * i, vec2f(0.0));
    } else {
        i.x = ltc_sphere_integral(o.sign * ltc_quad_form_factor(ltc_quad_transform(p.spec_inv_m, o.quad), edge), horizon);
        i.y = ltc_sphere_integral(o.sign * ltc_quad_form_factor(ltc_quad_transform(p.diff_inv_m, o.quad), edge), horizon);
    }
    return ltc_clamp_lobes(i);
}

// Vertex k (0..9) of a tube's outline: sa − w, sb − w, the cap arc at b, sb + w, sa + w, the
// cap arc at a (selects, not an array: it stays in registers).
fn ltc_capsule_vertex(o: LtcCapsuleOutline, k: u32) -> vec3f {
    var v = o.sa_minus;
    v = select(v, o.sb_minus, k == 1u);
    v = select(v, o.cap_b.a, k == 2u);
    v = select(v, o.cap_b.b, k == 3u);
    v = select(v, o.cap_b.c, k == 4u);
    v = select(v, o.sb_plus, k == 5u);
    v = select(v, o.sa_plus, k == 6u);
    v = select(v, o.cap_a.a, k == 7u);
    v = select(v, o.cap_a.b, k == 8u);
    v = select(v, o.cap_a.c, k == 9u);
    return v;
}

// Both lobes of a tube's outline, streamed vertex by vertex (Clip: the surface's clip, then
// M⁻¹ and the cosine's; the sphere modes: the vector form factors). One loop (constant trip
// count), so that the driver compiles one copy of the edge code, not ten.
fn ltc_tube_lobes(p: LtcPrepared, o: LtcCapsuleOutline, horizon: u32, edge: u32, disney: bool) -> vec2f {
    var i: vec2f;
    let n = 4u + 2u * LTC_TUBE_ARC_POINTS;
    if (horizon == LTC_HORIZON_CLIP) {
        var s = ltc_stream_begin(p, o.sa_minus, o.sb_minus, edge, disney);
        var a = o.sb_minus;
        for (var k = 2u; k <= n; k++) {
            let b = ltc_capsule_vertex(o, k % n);
            s = ltc_stream_edge(s, p, a, b, edge, disney);
            a = b;
        }
        i = ltc_stream_close(s, p, o.sign, edge, disney);
    } else {
        var f = ltc_vector_begin(p, o.sa_minus);
        for (var k = 1u; k < n; k++) {
            f = ltc_vector_edge(f, p, ltc_capsule_vertex(o, k), edge);
        }
        i = ltc_vector_close(f, o.sign, horizon, edge);
    }
    return ltc_clamp_lobes(i);
}

// Twin: ltc_core::shapes::shade_shape (after ltc_prepare): both lobes of a shape light, combined
// as ltc_shade_light combines a polygon's. `paths` (lighting.wgsl's LTC_PATH_DISKS, _SPHERES,
// _LINES, _TUBES bits; a constant in a specialized pipeline) compiles in only the kinds a scene
// has: on a driver that runs every branch under a mask (lavapipe) a kind costs its code whether
// a light takes it or not. Within a kind, the cases of the Rust twin's `prepare` (the point
// inside the emitter, an ellipse above or straddling the horizons, an outline).
fn ltc_shade_shape(p: LtcPrepared, s: LtcShapeParams, radiance: vec3f, two_sided: bool, m: LtcMaterial, horizon: u32, edge: u32, disney: bool, paths: u32) -> LtcShaded {
    let a = p.to_local * (s.pa - p.position);
    var i = vec2f(0.0);
    var inside = false;
    // The ellipse a disk, a sphere or a tube's near cap integrates (one call below for all three,
    // so that the driver compiles one copy of it).
    var ellipse = false;
    var k = LtcCircle(a, p.to_local * s.pb, p.to_local * s.pc, vec3f(0.0));
    var has_exact = false;
    if (s.kind == LTC_SHAPE_DISK && (paths & LTC_PATH_DISKS) != 0u) {
        let facing = ltc_facing(s.normal, s.pa - p.position);
        if (facing == 0.0 || (!two_sided && facing < 0.0)) {
            return LtcShaded(vec3f(0.0), vec3f(0.0));
        }
        ellipse = true;
    } else if (s.kind == LTC_SHAPE_SPHERE && (paths & LTC_PATH_SPHERES) != 0u) {
        inside = length(a) <= s.radius;
        k = ltc_sphere_circle(a, s.radius);
        has_exact = true;
        ellipse = true;
    } else if (s.kind == LTC_SHAPE_LINE && (paths & LTC_PATH_LINES) != 0u) {
        let b = p.to_local * (s.pb - p.position);
        inside = ltc_segment_distance(a, b) <= s.radius;
        i = ltc_line_lobes(p, ltc_line_outline(a, b, s.radius), horizon, edge, disney);
    } else if (s.kind == LTC_SHAPE_TUBE && (paths & LTC_PATH_TUBES) != 0u) {
        let b = p.to_local * (s.pb - p.position);
        inside = ltc_segment_distance(a, b) <= s.radius;
        let t = normalize(b - a);
        let at = cross(a, t);
        if (dot(at, at) <= s.radius * s.radius) {
            // Within the axis's extension, beyond an end: the near cap hides the rest.
            var near = b;
            if (dot(a, a) <= dot(b, b)) {
                near = a;
            }
            k = ltc_sphere_circle(near, s.radius);
            has_exact = true;
            ellipse = true;
        } else {
            i = ltc_tube_lobes(p, ltc_capsule_outline(a, b, s.radius), horizon, edge, disney);
        }
    }
    if (ellipse) {
        // Without disks compiled in, every ellipse is a sphere's or a tube cap's: `has_exact` is
        // then a constant, and the driver drops the Lambert cone those never use (on a driver
        // that runs every branch under a mask, a run-time `has_exact` would not).
        let exact = has_exact || (paths & LTC_PATH_DISKS) == 0u;
        i = ltc_ellipse_lobes(p, k.c, k.u, k.v, k.exact, exact, horizon, edge, disney, (paths & LTC_PATH_ELLIPSES) != 0u);
    }
    if (inside) {
        // The point inside the emitter (whatever the lines above computed for it).
        i = ltc_clamp_lobes(vec2f(ltc_hemisphere_lobe(p.spec_inv_m, false, horizon), ltc_hemisphere_lobe(p.diff_inv_m, !disney, horizon)));
    }
    return ltc_combine_lobes(p, m, radiance, i.x, i.y, disney);
}
