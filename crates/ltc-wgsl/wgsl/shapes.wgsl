// shapes.wgsl — disk (ellipse), sphere, line and tube lights with LTCs (Heitz & Hill 2017).
// Twin of ltc_core::shapes: the same steps in the same order (see its module docs for the
// method and where it approximates). Composed after ltc.wgsl (LtcPolygon, the clip, the form
// factors, the sphere formulas); needs polygon buffers of the 16-vertex class (outlines of 16
// vertices, clipped twice: 36).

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
// root's starting point; its Newton steps polish it).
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
    for (var i = 0u; i < 2u; i++) {
        let kx = ((x + t) * x + m) * x - e;
        let dk = (3.0 * x + 2.0 * t) * x + m;
        if (kx > 0.0) {
            hi = x;
        } else {
            lo = x;
        }
        let next = x - kx / dk;
        x = select(0.5 * (lo + hi), next, next >= lo && next <= hi);
    }
    return x;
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

// Twin: ltc_core::shapes::cone.
fn ltc_cone(c_in: vec3f, u_in: vec3f, v_in: vec3f) -> LtcCone {
    var r: LtcCone;
    r.ok = false;
    let lc = length(c_in);
    if (!(lc > 0.0)) {
        return r;
    }
    let k = 1.0 / lc;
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

// Twin: ltc_core::shapes::ellipse_form_factor (the equivalent-sphere vector form factor).
fn ltc_ellipse_form_factor(c_in: vec3f, u_in: vec3f, v_in: vec3f) -> vec3f {
    let k = ltc_cone(c_in, u_in, v_in);
    if (!k.ok) {
        return vec3f(0.0);
    }
    let c = k.c;
    let u = k.u;
    let v = k.v;
    let x = k.x;
    let ff = min(sqrt(k.e / (x * k.dk)), 1.0);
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
    let len = length(axis);
    if (len > 0.0 && len < 3.4028235e38) {
        return ff * (axis / len);
    }
    return ff * c;
}

// Twin: ltc_core::shapes::ellipse_form_factor_z — the z of ltc_ellipse_form_factor for an
// ellipse wholly above z = 0, from the adjugate of S + xI (no eigenvector).
fn ltc_ellipse_form_factor_z(c_in: vec3f, u_in: vec3f, v_in: vec3f) -> f32 {
    let k = ltc_cone(c_in, u_in, v_in);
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

// Twin: ltc_core::shapes::ellipse_above.
fn ltc_ellipse_above(c: vec3f, u: vec3f, v: vec3f) -> bool {
    return c.z > 0.0 && c.z * c.z > u.z * u.z + v.z * v.z;
}

// Twin: ltc_core::shapes::ellipse_visible_polygon — the part above z = 0 of the ellipse (which
// straddles it) as LTC_ELLIPSE_POLYGON_VERTICES vertices facing the origin: the visible arc, its
// ends exactly on the horizon, area-keeping vertices between (0 vertices when wholly below).
fn ltc_ellipse_visible_polygon(c: vec3f, u: vec3f, v_in: vec3f, out: ptr<function, LtcPolygon>) {
    var v = v_in;
    if (dot(cross(u, v_in), c) > 0.0) {
        v = -v_in;
    }
    let a = length(vec2f(u.z, v.z));
    (*out).len = 0u;
    if (!(c.z > -a)) {
        return;
    }
    let cos_a = clamp(-c.z / a, -1.0, 1.0);
    let sin_a = sqrt(max(1.0 - cos_a * cos_a, 0.0));
    let cos_p = u.z / a;
    let sin_p = v.z / a;
    var ct = cos_p * cos_a + sin_p * sin_a;
    var st = sin_p * cos_a - cos_p * sin_a;
    let m = f32(LTC_ELLIPSE_POLYGON_VERTICES - 2u);
    let step = 2.0 * acos(cos_a) / (m + 1.0);
    let sin_d = sin(step);
    let cos_d = cos(step);
    var ratio = 1.0;
    if (sin_d > 1e-4) {
        ratio = step / sin_d;
    }
    let s = (sqrt(1.0 + (m - 1.0) * (m + 1.0) * ratio) - 1.0) / (m - 1.0);
    var first = c + ct * u + st * v;
    first.z = 0.0;
    (*out).v[0] = first;
    for (var k = 1u; k < LTC_ELLIPSE_POLYGON_VERTICES - 1u; k++) {
        let ct2 = ct * cos_d - st * sin_d;
        let st2 = st * cos_d + ct * sin_d;
        ct = ct2;
        st = st2;
        (*out).v[k] = c + s * (ct * u + st * v);
    }
    var last = c + (cos_p * cos_a - sin_p * sin_a) * u + (sin_p * cos_a + cos_p * sin_a) * v;
    last.z = 0.0;
    // A run-time index: the 4- and 8-vertex classes' buffers are smaller (the path is compiled
    // out there, but a constant index past their end would not compile).
    var k_last = LTC_ELLIPSE_POLYGON_VERTICES - 1u;
    (*out).v[k_last] = last;
    (*out).len = LTC_ELLIPSE_POLYGON_VERTICES;
}

// Twin: ltc_core::shapes::cap_arc — appends the three arc vertices of the cap centred at `e` at
// `n` (half-angle formulas, area-keeping radius).
fn ltc_cap_arc(e: vec3f, r: f32, away: vec3f, w_dir: vec3f, half: f32, plus: vec3f, dir: f32, out: ptr<function, LtcPolygon>, n: u32) -> u32 {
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
    let delta = atan2(sh, ch);
    var ratio = 1.0;
    if (sh > 1e-4) {
        ratio = delta / sh;
    }
    let s = rho * 0.5 * (sqrt(1.0 + 8.0 * ratio) - 1.0);
    let side = (s * sh * dir) * w_dir;
    let mid = centre + (s * ch) * out_dir;
    (*out).v[n] = mid + side;
    (*out).v[n + 1u] = centre + s * out_dir;
    (*out).v[n + 2u] = mid - side;
    return n + 3u;
}

// Reverses the first `n` vertices of `p`.
fn ltc_reverse(p: ptr<function, LtcPolygon>, n: u32) {
    for (var i = 0u; i < n / 2u; i++) {
        let t = (*p).v[i];
        (*p).v[i] = (*p).v[n - 1u - i];
        (*p).v[n - 1u - i] = t;
    }
}

// Twin: ltc_core::shapes::capsule_outline (the capsule's silhouette facing the origin).
fn ltc_capsule_outline(a: vec3f, b: vec3f, r: f32, out: ptr<function, LtcPolygon>) {
    let t = normalize(b - a);
    let foot = a - dot(a, t) * t;
    let d2 = dot(foot, foot);
    let w_dir = normalize(cross(t, foot));
    let shift = -(r * r / d2) * foot;
    let half = r * sqrt(max(d2 - r * r, 0.0) / d2);
    let w = half * w_dir;
    let sa = a + shift;
    let sb = b + shift;
    (*out).v[0] = sa - w;
    (*out).v[1] = sb - w;
    var n = ltc_cap_arc(b, r, t, w_dir, half, sb + w, -1.0, out, 2u);
    (*out).v[n] = sb + w;
    (*out).v[n + 1u] = sa + w;
    n = ltc_cap_arc(a, r, -t, w_dir, half, sa + w, 1.0, out, n + 2u);
    (*out).len = n;
    if (dot(cross(t, w), a + b) > 0.0) {
        ltc_reverse(out, n);
    }
}

// Twin: ltc_core::shapes::line_outline (the quad between the silhouette generators).
fn ltc_line_outline(a_in: vec3f, b_in: vec3f, r: f32, out: ptr<function, LtcPolygon>) {
    let t = normalize(b_in - a_in);
    let foot = a_in - dot(a_in, t) * t;
    let d2 = dot(foot, foot);
    let cw = cross(t, foot);
    let cl = length(cw);
    (*out).len = 4u;
    if (!(cl > 0.0 && cl < 3.4028235e38)) {
        for (var i = 0u; i < 4u; i++) {
            (*out).v[i] = a_in;
        }
        return;
    }
    let shift = -(r * r / d2) * foot;
    let half = r * sqrt(max(d2 - r * r, 0.0) / d2);
    let a = a_in + shift;
    let b = b_in + shift;
    let w = half * (cw / cl);
    (*out).v[0] = a - w;
    (*out).v[1] = b - w;
    (*out).v[2] = b + w;
    (*out).v[3] = a + w;
    if (dot(cross(t, w), a + b) > 0.0) {
        ltc_reverse(out, 4u);
    }
}

// What both lobes of a point integrate. Twin: ltc_core::shapes::Prepared.
const LTC_PREPARED_ZERO: u32 = 0u;
const LTC_PREPARED_HEMISPHERE: u32 = 1u;
const LTC_PREPARED_ELLIPSE: u32 = 2u;
const LTC_PREPARED_OUTLINE: u32 = 3u;

struct LtcShapePrepared {
    kind: u32,
    // Ellipse: centre, half-axes.
    c: vec3f,
    u: vec3f,
    v: vec3f,
    // A sphere's own vector form factor (exact for the identity lobe), if `has_exact`.
    exact: vec3f,
    has_exact: bool,
}
// (The outline, surface-clipped with LTC_HORIZON_CLIP, is a separate LtcPolygon the caller
// owns: naga's SPIR-V writer cannot pass a pointer to a struct member to a function.)

// Twin: ltc_core::shapes::sphere_circle — the tangent circle of the sphere (c, r) seen from the
// origin: centre, half-axes, and the sphere's own vector form factor.
fn ltc_sphere_circle(c: vec3f, r: f32, sp: ptr<function, LtcShapePrepared>) {
    let d2 = dot(c, c);
    let d = sqrt(d2);
    let cos2 = max((d - r) * (d + r) / d2, 0.0);
    let e = ltc_orthonormal_basis(c / d);
    let rd = r * sqrt(cos2);
    (*sp).c = c * cos2;
    (*sp).u = rd * e[0];
    (*sp).v = rd * e[1];
    (*sp).exact = c * (r * r / (d2 * d));
    (*sp).has_exact = true;
}

// Twin: ltc_core::shapes::prepared_outline — the outline `poly` clipped at the surface (Clip).
fn ltc_prepared_outline(sp: ptr<function, LtcShapePrepared>, poly: ptr<function, LtcPolygon>, horizon: u32) {
    (*sp).kind = LTC_PREPARED_OUTLINE;
    if (horizon == LTC_HORIZON_CLIP) {
        var raw = *poly;
        ltc_clip_to_horizon(&raw, poly);
    }
}

// Twin: ltc_core::shapes::prepared_ellipse — the ellipse (*sp).c/u/v kept where exact (or in the
// sphere modes), else its visible part as a polygon.
fn ltc_prepared_ellipse(sp: ptr<function, LtcShapePrepared>, poly: ptr<function, LtcPolygon>, horizon: u32) {
    if (horizon != LTC_HORIZON_CLIP || ltc_ellipse_above((*sp).c, (*sp).u, (*sp).v)) {
        (*sp).kind = LTC_PREPARED_ELLIPSE;
        return;
    }
    // It straddles the surface's horizon: its visible part, already above it.
    ltc_ellipse_visible_polygon((*sp).c, (*sp).u, (*sp).v, poly);
    (*sp).kind = LTC_PREPARED_OUTLINE;
}

// Twin: ltc_core::shapes::LocalShape::new + prepare: the shape relative to the point `position`
// in the frame `to_local`, prepared for both lobes (an outline in `poly`).
fn ltc_prepare_shape(s: LtcShapeParams, position: vec3f, to_local: mat3x3f, two_sided: bool, horizon: u32, poly: ptr<function, LtcPolygon>) -> LtcShapePrepared {
    var sp: LtcShapePrepared;
    sp.kind = LTC_PREPARED_ZERO;
    sp.has_exact = false;
    (*poly).len = 0u;
    let a = to_local * (s.pa - position);
    if (s.kind == LTC_SHAPE_DISK) {
        let facing = ltc_facing(s.normal, s.pa - position);
        if (facing == 0.0 || (!two_sided && facing < 0.0)) {
            return sp;
        }
        sp.c = a;
        sp.u = to_local * s.pb;
        sp.v = to_local * s.pc;
        ltc_prepared_ellipse(&sp, poly, horizon);
        return sp;
    }
    if (s.kind == LTC_SHAPE_SPHERE) {
        if (length(a) <= s.radius) {
            sp.kind = LTC_PREPARED_HEMISPHERE;
            return sp;
        }
        ltc_sphere_circle(a, s.radius, &sp);
        ltc_prepared_ellipse(&sp, poly, horizon);
        return sp;
    }
    let b = to_local * (s.pb - position);
    if (ltc_segment_distance(a, b) <= s.radius) {
        sp.kind = LTC_PREPARED_HEMISPHERE;
        return sp;
    }
    if (s.kind == LTC_SHAPE_LINE) {
        ltc_line_outline(a, b, s.radius, poly);
        ltc_prepared_outline(&sp, poly, horizon);
        return sp;
    }
    let t = normalize(b - a);
    let at = cross(a, t);
    if (dot(at, at) <= s.radius * s.radius) {
        // Within the axis's extension, beyond an end: the near cap hides the rest.
        var near = b;
        if (dot(a, a) <= dot(b, b)) {
            near = a;
        }
        ltc_sphere_circle(near, s.radius, &sp);
        ltc_prepared_ellipse(&sp, poly, horizon);
        return sp;
    }
    ltc_capsule_outline(a, b, s.radius, poly);
    ltc_prepared_outline(&sp, poly, horizon);
    return sp;
}

// Twin: ltc_core::shade::sphere_integral.
fn ltc_sphere_integral(f: vec3f, horizon: u32) -> f32 {
    if (horizon == LTC_HORIZON_SPHERE_TABLE) {
        return ltc_sphere_form_factor_table(f);
    }
    return ltc_sphere_form_factor(f);
}

// Twin: ltc_core::shade::outline_integral — one lobe of a polygon facing the origin, `above`
// already clipped at the surface (Clip).
fn ltc_outline_integral(inv_m: mat3x3f, identity: bool, above: ptr<function, LtcPolygon>, horizon: u32, edge: u32) -> f32 {
    if (horizon == LTC_HORIZON_CLIP) {
        return ltc_integrate_above(inv_m, above, 1.0, identity, edge);
    }
    return ltc_sphere_integral(ltc_transformed_form_factor_vector(inv_m, above, edge), horizon);
}

// Twin: ltc_core::shapes::integrate_prepared — the LTC integral of a prepared shape for one lobe
// (`identity`: the lobe is the cosine, Lambert).
fn ltc_integrate_shape(inv_m: mat3x3f, identity: bool, sp: LtcShapePrepared, outline: ptr<function, LtcPolygon>, horizon: u32, edge: u32) -> f32 {
    let kind = sp.kind;
    var r = 0.0;
    if (kind == LTC_PREPARED_HEMISPHERE) {
        if (identity) {
            r = 1.0;
        } else {
            let n = ltc_normalize_or_zero(cross(inv_m * vec3f(1.0, 0.0, 0.0), inv_m * vec3f(0.0, 1.0, 0.0)));
            r = ltc_sphere_integral(n, horizon);
        }
    } else if ((kind == LTC_PREPARED_ELLIPSE || kind == LTC_PREPARED_OUTLINE) && sp.has_exact && identity) {
        r = ltc_sphere_integral(sp.exact, horizon);
    } else if (kind == LTC_PREPARED_ELLIPSE) {
        let tc = inv_m * sp.c;
        let tu = inv_m * sp.u;
        let tv = inv_m * sp.v;
        if (horizon != LTC_HORIZON_CLIP) {
            r = ltc_sphere_integral(ltc_ellipse_form_factor(tc, tu, tv), horizon);
        } else if (ltc_ellipse_above(tc, tu, tv)) {
            // The cone above the cosine's horizon: its form factor's z, exact.
            r = ltc_ellipse_form_factor_z(tc, tu, tv);
        } else {
            // It straddles the cosine's horizon: its visible part, built in the cosine's space.
            var poly: LtcPolygon;
            ltc_ellipse_visible_polygon(tc, tu, tv, &poly);
            r = max(ltc_form_factor_vector(&poly, edge).z, 0.0);
        }
    } else if (kind == LTC_PREPARED_OUTLINE) {
        r = ltc_outline_integral(inv_m, identity, outline, horizon, edge);
    }
    return clamp(r, 0.0, 1.0);
}

// Twin: ltc_core::shapes::shade_shape (after ltc_prepare): both lobes of a shape light, combined
// as ltc_shade_light combines a polygon's.
fn ltc_shade_shape(p: LtcPrepared, s: LtcShapeParams, radiance: vec3f, two_sided: bool, m: LtcMaterial, horizon: u32, edge: u32, disney: bool) -> LtcShaded {
    var outline: LtcPolygon;
    let sp = ltc_prepare_shape(s, p.position, p.to_local, two_sided, horizon, &outline);
    if (sp.kind == LTC_PREPARED_ZERO) {
        return LtcShaded(vec3f(0.0), vec3f(0.0));
    }
    let i_spec = ltc_integrate_shape(p.spec_inv_m, false, sp, &outline, horizon, edge);
    let i_diff = ltc_integrate_shape(p.diff_inv_m, !disney, sp, &outline, horizon, edge);
    return ltc_combine_lobes(p, m, radiance, i_spec, i_diff, disney);
}
