// cull.wgsl — tiled light culling (compute), composed after ltc-wgsl's lighting source and frame.wgsl. Used when
// a scene has many lights (the "many" light class of the pipeline key). One 16×16 workgroup per screen tile:
// 1. every thread reconstructs its pixel's world position from the depth prepass;
// 2. a tree reduction gives the tile's world-space bounding box (of the visible surface);
// 3. the lights are tested 256 at a time, one per thread, and thread 0 appends the survivors in
//    index order, so the list (and the summation order in the shading pass) is deterministic.
// A light survives unless it is beyond its range from the box, or one-sided with the whole box
// on or behind its plane. The fragment shader refines with the per-point tests (ltc_light_within_range, then each path's tangent-plane test
// and facing).

const TILE: u32 = 16u;
const TILE_THREADS: u32 = 256u;

// The depth prepass, read as an unfilterable float texture (GLSL cannot texelFetch a depth texture).
@group(2) @binding(0) var depth: texture_2d<f32>;
@group(2) @binding(1) var<storage, read_write> tile_lights: array<u32>;

var<workgroup> box_min: array<vec3f, TILE_THREADS>;
var<workgroup> box_max: array<vec3f, TILE_THREADS>;
var<workgroup> keep: array<u32, TILE_THREADS>;
var<workgroup> tile_count: u32;

fn light_may_reach_box(light: LtcLight, lo: vec3f, hi: vec3f) -> bool {
    if (light.range >= 0.0) {
        let c = clamp(light.bounds.xyz, lo, hi);
        if (distance(c, light.bounds.xyz) - light.bounds.w > light.range) {
            return false;
        }
    }
    if ((light.flags & LTC_LIGHT_TWO_SIDED) == 0u) {
        // The box corner furthest in front of the light's plane.
        let nrm = light.normal.xyz;
        let corner = select(lo, hi, nrm > vec3f(0.0));
        if (dot(nrm, corner - light.vertices[0].xyz) <= 0.0) {
            return false;
        }
    }
    return true;
}

@compute @workgroup_size(16, 16)
fn cull_tiles(@builtin(workgroup_id) wg: vec3u, @builtin(local_invocation_index) li: u32,
              @builtin(local_invocation_id) lid: vec3u) {
    let pixel = wg.xy * TILE + lid.xy;
    let size = textureDimensions(depth);
    var lo = vec3f(3.0e38);
    var hi = vec3f(-3.0e38);
    if (pixel.x < size.x && pixel.y < size.y) {
        let d = textureLoad(depth, vec2i(pixel), 0).r;
        if (d < 1.0) {
            let p = frame_world_position(pixel.xy, d);
            // Grow by a small relative margin: the rasterized depth is quantized.
            let eps = vec3f(1e-3 * (1.0 + length(p)));
            lo = p - eps;
            hi = p + eps;
        }
    }
    box_min[li] = lo;
    box_max[li] = hi;
    if (li == 0u) {
        tile_count = 0u;
    }
    workgroupBarrier();
    for (var s = TILE_THREADS / 2u; s > 0u; s = s >> 1u) {
        if (li < s) {
            box_min[li] = min(box_min[li], box_min[li + s]);
            box_max[li] = max(box_max[li], box_max[li + s]);
        }
        workgroupBarrier();
    }
    let tlo = box_min[0];
    let thi = box_max[0];
    let empty = tlo.x > thi.x;
    let tile = wg.y * frame.tiles_x + wg.x;
    let start = tile * (frame.tile_capacity + 1u);
    let n = frame.area_light_count;
    for (var base = 0u; base < n; base += TILE_THREADS) {
        let i = base + li;
        var k = 0u;
        if (!empty && i < n && light_may_reach_box(ltc_lights[i], tlo, thi)) {
            k = 1u;
        }
        keep[li] = k;
        workgroupBarrier();
        if (li == 0u) {
            var c = tile_count;
            for (var j = 0u; j < TILE_THREADS; j++) {
                if (keep[j] != 0u && c < frame.tile_capacity) {
                    tile_lights[start + 1u + c] = base + j;
                    c += 1u;
                }
            }
            tile_count = c;
        }
        workgroupBarrier();
    }
    if (li == 0u) {
        tile_lights[start] = tile_count;
    }
}
