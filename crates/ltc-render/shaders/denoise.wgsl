// denoise.wgsl — denoised shadows, step 3 of 4 (ltc_render::passes::shadow_passes): one
// edge-avoiding à-trous iteration (Dammertz et al. 2010; the B3-spline 5 × 5 kernel, taps
// `step` pixels apart) over every shadow slot's sums, numerator and denominator filtered apart
// with the same weights, as Heitz, Hill & McGuire 2018 (§5) do: the ratio of the filtered sums
// converges to the shadowed result, and where no ray was blocked around a pixel its sums stay
// equal (ratio exactly 1). Edge stopping: the shading normals' agreement (cosine^32) and the
// relative difference of the distances to the eye (the guide the estimate pass wrote).
// Layout: the guide for each pixel, then slot k at (k + 1)·pixels + pixel, in and out.

// Twin: ltc_render::gpu::GpuDenoise.
struct Denoise {
    width: u32,
    height: u32,
    slots: u32,
    step: u32,
}

@group(0) @binding(0) var<uniform> params: Denoise;
@group(0) @binding(1) var<storage, read> src: array<vec4f>;
@group(0) @binding(2) var<storage, read_write> dst: array<vec4f>;

// The B3 spline's weights.
const DENOISE_KERNEL = array<f32, 5>(0.0625, 0.25, 0.375, 0.25, 0.0625);
// The normals' exponent and the relative distance difference of weight 1/e at step 1.
const DENOISE_NORMAL_POWER: f32 = 32.0;
const DENOISE_DEPTH_SIGMA: f32 = 0.01;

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
    var sum = vec4f(0.0);
    var weight = 0.0;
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
            sum += w * src[base + qi];
            weight += w;
        }
    }
    dst[base + pixel] = select(src[base + pixel], sum / weight, weight > 0.0);
}
