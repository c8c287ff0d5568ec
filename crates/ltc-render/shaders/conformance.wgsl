// conformance.wgsl — composed after ltc.wgsl. Runs the WGSL twins on a battery of cases so that a
// test can compare them stage by stage with ltc-core. Each stage gets the *CPU's* input for that
// stage (so a mismatch is pinned to one function), and the last stage runs end to end from the
// world-space inputs. Twin of the Rust structs ltc_render::conformance::{ConfCase, ConfResult}.

struct ConfCase {
    light: LtcLight,
    // Stage `clip`: ltc_core::Ltc::inv_m × the CPU's local polygon (xyz).
    transformed: array<vec4f, LTC_MAX_VERTICES>,
    // Stage `form factor`: the CPU's clipped polygon (xyz).
    clipped: array<vec4f, LTC_MAX_CLIPPED_VERTICES>,
    // Stage `integrate`: the CPU's LocalPolygon vertices (xyz).
    local: array<vec4f, LTC_MAX_VERTICES>,
    // The CPU's specular M⁻¹ (columns, xyz).
    inv_m: array<vec4f, 3>,
    // The CPU's shading frame: rows (T1, T2, N) of to_local (xyz).
    frame: array<vec4f, 3>,
    // The shading point: position, normal, view (xyz).
    position: vec4f,
    normal: vec4f,
    view: vec4f,
    // Stage `sphere`: the CPU's (signed) unclipped vector form factor of M⁻¹P (xyz).
    f: vec4f,
    // Material: base colour (xyz), metallic (w).
    base_color: vec4f,
    // x = roughness, y = dielectric F0, z = the CPU's facing, w unused.
    params: vec4f,
    // x = light vertex count, y = CPU clipped count, z = horizon mode (LTC_HORIZON_*), w = edge mode (LTC_EDGE_*).
    counts: vec4u,
    // Stage `cone` (shape lights): the CPU's ellipse in the local frame — centre, half-axes (xyz).
    ellipse: array<vec4f, 3>,
}

struct ConfResult {
    // ltc_shading_frame: rows of to_local (xyz); w of row 0 = cos θ.
    frame: array<vec4f, 3>,
    // ltc_local_polygon from the world light with the CPU's frame: facing (x).
    facing: vec4f,
    local: array<vec4f, LTC_MAX_VERTICES>,
    // ltc_clip_to_horizon of `transformed`: count (x) and vertices.
    clip_count: vec4u,
    clipped: array<vec4f, LTC_MAX_CLIPPED_VERTICES>,
    // ltc_form_factor_vector of the CPU's clipped polygon: exact (xyz), fast (xyz), polynomial (xyz).
    ff_exact: vec4f,
    ff_fast: vec4f,
    ff_poly: vec4f,
    // ltc_transformed_form_factor_vector(CPU M⁻¹, CPU local), exact edges.
    ff_unclipped: vec4f,
    // ltc_sphere_form_factor(CPU f) (x), ltc_sphere_form_factor_table(CPU f) (y).
    sphere: vec4f,
    // ltc_integrate_light(CPU M⁻¹, CPU local, two-sided flag): clip exact (x), clip fast (y),
    // sphere (z), sphere table (w).
    integrate: vec4f,
    // End to end, ltc_prepare + ltc_shade_light from the world inputs (GGX table, Lambert):
    // specular (xyz), diffuse (xyz) in the case's horizon and edge mode.
    specular: vec4f,
    diffuse: vec4f,
    // End to end with the Disney table bound at group 0 bindings 2, 3.
    specular_disney: vec4f,
    diffuse_disney: vec4f,
    // The same end to end through ltc_shade_convex_quad (lights flagged LTC_LIGHT_CONVEX_QUAD;
    // zero for the others): Lambert, then Disney.
    specular_quad: vec4f,
    diffuse_quad: vec4f,
    specular_quad_disney: vec4f,
    diffuse_quad_disney: vec4f,
    // Stage `cone`: ltc_ellipse_form_factor of the CPU's ellipse (xyz), ltc_ellipse_form_factor_z (w).
    ellipse_ff: vec4f,
    // Stage `visible part`: ltc_visible_ellipse_lobes of the CPU's ellipse straddling z = 0 —
    // built in the cosine space of the CPU's M⁻¹ about the mapped horizon, through the cosine's
    // clip (x), and built as it is (the identity lobe, y); valid (w).
    ellipse_visible: vec4f,
    // Stage `circle`: ltc_circle_form_factor_z of the CPU's ellipse (x), ltc_lambert_ellipse (y).
    circle_ff: vec4f,
    // The same end to end through ltc_shade_shape (shape lights, every kind compiled in; zero for
    // polygons): Lambert, then Disney.
    specular_shape: vec4f,
    diffuse_shape: vec4f,
    specular_shape_disney: vec4f,
    diffuse_shape_disney: vec4f,
}

@group(1) @binding(0) var<storage, read> cases: array<ConfCase>;
@group(1) @binding(1) var<storage, read_write> results: array<ConfResult>;

fn conf_load(src: array<vec4f, LTC_MAX_VERTICES>, n: u32) -> LtcPolygon {
    var p: LtcPolygon;
    for (var i = 0u; i < n; i++) {
        p.v[i] = src[i].xyz;
    }
    p.len = n;
    return p;
}

@compute @workgroup_size(64)
fn conformance(@builtin(global_invocation_id) gid: vec3u) {
    let idx = gid.x;
    if (idx >= arrayLength(&cases)) {
        return;
    }
    let c = cases[idx];
    var r: ConfResult;
    let n = c.counts.x;
    let two_sided = (c.light.flags & LTC_LIGHT_TWO_SIDED) != 0u;
    let edge = c.counts.w;

    // Stage: frame.
    let frame = ltc_shading_frame(c.normal.xyz, c.view.xyz);
    let rows = transpose(frame.to_local);
    r.frame[0] = vec4f(rows[0], frame.cos_theta);
    r.frame[1] = vec4f(rows[1], 0.0);
    r.frame[2] = vec4f(rows[2], 0.0);

    // Stage: local polygon, with the CPU's frame.
    let cpu_frame = transpose(mat3x3f(c.frame[0].xyz, c.frame[1].xyz, c.frame[2].xyz));
    var local_gpu: LtcPolygon;
    let facing_gpu = ltc_local_polygon(c.light, c.position.xyz, cpu_frame, &local_gpu);
    r.facing = vec4f(facing_gpu, 0.0, 0.0, 0.0);
    for (var i = 0u; i < n; i++) {
        r.local[i] = vec4f(local_gpu.v[i], 0.0);
    }

    // Stage: clip.
    var transformed = conf_load(c.transformed, n);
    var clipped: LtcPolygon;
    ltc_clip_to_horizon(&transformed, &clipped);
    r.clip_count = vec4u(clipped.len, 0u, 0u, 0u);
    for (var i = 0u; i < clipped.len; i++) {
        r.clipped[i] = vec4f(clipped.v[i], 0.0);
    }

    // Stage: form factor of the CPU's clipped polygon.
    var cpu_clipped: LtcPolygon;
    for (var i = 0u; i < c.counts.y; i++) {
        cpu_clipped.v[i] = c.clipped[i].xyz;
    }
    cpu_clipped.len = c.counts.y;
    r.ff_exact = vec4f(ltc_form_factor_vector(&cpu_clipped, LTC_EDGE_EXACT), 0.0);
    r.ff_fast = vec4f(ltc_form_factor_vector(&cpu_clipped, LTC_EDGE_FAST), 0.0);
    r.ff_poly = vec4f(ltc_form_factor_vector(&cpu_clipped, LTC_EDGE_POLYNOMIAL), 0.0);

    // Stage: unclipped transformed form factor and sphere.
    let inv_m = mat3x3f(c.inv_m[0].xyz, c.inv_m[1].xyz, c.inv_m[2].xyz);
    var cpu_local_poly = conf_load(c.local, n);
    r.ff_unclipped = vec4f(ltc_transformed_form_factor_vector(inv_m, &cpu_local_poly, LTC_EDGE_EXACT), 0.0);
    r.sphere = vec4f(ltc_sphere_form_factor(c.f.xyz), ltc_sphere_form_factor_table(c.f.xyz), 0.0, 0.0);

    // Stage: integrate_light from the CPU's local polygon and facing.
    let facing = c.params.z;
    r.integrate = vec4f(
        ltc_integrate_light(inv_m, &cpu_local_poly, facing, two_sided, LTC_HORIZON_CLIP, LTC_EDGE_EXACT),
        ltc_integrate_light(inv_m, &cpu_local_poly, facing, two_sided, LTC_HORIZON_CLIP, LTC_EDGE_FAST),
        ltc_integrate_light(inv_m, &cpu_local_poly, facing, two_sided, LTC_HORIZON_SPHERE, LTC_EDGE_EXACT),
        ltc_integrate_light(inv_m, &cpu_local_poly, facing, two_sided, LTC_HORIZON_SPHERE_TABLE, LTC_EDGE_EXACT),
    );

    // End to end.
    let m = LtcMaterial(c.base_color.xyz, c.base_color.w, c.params.x, c.params.y);
    let prep = ltc_prepare(c.position.xyz, c.normal.xyz, c.view.xyz, c.params.x, false);
    let s = ltc_shade_light(prep, c.light, m, c.counts.z, edge, false, true);
    r.specular = vec4f(s.specular, 0.0);
    r.diffuse = vec4f(s.diffuse, 0.0);
    let prep_d = ltc_prepare(c.position.xyz, c.normal.xyz, c.view.xyz, c.params.x, true);
    let sd = ltc_shade_light(prep_d, c.light, m, c.counts.z, edge, true, true);
    r.specular_disney = vec4f(sd.specular, 0.0);
    r.diffuse_disney = vec4f(sd.diffuse, 0.0);
    if ((c.light.flags & LTC_LIGHT_CONVEX_QUAD) != 0u) {
        // GpuLight::new repeats a triangle's vertex 0 in slot 3 (LTC_LIGHT_CONVEX_QUAD).
        let q = LtcQuad(array<vec3f, 4>(c.light.vertices[0].xyz, c.light.vertices[1].xyz, c.light.vertices[2].xyz, c.light.vertices[3].xyz));
        let sq = ltc_shade_convex_quad(prep, q, c.light.normal.xyz, c.light.radiance.xyz, two_sided, m, c.counts.z, edge, false);
        r.specular_quad = vec4f(sq.specular, 0.0);
        r.diffuse_quad = vec4f(sq.diffuse, 0.0);
        let sqd = ltc_shade_convex_quad(prep_d, q, c.light.normal.xyz, c.light.radiance.xyz, two_sided, m, c.counts.z, edge, true);
        r.specular_quad_disney = vec4f(sqd.specular, 0.0);
        r.diffuse_quad_disney = vec4f(sqd.diffuse, 0.0);
    }

    // Stage: the ellipse's cone (shape lights).
    let ec = c.ellipse[0].xyz;
    let eu = c.ellipse[1].xyz;
    let ev = c.ellipse[2].xyz;
    r.ellipse_ff = vec4f(ltc_ellipse_form_factor(ec, eu, ev), ltc_ellipse_form_factor_z(ec, eu, ev));
    let vis_s = ltc_ellipse_visible_polygon(inv_m * ec, inv_m * eu, inv_m * ev, ltc_horizon_normal(inv_m));
    let vis = ltc_ellipse_visible_polygon(ec, eu, ev, vec3f(0.0, 0.0, 1.0));
    r.ellipse_visible = vec4f(ltc_visible_ellipse_lobes(vis_s, vis, true, false, edge), 0.0, select(0.0, 1.0, vis.valid && vis_s.valid));
    r.circle_ff = vec4f(ltc_circle_form_factor_z(ec, eu, ev), ltc_lambert_ellipse(ec, eu, ev, true),
        ltc_straddling_circle_lambert(ec, eu, ev), 0.0);
    let kind = (c.light.flags >> LTC_LIGHT_SHAPE_SHIFT) & 7u;
    if (kind != 0u) {
        let pa = c.light.vertices[LTC_SHAPE_SLOT];
        let sp = LtcShapeParams(kind, pa.xyz, c.light.vertices[LTC_SHAPE_SLOT + 1u].xyz,
            c.light.vertices[LTC_SHAPE_SLOT + 2u].xyz, c.light.normal.xyz, pa.w);
        let ss = ltc_shade_shape(prep, sp, c.light.radiance.xyz, two_sided, m, c.counts.z, edge, false, LTC_PATHS_ALL);
        r.specular_shape = vec4f(ss.specular, 0.0);
        // The pipeline a scene of circles only compiles (LTC_PATH_ELLIPSES not set): its
        // diffuse, summed over the channels (checked for the disks that are circles).
        let circles = ltc_shade_shape(prep, sp, c.light.radiance.xyz, two_sided, m, c.counts.z, edge, false, LTC_PATHS_ALL & ~LTC_PATH_ELLIPSES);
        r.diffuse_shape = vec4f(ss.diffuse, dot(circles.diffuse, vec3f(1.0)));
        let ssd = ltc_shade_shape(prep_d, sp, c.light.radiance.xyz, two_sided, m, c.counts.z, edge, true, LTC_PATHS_ALL);
        r.specular_shape_disney = vec4f(ssd.specular, 0.0);
        r.diffuse_shape_disney = vec4f(ssd.diffuse, 0.0);
    }

    results[idx] = r;
}
