// prefilter.wgsl — the GPU twin of ltc_core::texture::LightTexture::prefilter, fast enough to
// run every frame (video, animated screens). Standalone (not composed after ltc.wgsl).
//
// The pyramid is normalized convolution: the chain carries (L·m, m) in one vec4 (rgb, w), blurs
// both with the same un-normalized sampled Gaussian (mirrored borders), resamples at a third of
// the resolution, and each level stores blur(L·m)/blur(m). One dispatch per step, in the order
// of the Rust loop (ltc_render::light_texture::PrefilterPlan builds the steps and the kernels
// with the Rust twin's arithmetic, so the weights are the CPU's bits):
//   init → blur_x → blur_y → normalize(level 0) →
//   [blur_x → blur_y → resample → normalize(level k)]… → fill(level L−2) … fill(level 0)
//   → pack(level 0) … pack(level L−1).
// Each thread computes one output texel; `work` holds two ping-pong images. `pack` copies each
// finished level into its region of the light atlas, the texture the shaders' sampler path
// reads (its format, rgba32float or rgba16float, is ltc_render::light_texture::atlas_format's).

// Twin: ltc_render::light_texture::GpuPrefilterStep (256 bytes: one dynamic-offset slot).
struct Step {
    // Source image: first texel (in `work`, `pyramid` for fill; `source` for init) and size.
    src: u32,
    width: u32,
    height: u32,
    // Kernel radius r (2r + 1 taps) for the blurs.
    radius: u32,
    // Destination image: first texel (in `work`, or in `pyramid` for normalize/fill; for pack
    // the region's corner in the atlas, x | y << 16) and size.
    dst: u32,
    dst_width: u32,
    dst_height: u32,
    _pad0: u32,
    // Kernel weights exp(−i²/2σ²), i = −r..=r, four per vec4 (r ≤ 15).
    weights: array<vec4f, 8>,
    _pad1: array<vec4f, 6>,
}

@group(0) @binding(0) var<uniform> params: Step;
@group(0) @binding(1) var<storage, read> source: array<vec4f>;
@group(0) @binding(2) var<storage, read> mask: array<f32>;
@group(0) @binding(3) var<storage, read_write> work: array<vec4f>;
@group(0) @binding(4) var<storage, read_write> pyramid: array<vec4f>;
@group(0) @binding(5) var atlas: texture_storage_2d<rgba32float, write>;

fn weight(j: u32) -> f32 {
    return params.weights[j / 4u][j % 4u];
}

// Twin: ltc_core::texture's `reflect` (edge texels repeated: … 1 0 | 0 1 … n−1 | n−1 …).
fn mirror_index(q_in: i32, len: u32) -> u32 {
    let n = i32(len);
    var q = q_in;
    loop {
        if (q < 0) {
            q = -q - 1;
        } else if (q >= n) {
            q = 2 * n - q - 1;
        } else {
            return u32(q);
        }
    }
    return 0u; // unreachable
}

// L·m and m of the input (twin: the premultiplied chain's start).
@compute @workgroup_size(8, 8)
fn prefilter_init(@builtin(global_invocation_id) gid: vec3u) {
    if (gid.x >= params.width || gid.y >= params.height) {
        return;
    }
    let i = gid.y * params.width + gid.x;
    let m = mask[i];
    work[params.dst + i] = vec4f(source[i].xyz * m, m);
}

// Twin: the rows pass of ltc_core::texture's `blur` (taps summed in the same order).
@compute @workgroup_size(8, 8)
fn prefilter_blur_x(@builtin(global_invocation_id) gid: vec3u) {
    if (gid.x >= params.width || gid.y >= params.height) {
        return;
    }
    let r = i32(params.radius);
    let row = params.src + gid.y * params.width;
    var s = vec4f(0.0);
    for (var j = 0u; j <= 2u * params.radius; j++) {
        let q = mirror_index(i32(gid.x) + i32(j) - r, params.width);
        s += weight(j) * work[row + q];
    }
    work[params.dst + gid.y * params.width + gid.x] = s;
}

// Twin: the columns pass of ltc_core::texture's `blur`.
@compute @workgroup_size(8, 8)
fn prefilter_blur_y(@builtin(global_invocation_id) gid: vec3u) {
    if (gid.x >= params.width || gid.y >= params.height) {
        return;
    }
    let r = i32(params.radius);
    var s = vec4f(0.0);
    for (var j = 0u; j <= 2u * params.radius; j++) {
        let q = mirror_index(i32(gid.y) + i32(j) - r, params.height);
        s += weight(j) * work[params.src + q * params.width + gid.x];
    }
    work[params.dst + gid.y * params.width + gid.x] = s;
}

// Twin: ltc_core::texture's `bilinear` over a `width × height` image at `base` in `work`.
fn work_bilinear(base: u32, w: u32, h: u32, uv: vec2f) -> vec4f {
    let p = clamp(uv, vec2f(0.0), vec2f(1.0)) * vec2f(f32(w), f32(h)) - 0.5;
    let i0 = floor(p);
    let f = p - i0;
    let x0 = min(u32(max(i0.x, 0.0)), w - 1u);
    let x1 = min(u32(max(i0.x + 1.0, 0.0)), w - 1u);
    let y0 = min(u32(max(i0.y, 0.0)), h - 1u);
    let y1 = min(u32(max(i0.y + 1.0, 0.0)), h - 1u);
    let top = work[base + y0 * w + x0] * (1.0 - f.x) + work[base + y0 * w + x1] * f.x;
    let bottom = work[base + y1 * w + x0] * (1.0 - f.x) + work[base + y1 * w + x1] * f.x;
    return top * (1.0 - f.y) + bottom * f.y;
}

// The same over `pyramid` (rgb only).
fn pyramid_bilinear(base: u32, w: u32, h: u32, uv: vec2f) -> vec3f {
    let p = clamp(uv, vec2f(0.0), vec2f(1.0)) * vec2f(f32(w), f32(h)) - 0.5;
    let i0 = floor(p);
    let f = p - i0;
    let x0 = min(u32(max(i0.x, 0.0)), w - 1u);
    let x1 = min(u32(max(i0.x + 1.0, 0.0)), w - 1u);
    let y0 = min(u32(max(i0.y, 0.0)), h - 1u);
    let y1 = min(u32(max(i0.y + 1.0, 0.0)), h - 1u);
    let top = pyramid[base + y0 * w + x0].xyz * (1.0 - f.x) + pyramid[base + y0 * w + x1].xyz * f.x;
    let bottom = pyramid[base + y1 * w + x0].xyz * (1.0 - f.x) + pyramid[base + y1 * w + x1].xyz * f.x;
    return top * (1.0 - f.y) + bottom * f.y;
}

// Resampling at the coarse texel centres (twin: the `at` closure + `bilinear` of the Rust loop).
@compute @workgroup_size(8, 8)
fn prefilter_resample(@builtin(global_invocation_id) gid: vec3u) {
    if (gid.x >= params.dst_width || gid.y >= params.dst_height) {
        return;
    }
    let uv = vec2f((f32(gid.x) + 0.5) / f32(params.dst_width), (f32(gid.y) + 0.5) / f32(params.dst_height));
    work[params.dst + gid.y * params.dst_width + gid.x] = work_bilinear(params.src, params.width, params.height, uv);
}

// Twin: ltc_core::texture's `normalize` (+ the `covered` flag in w: blurred coverage > 1e-20).
@compute @workgroup_size(8, 8)
fn prefilter_normalize(@builtin(global_invocation_id) gid: vec3u) {
    if (gid.x >= params.width || gid.y >= params.height) {
        return;
    }
    let i = gid.y * params.width + gid.x;
    let v = work[params.src + i];
    var c = vec3f(0.0);
    if (v.w > 1e-6) {
        c = v.xyz / v.w;
    }
    pyramid[params.dst + i] = vec4f(c, select(0.0, 1.0, v.w > 1e-20));
}

// Twin: the final loop of the Rust prefilter: texels no blurred coverage reached take the next
// coarser level's (already filled) value. `src` = the coarser level, `dst` = this level.
@compute @workgroup_size(8, 8)
fn prefilter_fill(@builtin(global_invocation_id) gid: vec3u) {
    if (gid.x >= params.dst_width || gid.y >= params.dst_height) {
        return;
    }
    let i = params.dst + gid.y * params.dst_width + gid.x;
    if (pyramid[i].w != 0.0) {
        return;
    }
    let uv = vec2f((f32(gid.x) + 0.5) / f32(params.dst_width), (f32(gid.y) + 0.5) / f32(params.dst_height));
    pyramid[i] = vec4f(pyramid_bilinear(params.src, params.width, params.height, uv), 0.0);
}

// Level `src` (`width × height` texels of `pyramid`) into its atlas region (corner `dst`):
// the rgb as computed (rounded to half floats in an rgba16float atlas), w = 1.
@compute @workgroup_size(8, 8)
fn prefilter_pack(@builtin(global_invocation_id) gid: vec3u) {
    if (gid.x >= params.width || gid.y >= params.height) {
        return;
    }
    let corner = vec2u(params.dst & 0xffffu, params.dst >> 16u);
    textureStore(atlas, corner + gid.xy, vec4f(pyramid[params.src + gid.y * params.width + gid.x].xyz, 1.0));
}
