// kernel_bench.wgsl — the WGSL shading-kernel benchmark (bench support, not used for rendering),
// composed after ltc.wgsl and paper.wgsl. Each invocation shades one stored case (a point, its
// normal, view and material) lit by every light of `bench_lights` through one variant, and writes
// the sum, so the cost per light evaluation is the pass time / (cases × lights). The variant is a
// pipeline constant, as the renderer's paths are.

// 0: point light (GGX + Lambert, analytic), 1: the paper's quad shader (paper.wgsl),
// 2: ltc's convex-quad path (ltc_shade_convex_quad), 3: ltc's general path (ltc_shade_light),
// 4: ltc's shape path (ltc_shade_shape; the light's kind and parameters as GpuLight::for_area packs them),
// 5: ltc's textured convex-quad path (ltc_shade_textured_quad), 6: ltc's general textured path
// (ltc_shade_textured_light); both read the light's pyramid from the LtcLighting group.
override BENCH_VARIANT: u32 = 0u;
override BENCH_EDGE: u32 = 0u;     // LTC_EDGE_*
override BENCH_HORIZON: u32 = 0u;  // LTC_HORIZON_*
override BENCH_PATHS: u32 = LTC_PATHS_ALL;  // variant 4: the shape kinds compiled in (LTC_PATH_*)
override BENCH_SAMPLER: bool = true; // variants 5, 6: the pyramid through the atlas's sampler (else the exact bilinear)

// Twin: ltc_render::kernel_bench::BenchCase.
struct BenchCase {
    position: vec4f,
    normal: vec4f,
    // View (xyz), roughness (w).
    view: vec4f,
    // Base colour (xyz), metallic (w).
    base_color: vec4f,
}

@group(1) @binding(0) var<storage, read> bench_cases: array<BenchCase>;
@group(1) @binding(1) var<storage, read> bench_lights: array<LtcLight>;
@group(1) @binding(2) var<storage, read_write> bench_out: array<vec4f>;

@compute @workgroup_size(64)
fn bench(@builtin(global_invocation_id) gid: vec3u) {
    let idx = gid.x;
    if (idx >= arrayLength(&bench_cases)) {
        return;
    }
    let c = bench_cases[idx];
    let p = c.position.xyz;
    let n = c.normal.xyz;
    let v = c.view.xyz;
    let m = LtcMaterial(c.base_color.xyz, c.base_color.w, c.view.w, 0.04);
    var acc = vec3f(0.0);
    let count = arrayLength(&bench_lights);
    if (BENCH_VARIANT == 0u) {
        for (var i = 0u; i < count; i++) {
            // The light's centre as the point light, its radiance × area as the intensity.
            let s = ltc_shade_point_light(bench_lights[i].bounds.xyz, bench_lights[i].radiance.xyz, p, n, v, m);
            acc += s.specular + s.diffuse;
        }
    } else if (BENCH_VARIANT == 1u) {
        for (var i = 0u; i < count; i++) {
            let two_sided = (bench_lights[i].flags & LTC_LIGHT_TWO_SIDED) != 0u;
            let s = paper_shade_quad(p, n, v, m, bench_lights[i].vertices[0].xyz, bench_lights[i].vertices[1].xyz,
                bench_lights[i].vertices[2].xyz, bench_lights[i].vertices[3].xyz, bench_lights[i].radiance.xyz, two_sided);
            acc += s.specular + s.diffuse;
        }
    } else {
        let prep = ltc_prepare(p, n, v, m.roughness, false);
        for (var i = 0u; i < count; i++) {
            let two_sided = (bench_lights[i].flags & LTC_LIGHT_TWO_SIDED) != 0u;
            var s: LtcShaded;
            if (BENCH_VARIANT == 2u) {
                let q = LtcQuad(array<vec3f, 4>(bench_lights[i].vertices[0].xyz, bench_lights[i].vertices[1].xyz,
                    bench_lights[i].vertices[2].xyz, bench_lights[i].vertices[3].xyz));
                s = ltc_shade_convex_quad(prep, q, bench_lights[i].normal.xyz, bench_lights[i].radiance.xyz, two_sided, m, BENCH_HORIZON, BENCH_EDGE, false);
            } else if (BENCH_VARIANT == 5u) {
                let q = LtcQuad(array<vec3f, 4>(bench_lights[i].vertices[0].xyz, bench_lights[i].vertices[1].xyz,
                    bench_lights[i].vertices[2].xyz, bench_lights[i].vertices[3].xyz));
                s = ltc_shade_textured_quad(prep, q, bench_lights[i].normal.xyz, bench_lights[i].radiance.xyz,
                    two_sided, bench_lights[i].texture, m, BENCH_HORIZON, BENCH_EDGE, false, BENCH_SAMPLER);
            } else if (BENCH_VARIANT == 6u) {
                s = ltc_shade_textured_light(prep, bench_lights[i], ltc_light_textures[bench_lights[i].texture], m, BENCH_HORIZON, BENCH_EDGE, false, true, BENCH_SAMPLER);
            } else if (BENCH_VARIANT == 4u) {
                let pa = bench_lights[i].vertices[LTC_SHAPE_SLOT];
                let kind = (bench_lights[i].flags >> LTC_LIGHT_SHAPE_SHIFT) & 7u;
                let sp = LtcShapeParams(kind, pa.xyz, bench_lights[i].vertices[LTC_SHAPE_SLOT + 1u].xyz,
                    bench_lights[i].vertices[LTC_SHAPE_SLOT + 2u].xyz, bench_lights[i].normal.xyz, pa.w);
                s = ltc_shade_shape(prep, sp, bench_lights[i].radiance.xyz, two_sided, m, BENCH_HORIZON, BENCH_EDGE, false, BENCH_PATHS);
            } else {
                s = ltc_shade_light(prep, bench_lights[i], m, BENCH_HORIZON, BENCH_EDGE, false, true);
            }
            acc += s.specular + s.diffuse;
        }
    }
    bench_out[idx] = vec4f(acc, 1.0);
}
