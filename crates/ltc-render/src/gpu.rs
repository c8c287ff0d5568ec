//! GPU packing: the `#[repr(C)]` Pod twins of the WGSL structs. The naga test
//! (`tests/naga.rs`) checks every size and field offset here against the shaders, so there is
//! no "keep in sync" comment to trust.
//!
//! The scene *description* ([`crate::scene`]) is plain Rust data; this module is the only place
//! that knows how it is laid out for the GPU.

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3, Vec4};
use ltc_core::MAX_VERTICES;

/// Light flag: emits from both faces. WGSL twin: `LTC_LIGHT_TWO_SIDED`.
pub const LIGHT_TWO_SIDED: u32 = 1;
/// Light flag: textured ([`GpuLight::texture`] indexes the scene's light textures).
/// WGSL twin: `LTC_LIGHT_TEXTURED`.
pub const LIGHT_TEXTURED: u32 = 2;
/// Light flag: not drawn by the light pass (its geometry draws itself). WGSL twin: `LTC_LIGHT_HIDDEN`.
pub const LIGHT_HIDDEN: u32 = 4;
/// Light flag: a convex polygon of at most 4 vertices ([`ltc_core::Polygon::is_convex`]): shaded
/// by the register-resident convex-quad path (`ltc_shade_convex_quad`), which reads
/// `vertices[0..4]` and not `count`: a triangle with this flag repeats vertex 0 in `vertices[3]`
/// ([`GpuLight::new`] packs it so). WGSL twin: `LTC_LIGHT_CONVEX_QUAD`.
pub const LIGHT_CONVEX_QUAD: u32 = 8;
/// Light flag: a convex polygon of any vertex count ([`ltc_core::Polygon::is_convex`]; not a
/// shape): the shadow estimator's polygon sampler (ltc-wgsl's `shadow.wgsl`, a fan of
/// triangles) applies. WGSL twin: `LTC_LIGHT_CONVEX`.
pub const LIGHT_CONVEX: u32 = 16;

/// The bits of a light's flags holding its shape kind (`flags >> LIGHT_SHAPE_SHIFT & 7`): 0 a
/// polygon, else one of [`SHAPE_DISK`], [`SHAPE_SPHERE`], [`SHAPE_LINE`], [`SHAPE_TUBE`]. WGSL
/// twin: `LTC_LIGHT_SHAPE_SHIFT`.
pub const LIGHT_SHAPE_SHIFT: u32 = 8;
/// Shape kind: disk or ellipse (`LTC_SHAPE_DISK`).
pub const SHAPE_DISK: u32 = 1;
/// Shape kind: sphere (`LTC_SHAPE_SPHERE`).
pub const SHAPE_SPHERE: u32 = 2;
/// Shape kind: thin line (`LTC_SHAPE_LINE`).
pub const SHAPE_LINE: u32 = 3;
/// Shape kind: tube / capsule (`LTC_SHAPE_TUBE`).
pub const SHAPE_TUBE: u32 = 4;
/// Where a shape light keeps its parameters: vertices `SHAPE_SLOT..SHAPE_SLOT + 3` (its outline,
/// at most 12 vertices, takes the first ones). Disk: centre, half-axis u, half-axis v. Sphere:
/// centre, radius in `.w` of the first. Line, tube: the two ends, radius in `.w` of the first.
/// WGSL twin: `LTC_SHAPE_SLOT`.
pub const SHAPE_SLOT: usize = 13;

/// ltc-wgsl's `LTC_PATH_DISKS`: the shape path's disk code is compiled in. The kinds' bits
/// follow the kinds' order: [`shape_path`]`(kind)` = `PATH_DISKS << (kind − 1)`.
pub const PATH_DISKS: u32 = 16;
/// `LTC_PATH_ELLIPSES`: with [`PATH_DISKS`], the identity lobe's cone for disks that are not
/// circles ([`ltc_core::shapes::Disk::is_circle`]; else the circle's closed forms only).
pub const PATH_ELLIPSES: u32 = 0x400;
/// `LTC_PATH_SHAPES`: the code of all four shape kinds.
pub const PATH_SHAPES: u32 = 0xF0;
/// `LTC_PATH_TEXTURED_GENERAL`: the general path's textured variant.
pub const PATH_TEXTURED_GENERAL: u32 = 0x100;
/// `LTC_PATH_TEXTURE_SAMPLER`: light textures through the light atlas's sampler (scene.wgsl sets
/// it from [`crate::PipelineKey::EXACT_LIGHT_TEXTURES`]'s absence).
pub const PATH_TEXTURE_SAMPLER: u32 = 0x200;

/// The `LTC_PATH_*` bit that compiles in the code of shape kind `kind` ([`SHAPE_DISK`] ..
/// [`SHAPE_TUBE`]); 0 for a polygon (kind 0).
#[must_use]
pub fn shape_path(kind: u32) -> u32 {
    if (SHAPE_DISK..=SHAPE_TUBE).contains(&kind) { PATH_DISKS << (kind - SHAPE_DISK) } else { 0 }
}

/// Whether `shape` needs [`PATH_ELLIPSES`] (`PipelineKey::ELLIPSES`): a disk that is not a
/// circle.
#[must_use]
pub fn needs_ellipses(shape: &ltc_core::Shape) -> bool {
    matches!(shape, ltc_core::Shape::Disk(d) if !d.is_circle())
}

/// Whether `polygon` takes the convex-quad path on the GPU.
#[must_use]
pub fn is_convex_quad(polygon: &ltc_core::Polygon) -> bool {
    polygon.len() <= 4 && polygon.is_convex()
}

/// Material flag: a normal texture is bound.
pub const MATERIAL_NORMAL_MAP: u32 = 1;
/// Material flag: double-sided (back faces are shaded with the flipped normal).
pub const MATERIAL_DOUBLE_SIDED: u32 = 2;

/// One polygon light. WGSL twin: `LtcLight` in `ltc.wgsl` (320 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GpuLight {
    /// World-space vertices (xyz, w = 0); the first `count` are valid. A triangle flagged
    /// [`LIGHT_CONVEX_QUAD`] repeats vertex 0 in slot 3.
    pub vertices: [[f32; 4]; MAX_VERTICES],
    /// Unit front normal, [`ltc_core::Polygon::normal`] (xyz).
    pub normal: [f32; 4],
    /// Linear RGB radiance (xyz).
    pub radiance: [f32; 4],
    /// Bounding sphere: centre (xyz) and radius (w).
    pub bounds: [f32; 4],
    /// Vertex count, 3..=16.
    pub count: u32,
    /// [`LIGHT_TWO_SIDED`] | [`LIGHT_TEXTURED`].
    pub flags: u32,
    /// Culling range beyond the bounding sphere, negative for none.
    pub range: f32,
    /// With [`LIGHT_TEXTURED`]: index into the scene's [`crate::light_texture::GpuLightTexture`]s.
    pub texture: u32,
}

impl GpuLight {
    /// Packs a light.
    #[must_use]
    pub fn new(light: &ltc_core::PolygonLight, range: Option<f32>) -> Self {
        let mut vertices = [[0.0; 4]; MAX_VERTICES];
        let verts = light.polygon.vertices();
        for (dst, v) in vertices.iter_mut().zip(verts) {
            *dst = [v.x, v.y, v.z, 0.0];
        }
        let convex_quad = is_convex_quad(&light.polygon);
        if convex_quad && verts.len() == 3 {
            // The convex-quad path reads four vertices (a zero-length closing edge adds 0) and
            // no count: one storage read per light less (kernel bench, docs/BENCHMARKS.md).
            vertices[3] = vertices[0];
        }
        let (centre, radius) = bounding_sphere(verts);
        Self {
            vertices,
            normal: light.polygon.normal().extend(0.0).to_array(),
            radiance: light.radiance.extend(0.0).to_array(),
            bounds: centre.extend(radius).to_array(),
            count: verts.len() as u32,
            flags: if light.two_sided { LIGHT_TWO_SIDED } else { 0 }
                | if convex_quad { LIGHT_CONVEX_QUAD } else { 0 }
                | if light.polygon.is_convex() { LIGHT_CONVEX } else { 0 },
            range: range.unwrap_or(-1.0),
            texture: 0,
        }
    }

    /// A light of ltc-render's [`crate::AreaLight`] description: the polygon, or for a shape
    /// light its outline plus the shape's kind and parameters ([`SHAPE_SLOT`]).
    #[must_use]
    pub fn for_area(light: &crate::AreaLight) -> Self {
        use ltc_core::shapes::Shape;
        let mut g = Self::new(&light.light, light.range);
        let Some(shape) = light.shape else { return g };
        let (kind, params) = match shape {
            Shape::Disk(d) => (SHAPE_DISK, [d.center().extend(0.0), d.axis_u().extend(0.0), d.axis_v().extend(0.0)]),
            Shape::Sphere(s) => (SHAPE_SPHERE, [s.center().extend(s.radius()), Vec4::ZERO, Vec4::ZERO]),
            Shape::Line(l) => (SHAPE_LINE, [l.ends().0.extend(l.radius()), l.ends().1.extend(0.0), Vec4::ZERO]),
            Shape::Tube(t) => (SHAPE_TUBE, [t.ends().0.extend(t.radius()), t.ends().1.extend(0.0), Vec4::ZERO]),
        };
        debug_assert!(light.light.polygon.len() < SHAPE_SLOT, "a shape's outline overlaps its parameters");
        for (k, p) in params.iter().enumerate() {
            g.vertices[SHAPE_SLOT + k] = p.to_array();
        }
        if let Shape::Disk(d) = shape {
            g.normal = d.normal().extend(0.0).to_array(); // the disk's own (f64-computed) normal
        }
        g.flags = (g.flags & !(LIGHT_CONVEX_QUAD | LIGHT_CONVEX)) | (kind << LIGHT_SHAPE_SHIFT);
        g
    }

    /// The light's shape kind ([`SHAPE_DISK`] .. [`SHAPE_TUBE`]), `None` for a polygon.
    #[must_use]
    pub fn shape_kind(&self) -> Option<u32> {
        Some((self.flags >> LIGHT_SHAPE_SHIFT) & 7).filter(|&k| k != 0)
    }
}

/// A bounding sphere of points (centroid + largest distance; not minimal, but cheap and safe).
#[must_use]
pub fn bounding_sphere(points: &[Vec3]) -> (Vec3, f32) {
    let c = points.iter().copied().sum::<Vec3>() / points.len().max(1) as f32;
    let r = points.iter().map(|p| p.distance(c)).fold(0.0_f32, f32::max);
    (c, r)
}

/// One point light (the benchmark's floor). WGSL twin: `PointLight` in `scene.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GpuPointLight {
    /// Position (xyz); w unused.
    pub position: [f32; 4],
    /// Radiant intensity, linear RGB (W/sr per channel; xyz).
    pub intensity: [f32; 4],
}

/// Per-frame uniforms. WGSL twin: `Frame` in `scene.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GpuFrame {
    /// World → clip.
    pub view_proj: [[f32; 4]; 4],
    /// Clip → world.
    pub inv_view_proj: [[f32; 4]; 4],
    /// Eye position (xyz).
    pub camera_position: [f32; 4],
    /// width, height, 1/width, 1/height.
    pub viewport: [f32; 4],
    /// Number of polygon lights.
    pub area_light_count: u32,
    /// Number of point lights.
    pub point_light_count: u32,
    /// Tile edge in pixels (tiled culling).
    pub tile_size: u32,
    /// Tiles per row.
    pub tiles_x: u32,
    /// Tiles per column.
    pub tiles_y: u32,
    /// Light indices a tile list holds.
    pub tile_capacity: u32,
    /// Shadow rays per pixel per shadowed light ([`crate::Shadows::samples_per_pixel`]; 0
    /// without shadows).
    pub shadow_samples: u32,
    /// The frame's shadow seed ([`crate::Shadows::seed`] + the frames accumulated before).
    pub shadow_seed: u32,
    /// Still frames accumulated before this one ([`crate::Shadows::accumulate`]): the estimate
    /// pass weighs its sums `1/(shadow_history + 1)` into their running mean (0: it replaces it).
    pub shadow_history: u32,
    /// Padding to the uniform's 16-byte size.
    pub _pad: [u32; 3],
}

/// Per-material uniforms. WGSL twin: `Material` in `scene.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GpuMaterial {
    /// Linear base colour factor (rgba).
    pub base_color: [f32; 4],
    /// Emissive factor × strength (rgb).
    pub emissive: [f32; 4],
    /// Metallic factor.
    pub metallic: f32,
    /// Perceptual roughness factor.
    pub roughness: f32,
    /// Normal-map scale.
    pub normal_scale: f32,
    /// Dielectric F0.
    pub dielectric_f0: f32,
    /// [`MATERIAL_NORMAL_MAP`] | [`MATERIAL_DOUBLE_SIDED`].
    pub flags: u32,
    /// Padding.
    pub _pad: [u32; 3],
}

/// Per-draw uniforms (bound with a dynamic offset). WGSL twin: `Draw` in `scene.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GpuDraw {
    /// Object → world.
    pub model: [[f32; 4]; 4],
    /// Inverse transpose of `model` (for normals).
    pub normal_matrix: [[f32; 4]; 4],
    /// First index of this draw's light list in the light-index buffer.
    pub light_offset: u32,
    /// Length of the list.
    pub light_count: u32,
    /// Padding.
    pub _pad: [u32; 2],
}

impl GpuDraw {
    /// From a model matrix and a light list range.
    #[must_use]
    pub fn new(model: Mat4, light_offset: u32, light_count: u32) -> Self {
        Self {
            model: model.to_cols_array_2d(),
            normal_matrix: model.inverse().transpose().to_cols_array_2d(),
            light_offset,
            light_count,
            _pad: [0; 2],
        }
    }
}

/// Post-processing uniforms. WGSL twin: `Post` in `tonemap.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GpuPost {
    /// Linear exposure scale `2^EV`.
    pub exposure: f32,
    /// Padding.
    pub _pad: [f32; 3],
}

/// An interleaved vertex. WGSL twin: `VsIn` in `scene.wgsl` (locations 0..=3).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GpuVertex {
    /// Object-space position.
    pub position: [f32; 3],
    /// Object-space normal.
    pub normal: [f32; 3],
    /// Texture coordinate 0.
    pub uv: [f32; 2],
    /// Tangent (xyz) and bitangent sign (w).
    pub tangent: [f32; 4],
}

/// Stride of [`GpuDraw`] in the dynamic-offset uniform buffer (the WebGPU default alignment).
pub const DRAW_STRIDE: u64 = 256;

/// `Vec4` helper for packing.
#[inline]
#[must_use]
pub fn v4(v: Vec3, w: f32) -> [f32; 4] {
    Vec4::new(v.x, v.y, v.z, w).to_array()
}

/// Deepest tree the WGSL traversal's fixed stack (`LTC_BVH_STACK` in `shaders/bvh.wgsl`) holds.
pub const BVH_MAX_DEPTH: usize = 64;

/// "No shadow slot" in the slot table of [`pack_bvh`]. WGSL twin: `LTC_NO_SHADOW_SLOT`.
pub const NO_SHADOW_SLOT: u32 = u32::MAX;

/// A [`crate::bvh::Bvh`] and the shadow slots as the shadow passes read them
/// (`shaders/bvh.wgsl`), one `array<vec4f>`: `[0]` a header (node count, the triangles' first
/// element, the number of shadow slots, the slot table's first element; bit patterns of `u32`s),
/// node `k` at `1 + 2k` (`min.xyz, prim_count` and `max.xyz, first_index`: obvhs's BVH2 node, an
/// inner node has `prim_count` 0 and its children at `first_index` and `first_index + 1`), the
/// triangles in leaf order (obvhs's `primitive_indices`), three positions each, then one element
/// per light: `x` its shadow slot ([`NO_SHADOW_SLOT`] if `shadowed[i]` is false), `y` the light
/// of slot `i` (slots number the shadowed lights in order: denoised shadows keep sums per slot),
/// `z` the element of its first triangle and `w` their count (0: a convex light, sampled by the
/// fan of its vertices), then each light's `light_triangles[i]` (vertex indices in `xyz`: the CPU
/// sampler's triangulation of a concave polygon, `ltc_core::ground_truth::polygon_triangles`).
/// The boxes are
/// widened by a relative 1e-6 of the scene's extent (plus 1e-30), so that the f32 slab test in
/// WGSL cannot reject a ray the CPU's traversal lets through: the triangles themselves are tested
/// exactly as [`crate::bvh::ray_triangle`] tests them.
///
/// Returns the words, the tree's depth and the number of slots.
#[must_use]
pub fn pack_bvh(
    bvh: &crate::bvh::Bvh,
    shadowed: &[bool],
    light_triangles: &[Vec<[u32; 3]>],
) -> (Vec<[f32; 4]>, usize, u32) {
    let tree = bvh.tree();
    let nodes = &tree.nodes;
    let triangles = bvh.triangles();
    let base = 1 + 2 * nodes.len();
    let table = base + 3 * tree.primitive_indices.len();
    let mut out = Vec::with_capacity(table + shadowed.len());
    let word = |x: u32| f32::from_bits(x);
    let slot_lights: Vec<u32> = (0..shadowed.len() as u32).filter(|&i| shadowed[i as usize]).collect();
    let slots = slot_lights.len() as u32;
    out.push([word(nodes.len() as u32), word(base as u32), word(slots), word(table as u32)]);
    let extent = nodes.first().map_or(0.0, |n| (n.aabb.max - n.aabb.min).abs().max_element());
    let pad = Vec3::splat(1e-6 * extent + 1e-30);
    for n in nodes {
        let (lo, hi) = (Vec3::from(n.aabb.min) - pad, Vec3::from(n.aabb.max) + pad);
        out.push([lo.x, lo.y, lo.z, word(n.prim_count)]);
        out.push([hi.x, hi.y, hi.z, word(n.first_index)]);
    }
    for &k in &tree.primitive_indices {
        for p in triangles[k as usize].p {
            out.push(v4(p, 0.0));
        }
    }
    let mut next = 0;
    let mut first = table + shadowed.len();
    for (i, &s) in shadowed.iter().enumerate() {
        let slot = if s {
            next += 1;
            next - 1
        } else {
            NO_SHADOW_SLOT
        };
        let count = light_triangles.get(i).map_or(0, Vec::len);
        let light = slot_lights.get(i).copied().unwrap_or(NO_SHADOW_SLOT);
        out.push([word(slot), word(light), word(first as u32), word(count as u32)]);
        first += count;
    }
    for t in light_triangles {
        out.extend(t.iter().map(|&[a, b, c]| [word(a), word(b), word(c), 0.0]));
    }
    (out, depth(nodes), slots)
}

/// How much one à-trous iteration lowers the noise's standard deviation where the guide lets
/// every tap through: `√(Σ w²)` of the 5 × 5 B3 kernel, `Σ w²` of the 1-D one, 70/256.
pub const DENOISE_NOISE_DECAY: f32 = 0.273_437_5;

/// The visible-fraction scale of à-trous iteration `iteration`'s edge stopping over sums of
/// `rays` shadow rays (samples per pixel × frames averaged): a neighbour's lobe counts with
/// `exp(−Δf² / (2σ²))`, `Δf` the difference of the two pixels' visible fractions, as Dammertz et
/// al. 2010 stop at the image's own edges with a scale that shrinks each iteration. `σ` is 2√2
/// standard deviations of the noise in that difference: a fraction's noise is at most
/// `0.5/√rays` (binomial) and each iteration has lowered it by [`DENOISE_NOISE_DECAY`] — so
/// noise is averaged and a change of the fraction beyond it (a contact shadow's edge) is kept.
/// The GPU's iterations ([`GpuDenoise::sigma`]) and the CPU twin's take this value.
#[must_use]
pub fn denoise_sigma(rays: u32, iteration: u32) -> f32 {
    2.0 * std::f32::consts::SQRT_2 * 0.5 / (rays.max(1) as f32).sqrt() * DENOISE_NOISE_DECAY.powi(iteration as i32)
}

/// One à-trous iteration's parameters. WGSL twin: `Denoise` in `shaders/denoise.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GpuDenoise {
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Shadow slots.
    pub slots: u32,
    /// Pixels between the taps (2^iteration).
    pub step: u32,
    /// The visible fractions' edge-stopping scale of this iteration ([`denoise_sigma`]).
    pub sigma: f32,
    /// Padding to 16 bytes.
    pub _pad: [u32; 3],
}

/// Depth of an obvhs BVH2 (1 for a lone leaf, 0 for an empty tree).
fn depth(nodes: &[obvhs::bvh2::node::Bvh2Node]) -> usize {
    if nodes.is_empty() {
        return 0;
    }
    let mut deepest = 0;
    let mut stack = vec![(0usize, 1usize)];
    while let Some((i, d)) = stack.pop() {
        deepest = deepest.max(d);
        let n = &nodes[i];
        if n.prim_count == 0 {
            let c = n.first_index as usize;
            stack.push((c, d + 1));
            stack.push((c + 1, d + 1));
        }
    }
    deepest
}
