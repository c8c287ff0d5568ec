// denoise.wgsl — denoised shadows, step 3 of 4 (ltc_render::passes::shadow_passes): one
// edge-avoiding à-trous iteration (Dammertz et al. 2010; the B3-spline 5 × 5 kernel, taps
// `step` pixels apart) over every shadow slot's sums, numerator and denominator filtered apart
// with the same weights, as Heitz, Hill & McGuire 2018 (§5) do: the ratio of the filtered sums
// converges to the shadowed result, and where no ray was blocked around a pixel its sums stay
// equal (ratio exactly 1). Edge stopping: the shading normals' agreement (cosine^32), the
// relative difference of the distances to the eye (the guide the estimate pass wrote) and, per
// lobe, the difference of the two pixels' visible fractions, exp(−Δf²/(2σ²)) with the scale σ
// of this iteration (ltc_render::gpu::denoise_sigma: the noise left in Δf, shrinking each
// iteration, so that noise is averaged and a contact shadow's edge kept); a lobe's numerator and
// denominator share their weights.
// Layout: the guide for each pixel, then slot k at (k + 1)·pixels + pixel, in and out.

// Twin: ltc_render::gpu::GpuDenoise.
struct Denoise {
    width: u32,
    height: u32,
    slots: u32,
    step: u32,
    sigma: f32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Denoise;
@group(0) @binding(1) var<storage, read> src: array<vec4f>;
@group(0) @binding(2) var<storage, read_write> dst: array<vec4f>;

// The B3 spline's weights.
const DENOISE_KERNEL = array<f32, 5>(0.0625, 0.25, 0.375, 0.25, 0.0625);
// The normals' exponent and the relative distance difference of weight 1/e at step 1.
const DENOISE_NORMAL_POWER: f32 = 32.0;
const DENOISE_DEPTH_SIGMA: f32 = 0.01;

// A lobe's visible fraction from its (numerator, denominator) sums: 1 where the denominator is 0
// (no information), as the shading pass takes it. Twin: cpu.rs's denoise_fraction.
fn denoise_fraction(num: f32, den: f32) -> f32 {
    return select(1.0, clamp(num / den, 0.0, 1.0), den > 0.0);
}

@compute @workgroup_size(8, 8, 1)
fn cs_atrous(@builtin(global_invocation_id) id: vec3u) {
    if (id.x >= params.width || id.y >= params.height || id.z >= params.slots) {
        return;
    }
    let pixels = params.width * params.height;
    let pixel = id.y * params.width + id.x;
    let guide = src[pixel];
    if (id.z == 0u) {
        dst[pixel] = guide; // the guide passes through to the next iteration
    }
    let base = (id.z + 1u) * pixels;
    if (guide.w == 0.0) {
        dst[base + pixel] = vec4f(0.0);
        return;
    }
    let own = src[base + pixel];
    let fp = vec2f(denoise_fraction(own.x, own.y), denoise_fraction(own.z, own.w));
    let inv = 1.0 / (2.0 * params.sigma * params.sigma);
    var sum = vec4f(0.0);
    var weight = vec2f(0.0);
    let step = i32(params.step);
    for (var j = 0; j < 5; j++) {
        for (var i = 0; i < 5; i++) {
            let q = vec2i(id.xy) + vec2i(i - 2, j - 2) * step;
            if (q.x < 0 || q.y < 0 || q.x >= i32(params.width) || q.y >= i32(params.height)) {
                continue;
            }
            let qi = u32(q.y) * params.width + u32(q.x);
            let g = src[qi];
            if (g.w == 0.0) {
                continue;
            }
            let wn = pow(max(dot(guide.xyz, g.xyz), 0.0), DENOISE_NORMAL_POWER);
            let wz = exp(-abs(guide.w - g.w) / (DENOISE_DEPTH_SIGMA * guide.w * f32(params.step)));
            let w = DENOISE_KERNEL[i] * DENOISE_KERNEL[j] * wn * wz;
            let v = src[base + qi];
            // Per lobe: numerator and denominator with the same weight.
            let ds = fp.x - denoise_fraction(v.x, v.y);
            let dd = fp.y - denoise_fraction(v.z, v.w);
            let ws = w * exp(-ds * ds * inv);
            let wd = w * exp(-dd * dd * inv);
            sum += vec4f(ws, ws, wd, wd) * v;
            weight += vec2f(ws, wd);
        }
    }
    let spec = select(own.xy, sum.xy / weight.x, weight.x > 0.0);
    let diff = select(own.zw, sum.zw / weight.y, weight.y > 0.0);
    dst[base + pixel] = vec4f(spec, diff);
}
