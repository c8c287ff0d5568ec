//! The WGSL sources, their composition and the pipeline key that specializes them.
//!
//! The LTC library, the textured-light library and the per-light function `ltc_shade_stored_light`
//! live in `ltc-wgsl` (wgpu-free, with their binding declarations generated for a group);
//! ltc-render puts that group — the [`crate::LtcLighting`] layer's: tables, lights, light-texture
//! pyramids — at [`LIGHTING_GROUP`], and every shader it builds is
//! [`ltc_wgsl::lighting_source`]`(LIGHTING_GROUP)` followed by the stage file ([`compose`]), the
//! whole "composer"; the stages that shade or draw lights put [`FRAME_WGSL`] (the renderer's
//! frame uniform, declared once) in between ([`scene_source`], [`lights_source`],
//! [`cull_source`]). Features are switched by WGSL `override` constants
//! ([`PipelineKey::constants`]), so one source yields one specialized pipeline per key, and the
//! backend compiler removes what a key disables.

use bitflags::bitflags;
use ltc_core::{EdgeMode, HorizonMode};
pub use ltc_wgsl::Slot;

/// `ltc.wgsl` (from ltc-wgsl): the WGSL twin of ltc-core, without its table declarations.
pub const LTC_WGSL: &str = ltc_wgsl::LTC_WGSL;
/// The group of every ltc-render shader that holds the [`crate::LtcLighting`] layer's bindings
/// ([`ltc_wgsl::LIGHTING_BINDINGS`] from binding 0): group 0. An engine picks its own.
pub const LIGHTING_GROUP: u32 = 0;
/// `frame.wgsl`: the renderer's `Frame` uniform (group 1, binding 0), declared once for the
/// stages that use it.
pub const FRAME_WGSL: &str = include_str!("../shaders/frame.wgsl");
/// `scene.wgsl`: the forward shading pass (vertex + fragment).
pub const SCENE_WGSL: &str = include_str!("../shaders/scene.wgsl");
/// `lights.wgsl`: draws the light polygons.
pub const LIGHTS_WGSL: &str = include_str!("../shaders/lights.wgsl");
/// `cull.wgsl`: the tiled light-culling compute pass.
pub const CULL_WGSL: &str = include_str!("../shaders/cull.wgsl");
/// `shaders/bvh.wgsl`: the shadow rays' BVH traversal (`ltc_shadow_visible`, the visibility
/// query of ltc-wgsl's `shadow.wgsl`).
pub const BVH_WGSL: &str = include_str!("../shaders/bvh.wgsl");
/// `shaders/shadow_lights.wgsl`: the renderer's lights as `shadow.wgsl` estimates them (its
/// vertex accessor, which lights are shadowed, the estimate by light kind), composed with the
/// frame group's declarations for the forward and estimate passes.
pub const SHADOW_LIGHTS_WGSL: &str = include_str!("../shaders/shadow_lights.wgsl");
/// `shaders/shadow_estimate.wgsl`: denoised shadows' estimate pass (compute, from the G-buffer).
pub const SHADOW_ESTIMATE_WGSL: &str = include_str!("../shaders/shadow_estimate.wgsl");
/// `shaders/denoise.wgsl`: denoised shadows' à-trous iteration (compute; binds only its own group).
pub const DENOISE_WGSL: &str = include_str!("../shaders/denoise.wgsl");
/// `tonemap.wgsl`: exposure, tone mapping, sRGB encoding (standalone, not composed).
pub const TONEMAP_WGSL: &str = include_str!("../shaders/tonemap.wgsl");
/// `conformance.wgsl`: the conformance kernel (test support).
pub const CONFORMANCE_WGSL: &str = include_str!("../shaders/conformance.wgsl");
/// `prefilter.wgsl`: the light-texture prefilter (compute, standalone).
pub const PREFILTER_WGSL: &str = crate::light_texture::PREFILTER_WGSL;
/// `texture_conformance.wgsl`: the textured-light conformance kernel (test support).
pub const TEXTURE_CONFORMANCE_WGSL: &str = include_str!("../shaders/texture_conformance.wgsl");

/// How the lights and light lists reach the shaders.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LightStorage {
    /// Storage buffers of any length (every backend but WebGL2 / GLES 3.0).
    Storage,
    /// Fixed-size uniform arrays, for devices without storage buffers (WebGL2 / GLES 3.0
    /// class): at most `lights` area lights (`LTC_UNIFORM_LIGHTS`), `indices` per-draw
    /// light-list entries in all, `points` point lights; no textured lights, no tile lists.
    Uniform {
        /// Area lights.
        lights: u32,
        /// Per-draw light-list entries (a multiple of 4: the array is of `vec4u`).
        indices: u32,
        /// Point lights.
        points: u32,
    },
}

impl LightStorage {
    /// What a device with `limits` takes when its shaders need `storage_buffers` storage
    /// buffers per stage for [`Self::Storage`]: storage buffers where it has them, else uniform
    /// arrays sized by its uniform binding size (16 KiB on WebGL2: 51 lights, 4096 list
    /// entries, 256 point lights), `None` if not even one light fits.
    #[must_use]
    pub fn for_limits(limits: &wgpu::Limits, storage_buffers: u32) -> Option<Self> {
        if limits.max_storage_buffers_per_shader_stage >= storage_buffers {
            return Some(Self::Storage);
        }
        let size = limits.max_uniform_buffer_binding_size;
        let lights = (size / ltc_wgsl::LIGHT_BYTES as u64).min(256) as u32;
        let indices = 4 * (size / 16).min(1024) as u32;
        let points = (size / 32).min(256) as u32;
        (lights > 0 && limits.max_uniform_buffers_per_shader_stage >= 7).then_some(Self::Uniform {
            lights,
            indices,
            points,
        })
    }
}

/// [`FRAME_WGSL`] + `stage`.
fn with_frame(stage: &str) -> String {
    format!("{FRAME_WGSL}\n{stage}")
}

/// The frame group's light lists and point lights for `storage` (binding numbers from
/// [`crate::bindings::frame`]) and their accessors, `light_index(k)`, `tile_light(k)` and
/// `point_light(i)`, which `scene.wgsl` reads them through; and the shadow rays' visibility
/// query `ltc_shadow_visible` (the BVH traversal where there are storage buffers, else "nothing
/// occludes": shadows need storage buffers, and `Renderer::prepare_shadows` refuses them there).
fn frame_lists(storage: LightStorage) -> String {
    use crate::bindings::frame::{LIGHT_INDICES, POINT_LIGHTS, SHADOW_BVH, SHADOW_SUMS, TILE_LISTS};
    let visibility = match storage {
        LightStorage::Storage => format!(
            "// The scene's BVH for shadow rays and the shadow slots (ltc_render::gpu::pack_bvh).\n\
             @group(1) @binding({SHADOW_BVH}) var<storage, read> shadow_bvh: array<vec4f>;\n{BVH_WGSL}\n\
             // Denoised shadows' sums per pixel: the guide, then slot k at (k + 1)·pixels (denoise.wgsl).\n\
             @group(1) @binding({SHADOW_SUMS}) var<storage, read> shadow_sum_buffer: array<vec4f>;\n\
             fn shadow_sums(slot: u32, pixel: u32) -> vec4f {{\n\
             \x20   let pixels = u32(frame.viewport.x) * u32(frame.viewport.y);\n\
             \x20   return shadow_sum_buffer[(slot + 1u) * pixels + pixel];\n}}\n"
        ),
        LightStorage::Uniform { .. } => {
            "fn ltc_shadow_visible(o: vec3f, d: vec3f, t_max: f32) -> bool { return true; }\n\
             const LTC_NO_SHADOW_SLOT: u32 = 0xffffffffu;\n\
             fn shadow_slot(i: u32) -> u32 { return LTC_NO_SHADOW_SLOT; }\n\
             fn shadow_sums(slot: u32, pixel: u32) -> vec4f { return vec4f(0.0); }\n\
             fn ltc_shadow_triangles(light: u32, count: u32) -> u32 { return count - 2u; }\n\
             fn ltc_shadow_triangle(light: u32, k: u32, count: u32) -> vec3u { return ltc_fan_triangle(k, count); }\n"
                .to_owned()
        }
    };
    let lists = match storage {
        LightStorage::Storage => format!(
            "// Per-draw light lists (CPU culling), indexed by draw.light_offset.\n\
             @group(1) @binding({LIGHT_INDICES}) var<storage, read> light_indices: array<u32>;\n\
             // Per-tile light lists (GPU culling, cull.wgsl): tile t holds its count at t·(capacity+1), then the indices.\n\
             @group(1) @binding({TILE_LISTS}) var<storage, read> tile_lights: array<u32>;\n\
             @group(1) @binding({POINT_LIGHTS}) var<storage, read> point_lights: array<PointLight>;\n\
             fn light_index(k: u32) -> u32 {{ return light_indices[k]; }}\n\
             fn tile_light(k: u32) -> u32 {{ return tile_lights[k]; }}\n\
             fn point_light(i: u32) -> PointLight {{ return point_lights[i]; }}\n"
        ),
        LightStorage::Uniform { indices, points, .. } => format!(
            "// Per-draw light lists as a uniform array of vec4u (entry k at [k / 4][k % 4]: the same\n\
             // bytes as a packed u32 array); no tile lists without compute shaders.\n\
             @group(1) @binding({LIGHT_INDICES}) var<uniform> light_indices: array<vec4u, {}>;\n\
             @group(1) @binding({POINT_LIGHTS}) var<uniform> point_lights: array<PointLight, {points}>;\n\
             fn light_index(k: u32) -> u32 {{ return light_indices[k / 4u][k % 4u]; }}\n\
             fn tile_light(k: u32) -> u32 {{ return 0u; }}\n\
             fn point_light(i: u32) -> PointLight {{ return point_lights[i]; }}\n",
            indices / 4
        ),
    };
    format!("{lists}\n{visibility}\n{}\n{SHADOW_LIGHTS_WGSL}", ltc_wgsl::SHADOW_WGSL)
}

/// The composed forward-shading source for lights of at most `max_vertices` vertices: the
/// lighting source, `frame.wgsl`, the frame group's lists and `scene.wgsl`, with the polygon
/// buffers of that class.
#[must_use]
pub fn scene_source(max_vertices: usize) -> String {
    scene_source_for(max_vertices, LightStorage::Storage)
}

/// [`scene_source`] for `storage`.
#[must_use]
pub fn scene_source_for(max_vertices: usize, storage: LightStorage) -> String {
    let stage = format!("{}\n{SCENE_WGSL}", frame_lists(storage));
    ltc_wgsl::with_capacity(&compose_with(&with_frame(&stage), storage), max_vertices)
}

/// The composed light-polygon source: the lighting source, `frame.wgsl`, `lights.wgsl`.
#[must_use]
pub fn lights_source() -> String {
    lights_source_for(LightStorage::Storage)
}

/// [`lights_source`] for `storage`.
#[must_use]
pub fn lights_source_for(storage: LightStorage) -> String {
    compose_with(&with_frame(LIGHTS_WGSL), storage)
}

/// The composed shadow-estimate source: the lighting source, `frame.wgsl`, the frame group's
/// declarations (the BVH, the shadow slots, the estimator) and `shadow_estimate.wgsl`, with the
/// smallest polygon buffers (it reads the lights' vertices from storage).
#[must_use]
pub fn shadow_estimate_source() -> String {
    let stage = format!("{}\n{SHADOW_ESTIMATE_WGSL}", frame_lists(LightStorage::Storage));
    ltc_wgsl::with_capacity(&compose(&with_frame(&stage)), 4)
}

/// The composed tile-culling source: the lighting source, `frame.wgsl`, `cull.wgsl`.
#[must_use]
pub fn cull_source() -> String {
    compose(&with_frame(CULL_WGSL))
}

/// The composed textured-light conformance kernel.
#[must_use]
pub fn texture_conformance_source() -> String {
    compose(TEXTURE_CONFORMANCE_WGSL)
}

/// ltc-wgsl's lighting source with the layer's bindings in [`LIGHTING_GROUP`], then `stage`: the
/// composed source of a shader that uses it.
#[must_use]
pub fn compose(stage: &str) -> String {
    compose_with(stage, LightStorage::Storage)
}

/// [`compose`] with the lighting source of `storage` ([`ltc_wgsl::lighting_uniform_source`]
/// for [`LightStorage::Uniform`]).
#[must_use]
pub fn compose_with(stage: &str, storage: LightStorage) -> String {
    let lighting = match storage {
        LightStorage::Storage => ltc_wgsl::lighting_source(LIGHTING_GROUP),
        LightStorage::Uniform { lights, .. } => ltc_wgsl::lighting_uniform_source(LIGHTING_GROUP, lights),
    };
    format!("{lighting}\n{stage}")
}

/// Largest light vertex count a capacity class covers, and its `(LTC_CAPACITY,
/// LTC_ONCE_CAPACITY)` = `(⌈9n/4⌉, 3n/2)` ([`ltc_wgsl::Capacity`]).
#[must_use]
pub fn capacity_for(max_vertices: usize) -> (usize, usize, usize) {
    let c = ltc_wgsl::Capacity::for_vertices(max_vertices);
    (c.max_vertices, c.capacity, c.once_capacity)
}

/// [`compose`] specialized to lights of at most `max_vertices` vertices
/// ([`ltc_wgsl::with_capacity`]). With 16 this is [`compose`].
#[must_use]
pub fn compose_for(stage: &str, max_vertices: usize) -> String {
    ltc_wgsl::with_capacity(&compose(stage), max_vertices)
}

/// [`LightStorage`] on a WebGL2-class device (16 KiB uniform bindings).
pub const WEBGL2: LightStorage = LightStorage::Uniform { lights: 51, indices: 4096, points: 256 };

/// Every composed shader module of the renderer, by name (for validation and for building
/// pipelines; the kernel bench's, with the `testing` feature, is `kernel_bench::source`).
#[must_use]
pub fn all_sources() -> Vec<(&'static str, String)> {
    vec![
        ("scene", scene_source(16)),
        ("scene (≤ 4 vertices)", scene_source(4)),
        ("scene (≤ 8 vertices)", scene_source(8)),
        ("scene (uniform lights, WebGL2 class)", scene_source_for(16, WEBGL2)),
        ("lights", lights_source()),
        ("lights (uniform lights, WebGL2 class)", lights_source_for(WEBGL2)),
        ("cull", cull_source()),
        ("shadow estimate", shadow_estimate_source()),
        ("denoise", DENOISE_WGSL.to_owned()),
        ("conformance", compose(CONFORMANCE_WGSL)),
        ("texture conformance", texture_conformance_source()),
        ("prefilter", PREFILTER_WGSL.to_owned()),
        ("tonemap", TONEMAP_WGSL.to_owned()),
    ]
}

bitflags! {
    /// The shader features a scene needs; derived from the scene ([`PipelineKey::for_scene`])
    /// and the render settings. One specialized scene pipeline is built and cached per key.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
    pub struct PipelineKey: u32 {
        /// Some light is two-sided (else the back-face path is compiled out).
        const TWO_SIDED = 1 << 0;
        /// Some light is textured: the prefiltered-texture fetch of `light_texture.wgsl` is
        /// compiled in (else a textured light cannot occur and the path is removed).
        const TEXTURED = 1 << 1;
        /// Horizon handling by the horizon-clipped sphere (else exact polygon clipping).
        const HORIZON_SPHERE = 1 << 2;
        /// With `HORIZON_SPHERE`: the sphere through the table's sphere channel (the paper's
        /// shaders) instead of the analytic formula.
        const SPHERE_TABLE = 1 << 3;
        /// Light-count class "many" (≥ [`crate::TILED_LIGHT_THRESHOLD`]): per-tile light
        /// lists from the GPU culling pass; else per-draw lists culled on the CPU.
        const TILED = 1 << 4;
        /// The fast edge integral (`EdgeMode::Fast`); without it and [`Self::EXACT_EDGES`], the
        /// polynomial (`EdgeMode::Polynomial`, the default).
        const FAST_EDGES = 1 << 5;
        /// Disney diffuse through its LTC table (else Lambert).
        const DISNEY_DIFFUSE = 1 << 6;
        /// The scene has polygon lights.
        const AREA_LIGHTS = 1 << 7;
        /// The scene has point lights.
        const POINT_LIGHTS = 1 << 8;
        /// Some light has 5..=8 vertices (polygon buffers sized for 8, see [`compose_for`]).
        const VERTICES_8 = 1 << 9;
        /// Some light has 9..=16 vertices (full-size polygon buffers).
        const VERTICES_16 = 1 << 10;
        /// libm-style atan2 edges (`EdgeMode::Exact`, the reference).
        const EXACT_EDGES = 1 << 11;
        /// Some untextured light is a convex triangle or quad: the register-resident path
        /// (`ltc_shade_convex_quad`, fixed-size segment clipping) is compiled in.
        const CONVEX_QUADS = 1 << 12;
        /// Some light needs the general path (`ltc_shade_light`: more than 4 vertices, concave,
        /// or textured); the vertex-class bits size its buffers.
        const GENERAL_LIGHTS = 1 << 13;
        /// Some light is a disk or ellipse ([`crate::AreaLight::shape`]): the shape path's disk
        /// code (`ltc_shade_shape`, ltc-wgsl's `shapes.wgsl`) is compiled in. Each shape kind
        /// has its own bit: on a driver that runs every branch under a mask (lavapipe), a kind's
        /// code costs every shape light whether it takes it or not.
        const DISKS = 1 << 14;
        /// Some light is a sphere: its code in the shape path is compiled in.
        const SPHERES = 1 << 15;
        /// Some light is a line: its code in the shape path is compiled in.
        const LINES = 1 << 16;
        /// Some light is a tube: its code in the shape path is compiled in.
        const TUBES = 1 << 17;
        /// Some textured light is not a convex triangle or quad: the general path's textured
        /// variant (`ltc_shade_textured_light`) is compiled in (with [`Self::TEXTURED`]).
        const TEXTURED_GENERAL = 1 << 18;
        /// Area-light shadows ([`crate::RenderSettings::shadows`], a scene with polygon, shape
        /// or point lights and its BVH uploaded; polygons (convex or not) and shapes take the ratio
        /// estimator, point lights one ray): the ratio estimator (ltc-wgsl's `shadow.wgsl`)
        /// and the BVH traversal (`shaders/bvh.wgsl`) are compiled in.
        const SHADOWS = 1 << 19;
        /// With [`Self::SHADOWS`]: the shading pass takes the ratios from the sums of the
        /// estimate pass, denoised or accumulated ([`crate::Shadows::uses_estimate_pass`]),
        /// instead of estimating them itself.
        const SHADOWS_DENOISED = 1 << 20;
        /// With [`Self::TEXTURED`]: textured lights read their pyramids with the CPU's bilinear
        /// from storage ([`crate::LightTextureFetch::Exact`], the conformance reference)
        /// instead of through the light atlas's sampler (the default).
        const EXACT_LIGHT_TEXTURES = 1 << 21;
        /// With [`Self::DISKS`]: some disk is not a circle ([`ltc_core::shapes::Disk::is_circle`]):
        /// the identity lobe's cone of an ellipse is compiled in next to the circle's closed
        /// forms (without it, every disk takes those: on a driver that runs both sides of a
        /// branch under a mask, the cone's code would cost every circle).
        const ELLIPSES = 1 << 22;
        /// All four shape kinds.
        const SHAPES = Self::DISKS.bits() | Self::SPHERES.bits() | Self::LINES.bits() | Self::TUBES.bits();
    }
}

impl PipelineKey {
    /// The horizon mode this key compiles.
    #[must_use]
    pub fn horizon(self) -> HorizonMode {
        match (self.contains(Self::HORIZON_SPHERE), self.contains(Self::SPHERE_TABLE)) {
            (false, _) => HorizonMode::Clip,
            (true, false) => HorizonMode::Sphere,
            (true, true) => HorizonMode::SphereTable,
        }
    }

    /// The key bits for a horizon mode.
    #[must_use]
    pub fn from_horizon(h: HorizonMode) -> Self {
        match h {
            HorizonMode::Clip => Self::empty(),
            HorizonMode::Sphere => Self::HORIZON_SPHERE,
            HorizonMode::SphereTable => Self::HORIZON_SPHERE | Self::SPHERE_TABLE,
        }
    }

    /// The edge integral this key compiles.
    #[must_use]
    pub fn edge(self) -> EdgeMode {
        if self.contains(Self::FAST_EDGES) {
            EdgeMode::Fast
        } else if self.contains(Self::EXACT_EDGES) {
            EdgeMode::Exact
        } else {
            EdgeMode::Polynomial
        }
    }

    /// `LTC_EDGE`'s value: `ltc_core::EdgeMode`'s order (LTC_EDGE_* in ltc.wgsl).
    fn edge_mode(self) -> u8 {
        match self.edge() {
            EdgeMode::Polynomial => 0,
            EdgeMode::Exact => 1,
            EdgeMode::Fast => 2,
        }
    }

    /// The key bits for an edge mode.
    #[must_use]
    pub fn from_edge(e: EdgeMode) -> Self {
        match e {
            EdgeMode::Polynomial => Self::empty(),
            EdgeMode::Exact => Self::EXACT_EDGES,
            EdgeMode::Fast => Self::FAST_EDGES,
        }
    }

    /// The vertex-count class bits for a scene's largest light.
    #[must_use]
    pub fn from_max_vertices(n: usize) -> Self {
        match capacity_for(n).0 {
            4 => Self::empty(),
            8 => Self::VERTICES_8,
            _ => Self::VERTICES_16,
        }
    }

    /// The largest light vertex count this key's shader handles.
    #[must_use]
    pub fn max_vertices(self) -> usize {
        if self.contains(Self::VERTICES_16) {
            16
        } else if self.contains(Self::VERTICES_8) {
            8
        } else {
            4
        }
    }

    /// The WGSL override constants of `scene.wgsl` for this key and a debug view.
    #[must_use]
    pub fn constants(self, debug_view: u32) -> Vec<(&'static str, f64)> {
        let b = |f: Self| if self.contains(f) { 1.0 } else { 0.0 };
        let horizon = match self.horizon() {
            HorizonMode::Clip => 0.0,
            HorizonMode::Sphere => 1.0,
            HorizonMode::SphereTable => 2.0,
        };
        vec![
            ("LTC_HORIZON", horizon),
            ("LTC_EDGE", f64::from(self.edge_mode() as u32)),
            ("LTC_DISNEY", b(Self::DISNEY_DIFFUSE)),
            ("LTC_TWO_SIDED", b(Self::TWO_SIDED)),
            ("LTC_TEXTURED", b(Self::TEXTURED)),
            ("LTC_TEXTURED_GENERAL", b(Self::TEXTURED_GENERAL)),
            ("LTC_TEXTURE_SAMPLER", 1.0 - b(Self::EXACT_LIGHT_TEXTURES)),
            ("LTC_TILED", b(Self::TILED)),
            ("LTC_AREA_LIGHTS", b(Self::AREA_LIGHTS)),
            ("LTC_POINT_LIGHTS", b(Self::POINT_LIGHTS)),
            ("LTC_CONVEX_QUADS", b(Self::CONVEX_QUADS)),
            ("LTC_GENERAL_LIGHTS", b(Self::GENERAL_LIGHTS)),
            ("LTC_DISKS", b(Self::DISKS)),
            ("LTC_SPHERES", b(Self::SPHERES)),
            ("LTC_LINES", b(Self::LINES)),
            ("LTC_TUBES", b(Self::TUBES)),
            ("LTC_ELLIPSES", b(Self::ELLIPSES)),
            ("LTC_SHADOWS", b(Self::SHADOWS)),
            ("LTC_SHADOWS_DENOISED", b(Self::SHADOWS_DENOISED)),
            ("LTC_DEBUG_VIEW", f64::from(debug_view)),
        ]
    }

    /// Every meaningful key (the naga test validates each one).
    pub fn all_variants() -> impl Iterator<Item = Self> {
        // The vertex classes select the module (compose_for), not constants: validated per class.
        // Bits 0..9 cover the polynomial and fast edges; the libm edges (EXACT_EDGES) are added to
        // every key without FAST_EDGES.
        (0..(1u32 << 9))
            .map(Self::from_bits_truncate)
            .filter(|k| {
                // SPHERE_TABLE only refines HORIZON_SPHERE.
                !k.contains(Self::SPHERE_TABLE) || k.contains(Self::HORIZON_SPHERE)
            })
            .flat_map(|k| {
                let exact = (!k.contains(Self::FAST_EDGES)).then_some(k | Self::EXACT_EDGES);
                std::iter::once(k).chain(exact)
            })
            // With area lights: the convex-quad path, the general one, both, each shape kind
            // alone, or all shapes with both.
            .flat_map(|k| {
                let both = Self::CONVEX_QUADS | Self::GENERAL_LIGHTS;
                let classes = if k.contains(Self::AREA_LIGHTS) {
                    vec![
                        Self::CONVEX_QUADS,
                        Self::GENERAL_LIGHTS,
                        both,
                        Self::DISKS,
                        Self::SPHERES,
                        Self::LINES,
                        Self::TUBES,
                        both | Self::SHAPES | Self::ELLIPSES,
                        both | Self::TEXTURED_GENERAL,
                        both | Self::TEXTURED_GENERAL | Self::EXACT_LIGHT_TEXTURES,
                        Self::CONVEX_QUADS | Self::SHADOWS,
                        both | Self::SHAPES | Self::SHADOWS,
                        both | Self::SHADOWS | Self::SHADOWS_DENOISED,
                    ]
                } else {
                    vec![Self::empty()]
                };
                classes.into_iter().map(move |c| k | c)
            })
    }
}
