// paper.wgsl — the paper's quad shader as a benchmark baseline (not used for rendering): the WGSL
// twin of ltc_core::testing::paper, written from Heitz, Dupuy, Hill & Neubelt 2016 (§5) and its
// quad shader's structure, with Heitz & Hill 2017's fitted edge integral. One table lookup,
// M⁻¹ composed with the world → local rotation, the quad transformed, one clip in the cosine's
// space by the 16-configuration case switch (at most 5 vertices, in registers), the fitted
// θ/sin θ, Schlick through norm/Fresnel; diffuse = the same with M⁻¹ = I. Composed after ltc.wgsl
// (it uses the table bindings and ltc_lut_uv / ltc_table_coords).

// Twin: paper::cross_z — the crossing of a — b with z = 0, unnormalized, positive scale.
fn paper_cross_z(a: vec3f, b: vec3f) -> vec3f {
    let p = a.z * b - b.z * a;
    return select(-p, p, a.z > b.z);
}

// Twin: paper::integrate_edge.
fn paper_integrate_edge(v1: vec3f, v2: vec3f) -> f32 {
    let x = dot(v1, v2);
    let y = abs(x);
    let a = 0.8543985 + (0.4965155 + 0.0145206 * y) * y;
    let b = 3.417594 + (4.1616724 + y) * y;
    let v = LTC_TAU * a / b;
    var k = v;
    if (!(x > 0.0)) {
        k = LTC_PI / sqrt(max(1.0 - x * x, 1e-7)) - v;
    }
    return cross(v1, v2).z * k;
}

// Twin: paper::evaluate (clip_quad_to_horizon inlined as its case switch).
fn paper_evaluate(n: vec3f, v: vec3f, p: vec3f, minv: mat3x3f, q0: vec3f, q1: vec3f, q2: vec3f, q3: vec3f, two_sided: bool) -> f32 {
    let t1 = normalize(v - n * dot(v, n));
    let t2 = cross(n, t1);
    let m = minv * transpose(mat3x3f(t1, t2, n));
    let v0 = m * (q0 - p);
    let v1 = m * (q1 - p);
    let v2 = m * (q2 - p);
    let v3 = m * (q3 - p);
    let config = u32(v0.z > 0.0) | (u32(v1.z > 0.0) << 1u) | (u32(v2.z > 0.0) << 2u) | (u32(v3.z > 0.0) << 3u);
    var l0 = v0;
    var l1 = v1;
    var l2 = v2;
    var l3 = v3;
    var l4 = v3;
    var count = 0u;
    switch config {
        case 1u: { count = 3u; l1 = paper_cross_z(v0, v1); l2 = paper_cross_z(v3, v0); }
        case 2u: { count = 3u; l0 = paper_cross_z(v0, v1); l2 = paper_cross_z(v1, v2); }
        case 3u: { count = 4u; l2 = paper_cross_z(v1, v2); l3 = paper_cross_z(v3, v0); }
        case 4u: { count = 3u; l0 = paper_cross_z(v1, v2); l1 = v2; l2 = paper_cross_z(v2, v3); }
        case 6u: { count = 4u; l0 = paper_cross_z(v0, v1); l3 = paper_cross_z(v2, v3); }
        case 7u: { count = 5u; l3 = paper_cross_z(v2, v3); l4 = paper_cross_z(v3, v0); }
        case 8u: { count = 3u; l0 = paper_cross_z(v2, v3); l1 = v3; l2 = paper_cross_z(v3, v0); }
        case 9u: { count = 4u; l1 = paper_cross_z(v0, v1); l2 = paper_cross_z(v2, v3); }
        case 11u: { count = 5u; l2 = paper_cross_z(v1, v2); l3 = paper_cross_z(v2, v3); l4 = v3; }
        case 12u: { count = 4u; l0 = paper_cross_z(v1, v2); l1 = v2; l2 = v3; l3 = paper_cross_z(v3, v0); }
        case 13u: { count = 5u; l1 = paper_cross_z(v0, v1); l2 = paper_cross_z(v1, v2); l3 = v2; l4 = v3; }
        case 14u: { count = 5u; l0 = paper_cross_z(v0, v1); l4 = paper_cross_z(v3, v0); }
        case 15u: { count = 4u; }
        default: { count = 0u; }
    }
    if (count == 0u) {
        return 0.0;
    }
    l0 = normalize(l0);
    l1 = normalize(l1);
    l2 = normalize(l2);
    l3 = normalize(l3);
    l4 = normalize(l4);
    var sum = paper_integrate_edge(l0, l1) + paper_integrate_edge(l1, l2);
    if (count == 3u) {
        sum += paper_integrate_edge(l2, l0);
    } else if (count == 4u) {
        sum += paper_integrate_edge(l2, l3) + paper_integrate_edge(l3, l0);
    } else {
        sum += paper_integrate_edge(l2, l3) + paper_integrate_edge(l3, l4) + paper_integrate_edge(l4, l0);
    }
    // ltc's winding (CCW seen from the front) makes a lit quad's sum negative.
    let s = -LTC_INV_TWO_PI * sum;
    return select(max(s, 0.0), abs(s), two_sided);
}

// Twin: paper::shade_quad.
fn paper_shade_quad(p: vec3f, n: vec3f, v: vec3f, m: LtcMaterial, q0: vec3f, q1: vec3f, q2: vec3f, q3: vec3f, radiance: vec3f, two_sided: bool) -> LtcShaded {
    let uv = ltc_table_coords(m.roughness, dot(n, v));
    let st = ltc_lut_uv(uv, textureDimensions(ltc_ggx_inv));
    let t1 = textureSampleLevel(ltc_ggx_inv, ltc_lut_sampler, st, 0.0);
    let t2 = textureSampleLevel(ltc_ggx_mag, ltc_lut_sampler, st, 0.0);
    let minv = ltc_inverse_from_packed(t1);
    let spec = paper_evaluate(n, v, p, minv, q0, q1, q2, q3, two_sided);
    let identity = mat3x3f(vec3f(1.0, 0.0, 0.0), vec3f(0.0, 1.0, 0.0), vec3f(0.0, 0.0, 1.0));
    let diff = paper_evaluate(n, v, p, identity, q0, q1, q2, q3, two_sided);
    let f0 = ltc_material_f0(m);
    return LtcShaded(radiance * (f0 * t2.x + (vec3f(1.0) - f0) * t2.y) * spec, radiance * (m.base_color * (1.0 - m.metallic)) * diff);
}
