//! ltc's WGSL: the shading functions (the `ltc_` twins of ltc-core's evaluation, same names
//! minus the prefix, same order of operations) and the declarations of the resources they read,
//! generated for the group and first binding the caller chooses.
//!
//! This crate has no dependencies — no wgpu, no naga — so an engine on any wgpu/naga version
//! can use ltc's shaders with ltc-core's tables: by plain string composition ([`ltc_source`],
//! [`light_texture_source`]) or as a naga_oil module ([`naga_oil_module`], the composer Bevy
//! uses). [`TABLE_BINDINGS`] and [`LIGHT_TEXTURE_BINDINGS`] are the one place that knows which
//! resources the functions bind and in which order; ltc-render builds its bind group layouts
//! from them.
//!
//! # Composing
//!
//! ```
//! use ltc_wgsl::{Slot, ltc_source};
//!
//! // The engine keeps groups 0 (view) and 1 (mesh) for itself; ltc's tables go in group 2.
//! let tables = Slot::new(2, 0);
//! let shader = format!(
//!     "{}\n{}",
//!     ltc_source(tables),
//!     r"
//! @fragment fn fs(@location(0) p: vec3f, @location(1) n: vec3f) -> @location(0) vec4f {
//!     let prep = ltc_prepare(p, n, vec3f(0.0, 0.0, 1.0), 0.4, false);
//!     return vec4f(prep.norm, prep.fresnel, prep.diff_norm, 1.0);
//! }"
//! );
//! assert!(shader.contains("@group(2) @binding(0) var ltc_ggx_inv: texture_2d<f32>;"));
//! assert_eq!(tables.binding_of(&ltc_wgsl::TABLE_BINDINGS, "ltc_lut_sampler"), Some(4));
//! ```
//!
//! # What the caller binds
//!
//! * The tables ([`TABLE_BINDINGS`]): ltc-core's [`LtcTable`] planes as `N × N` RGBA float
//!   textures (`inv` = the packed inverse matrix, `mag` = norm, Fresnel, 0, sphere factor; u =
//!   roughness, v = √(1 − cos θ)), and a linear, clamp-to-edge sampler. Without a Disney-diffuse
//!   table, bind the GGX planes twice and pass `disney = false`.
//! * Lights: `LtcLight` values (320 bytes each, layout in `wgsl/ltc.wgsl`), from any buffer the
//!   caller declares — the functions take the light by value.
//! * Textured lights ([`LIGHT_TEXTURE_BINDINGS`], only with [`light_texture_source`]): the
//!   prefiltered pyramids ltc-render's prefilter writes, as a storage buffer (the exact
//!   bilinear) and as an atlas texture with a bilinear sampler (the sampler path; the
//!   `sampler_path` argument of the textured functions, `LTC_PATH_TEXTURE_SAMPLER` of
//!   `ltc_shade_stored_light`, picks one).
//!
//! [`LtcTable`]: https://docs.rs/ltc-core/latest/ltc_core/struct.LtcTable.html

/// `wgsl/ltc.wgsl` as written: the LTC library without binding declarations (compose it with
/// [`ltc_source`], which adds them).
pub const LTC_WGSL: &str = include_str!("../wgsl/ltc.wgsl");

/// `wgsl/light_texture.wgsl` as written: the textured-light library (pyramid fetch, trilinear
/// sampling, textured shading) without binding declarations; it needs [`LTC_WGSL`] too.
pub const LIGHT_TEXTURE_WGSL: &str = include_str!("../wgsl/light_texture.wgsl");

/// `wgsl/lighting.wgsl` as written: [`ltc_shade_lights`](LIGHTING_WGSL) over a layer's light
/// buffer; it needs [`LTC_WGSL`] and [`LIGHT_TEXTURE_WGSL`] (compose with [`lighting_source`]).
pub const LIGHTING_WGSL: &str = include_str!("../wgsl/lighting.wgsl");
/// `shapes.wgsl`: disk (ellipse), sphere, line and tube lights (Heitz & Hill 2017), the twins of
/// ltc-core's `shapes` module; composed with [`LTC_WGSL`] and [`LIGHTING_WGSL`] (its `LTC_PATH_*`
/// bits select the kinds compiled in). It keeps its outlines in registers and needs no polygon
/// buffers.
pub const SHAPES_WGSL: &str = include_str!("../wgsl/shapes.wgsl");

/// `shadow.wgsl`: area-light shadows by the ratio estimator (Heitz, Hill & McGuire 2018) for
/// polygon lights, convex or not, `ltc_shadow_ratio(prepared, light, count, origin, seed, samples,
/// strategies)` — the twin of ltc-core's `shadow::shadow_ratio`, drawing the same numbers
/// (`ltc_pcg4d`); `strategies` is `ltc_shadow_strategies(material)`, which leaves out the diffuse
/// lobe's samples for a metal as the twin does — and for disk, sphere, line and tube lights,
/// `ltc_shape_shadow_estimate(prepared, params, two_sided, origin, seed, samples, strategies)`
/// with `ltc_shadow_finish` (twin of `shape_shadow_sums`;
/// `ltc_stored_shape_params` of lighting.wgsl reads a stored light's parameters).
/// Compose it after [`lighting_source`] (or [`LTC_WGSL`]); the including shader defines the
/// light's vertices, `fn ltc_shadow_vertex(light: u32, k: u32) -> vec3f`, its triangles
/// (`fn ltc_shadow_triangles(light: u32, count: u32) -> u32` and `fn ltc_shadow_triangle(light:
/// u32, k: u32, count: u32) -> vec3u`: for a convex light `count − 2` and `ltc_fan_triangle(k,
/// count)`, for a concave one `ltc_core::ground_truth::polygon_triangles`), and the visibility
/// query it calls,
/// `fn ltc_shadow_visible(origin: vec3f, direction: vec3f, t_max: f32) -> bool` (its own BVH,
/// ray query or depth-buffer march): the estimator binds nothing.
pub const SHADOW_WGSL: &str = include_str!("../wgsl/shadow.wgsl");

/// The kind of resource a binding holds, as the shaders declare it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Resource {
    /// `texture_2d<f32>`, sampled with a filtering sampler (filterable float).
    FilterableTexture2d,
    /// `sampler` (filtering).
    FilteringSampler,
    /// `var<storage, read>` of the given WGSL type.
    ReadOnlyStorage(&'static str),
    /// `var<uniform>` of the given WGSL type.
    Uniform(&'static str),
}

impl Resource {
    /// The declaration's `var` and type: `var name: T;` or `var<storage, read> name: T;`.
    fn declare(self, name: &str) -> String {
        match self {
            Self::FilterableTexture2d => format!("var {name}: texture_2d<f32>;"),
            Self::FilteringSampler => format!("var {name}: sampler;"),
            Self::ReadOnlyStorage(ty) => format!("var<storage, read> {name}: {ty};"),
            Self::Uniform(ty) => format!("var<uniform> {name}: {ty};"),
        }
    }
}

/// One resource the shading functions read: its WGSL name, its kind, and what it holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Binding {
    /// The module-scope variable's name in WGSL.
    pub name: &'static str,
    /// What it is.
    pub resource: Resource,
    /// What it holds, for documentation.
    pub doc: &'static str,
}

/// The lookup tables [`LTC_WGSL`] samples, in binding order (relative to the slot's first
/// binding).
pub const TABLE_BINDINGS: [Binding; 5] = [
    Binding {
        name: "ltc_ggx_inv",
        resource: Resource::FilterableTexture2d,
        doc: "GGX table, packed inverse matrix (m00, m20, m02, m22)",
    },
    Binding {
        name: "ltc_ggx_mag",
        resource: Resource::FilterableTexture2d,
        doc: "GGX table, (norm, Fresnel, 0, sphere factor)",
    },
    Binding {
        name: "ltc_diffuse_inv",
        resource: Resource::FilterableTexture2d,
        doc: "Disney-diffuse table, packed inverse matrix (the GGX plane when unused)",
    },
    Binding {
        name: "ltc_diffuse_mag",
        resource: Resource::FilterableTexture2d,
        doc: "Disney-diffuse table, (norm, 0, 0, sphere factor) (the GGX plane when unused)",
    },
    Binding {
        name: "ltc_lut_sampler",
        resource: Resource::FilteringSampler,
        doc: "linear, clamp-to-edge sampler for the four planes",
    },
];

/// The prefiltered light-texture pyramids [`LIGHT_TEXTURE_WGSL`] reads, in binding order: each
/// level twice, as `vec4f` texels in a storage buffer (the exact bilinear, the conformance
/// reference) and as a region of one float texture, the atlas, sampled by the hardware's filter
/// (the default path; `LTC_PATH_TEXTURE_SAMPLER`).
pub const LIGHT_TEXTURE_BINDINGS: [Binding; 4] = [
    Binding {
        name: "ltc_light_textures",
        resource: Resource::ReadOnlyStorage("array<LtcLightTexture>"),
        doc: "one LtcLightTexture (frame and level table, 256 bytes) per textured light",
    },
    Binding {
        name: "ltc_light_texels",
        resource: Resource::ReadOnlyStorage("array<vec4f>"),
        doc: "every pyramid's texels (rgb, w = coverage), levels at LtcLightTexture::levels[k].x",
    },
    Binding {
        name: "ltc_light_atlas",
        resource: Resource::FilterableTexture2d,
        doc: "the same texels in one RGBA float texture, level k of a light at LtcLightTexture::levels[k].w (computed from level 0's by ltc_atlas_level)",
    },
    Binding {
        name: "ltc_light_atlas_sampler",
        resource: Resource::FilteringSampler,
        doc: "linear (bilinear), clamp-to-edge, no mipmaps: the atlas's sampler",
    },
];

/// One group holding everything [`LIGHTING_WGSL`] reads, in binding order: the tables
/// (first + 0..=4), the light-texture pyramids (+ 5..=8), the lights (+ 9) and the layer's
/// parameters (+ 10). ltc-render's `LtcLighting` creates exactly this group.
pub const LIGHTING_BINDINGS: [Binding; 11] = [
    TABLE_BINDINGS[0],
    TABLE_BINDINGS[1],
    TABLE_BINDINGS[2],
    TABLE_BINDINGS[3],
    TABLE_BINDINGS[4],
    LIGHT_TEXTURE_BINDINGS[0],
    LIGHT_TEXTURE_BINDINGS[1],
    LIGHT_TEXTURE_BINDINGS[2],
    LIGHT_TEXTURE_BINDINGS[3],
    Binding {
        name: "ltc_lights",
        resource: Resource::ReadOnlyStorage("array<LtcLight>"),
        doc: "the layer's lights (LtcLight, 320 bytes each; the first ltc_lighting.light_count are shaded)",
    },
    Binding {
        name: "ltc_lighting",
        resource: Resource::Uniform("LtcLightingParams"),
        doc: "light count, horizon mode, edge mode, Disney diffuse",
    },
];

/// [`LIGHTING_BINDINGS`] for devices without storage buffers in their shaders (WebGL2 / GLES 3.0
/// class): the tables (first + 0..=4), the lights as a fixed-size uniform array (+ 5; its length
/// is the `max_lights` given to [`lighting_uniform_source`]) and the parameters (+ 6). No
/// light-texture pyramids: textured lights need storage buffers (and a compute prefilter).
pub const LIGHTING_UNIFORM_BINDINGS: [Binding; 7] = [
    TABLE_BINDINGS[0],
    TABLE_BINDINGS[1],
    TABLE_BINDINGS[2],
    TABLE_BINDINGS[3],
    TABLE_BINDINGS[4],
    Binding {
        name: "ltc_lights",
        resource: Resource::Uniform("array<LtcLight, LTC_UNIFORM_LIGHTS>"),
        doc: "the layer's lights (LtcLight, 320 bytes each; at most LTC_UNIFORM_LIGHTS, the first ltc_lighting.light_count are shaded)",
    },
    LIGHTING_BINDINGS[10],
];

/// Size in bytes of one `LtcLight` (ltc-render's `GpuLight`).
pub const LIGHT_BYTES: usize = 320;

/// Where a set of bindings goes: a bind group and the binding number of its first entry (the
/// others follow consecutively).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Slot {
    /// `@group(…)`.
    pub group: u32,
    /// `@binding(…)` of the set's first entry.
    pub first_binding: u32,
}

impl Slot {
    /// Group `group`, starting at binding `first_binding`.
    #[must_use]
    pub const fn new(group: u32, first_binding: u32) -> Self {
        Self { group, first_binding }
    }

    /// The binding number of `name` in `set` placed at this slot.
    #[must_use]
    pub fn binding_of(&self, set: &[Binding], name: &str) -> Option<u32> {
        set.iter().position(|b| b.name == name).map(|i| self.first_binding + i as u32)
    }

    /// `(binding number, binding)` of every entry of `set` placed at this slot.
    pub fn bindings<'a>(&self, set: &'a [Binding]) -> impl Iterator<Item = (u32, &'a Binding)> + 'a {
        let first = self.first_binding;
        set.iter().enumerate().map(move |(i, b)| (first + i as u32, b))
    }
}

/// The WGSL declarations of `set` at `slot`, one per line, each with its doc as a comment.
#[must_use]
pub fn declarations(set: &[Binding], slot: Slot) -> String {
    let mut s = String::new();
    for (binding, b) in slot.bindings(set) {
        s.push_str(&format!(
            "// {}\n@group({}) @binding({binding}) {}\n",
            b.doc,
            slot.group,
            b.resource.declare(b.name)
        ));
    }
    s
}

/// The LTC library with its table bindings at `tables`: [`declarations`] of [`TABLE_BINDINGS`]
/// followed by [`LTC_WGSL`]. Append the caller's entry points (WGSL declarations may come in
/// any order).
#[must_use]
pub fn ltc_source(tables: Slot) -> String {
    format!("{}\n{LTC_WGSL}", declarations(&TABLE_BINDINGS, tables))
}

/// `ltc_light_atlas_bilinear(uv)`, the one function of [`LIGHT_TEXTURE_WGSL`] that touches the
/// atlas (its sampler path): given by the composing functions beside the bindings, so that a
/// device without the atlas ([`lighting_uniform_source`]) gets a stand-in instead.
const ATLAS_FETCH_WGSL: &str = "// The atlas's hardware bilinear at atlas uv `uv` (light_texture.wgsl's sampler path).
fn ltc_light_atlas_bilinear(uv: vec2f) -> vec3f {
    return textureSampleLevel(ltc_light_atlas, ltc_light_atlas_sampler, uv, 0.0).xyz;
}
";

/// The textured-light library with its pyramid bindings at `textures`: compose it after
/// [`ltc_source`].
#[must_use]
pub fn light_texture_source(textures: Slot) -> String {
    format!("{}{ATLAS_FETCH_WGSL}\n{LIGHT_TEXTURE_WGSL}", declarations(&LIGHT_TEXTURE_BINDINGS, textures))
}

/// Everything [`LIGHTING_BINDINGS`] needs, with its bindings in `group` from binding 0: the
/// declarations, `ltc_light_capacity()` (the light buffer's length), [`LTC_WGSL`],
/// [`LIGHT_TEXTURE_WGSL`] and [`LIGHTING_WGSL`]. An engine's fragment shader appended to it
/// calls `ltc_shade_lights(position, normal, view, material)`.
#[must_use]
pub fn lighting_source(group: u32) -> String {
    let prelude = format!(
        "{}{ATLAS_FETCH_WGSL}fn ltc_light_capacity() -> u32 {{\n    return arrayLength(&ltc_lights);\n}}\n",
        declarations(&LIGHTING_BINDINGS, Slot::new(group, 0))
    );
    format!("{prelude}\n{LTC_WGSL}\n{LIGHT_TEXTURE_WGSL}\n{SHAPES_WGSL}\n{LIGHTING_WGSL}")
}

/// [`lighting_source`] for devices without storage buffers ([`LIGHTING_UNIFORM_BINDINGS`]): the
/// lights are a uniform array of `max_lights` (`LTC_UNIFORM_LIGHTS`; at most the device's
/// uniform binding size / [`LIGHT_BYTES`]), and the light-texture pyramids are empty private
/// arrays, so the textured path compiles and a light flagged textured must not occur (the
/// layer refuses textured lights there). Same functions, same results.
#[must_use]
pub fn lighting_uniform_source(group: u32, max_lights: u32) -> String {
    let prelude = format!(
        "const LTC_UNIFORM_LIGHTS: u32 = {max_lights}u;\n{}\
         // No pyramids without storage buffers: textured lights cannot occur.\n\
         var<private> ltc_light_textures: array<LtcLightTexture, 1>;\n\
         var<private> ltc_light_texels: array<vec4f, 1>;\n\
         fn ltc_light_atlas_bilinear(uv: vec2f) -> vec3f {{\n    return vec3f(0.0);\n}}\n\
         fn ltc_light_capacity() -> u32 {{\n    return LTC_UNIFORM_LIGHTS;\n}}\n",
        declarations(&LIGHTING_UNIFORM_BINDINGS, Slot::new(group, 0))
    );
    format!("{prelude}\n{LTC_WGSL}\n{LIGHT_TEXTURE_WGSL}\n{SHAPES_WGSL}\n{LIGHTING_WGSL}")
}

/// The import path of [`naga_oil_module`] and [`naga_oil_lighting_module`].
pub const NAGA_OIL_IMPORT_PATH: &str = "ltc::lighting";

/// [`ltc_source`] (and, with `textures`, [`light_texture_source`]) as a naga_oil composable
/// module: `#define_import_path ltc::lighting`, imported with e.g.
/// `#import ltc::lighting::{ltc_prepare, ltc_shade_light, LtcLight, LtcMaterial}`.
#[must_use]
pub fn naga_oil_module(tables: Slot, textures: Option<Slot>) -> String {
    let mut s = format!("#define_import_path {NAGA_OIL_IMPORT_PATH}\n\n{}", ltc_source(tables));
    if let Some(t) = textures {
        s.push('\n');
        s.push_str(&light_texture_source(t));
    }
    s
}

/// [`lighting_source`] as a naga_oil composable module (`#define_import_path ltc::lighting`):
/// an engine imports e.g. `ltc::lighting::{ltc_shade_lights, LtcMaterial}`.
#[must_use]
pub fn naga_oil_lighting_module(group: u32) -> String {
    format!("#define_import_path {NAGA_OIL_IMPORT_PATH}\n\n{}", lighting_source(group))
}

/// The vertex-count class of a scene's lights: the largest vertex count it covers `n`, and the
/// capacities `(⌈9n/4⌉, 3n/2)` of the shading polygon and of one clip's input.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Capacity {
    /// Largest light vertex count the class covers (4, 8 or 16).
    pub max_vertices: usize,
    /// `LTC_CAPACITY`: vertices of a twice-clipped polygon.
    pub capacity: usize,
    /// `LTC_ONCE_CAPACITY`: vertices of a once-clipped polygon.
    pub once_capacity: usize,
}

/// Largest vertex count of a light (ltc-core's `MAX_VERTICES`; `LTC_MAX_VERTICES` in WGSL).
pub const MAX_VERTICES: usize = 16;

impl Capacity {
    /// The smallest class holding lights of `max_vertices` vertices.
    #[must_use]
    pub const fn for_vertices(max_vertices: usize) -> Self {
        let n = if max_vertices <= 4 {
            4
        } else if max_vertices <= 8 {
            8
        } else {
            MAX_VERTICES
        };
        Self { max_vertices: n, capacity: (9 * n).div_ceil(4), once_capacity: 3 * n / 2 }
    }
}

/// The two lines of [`LTC_WGSL`] that [`with_capacity`] rewrites.
const CAPACITY_LINES: [&str; 2] = [
    "const LTC_CAPACITY: u32 = LTC_MAX_CLIPPED_VERTICES;",
    "const LTC_ONCE_CAPACITY: u32 = LTC_MAX_ONCE_CLIPPED_VERTICES;",
];

/// `source` (containing [`LTC_WGSL`]) specialized to lights of at most `max_vertices` vertices:
/// the function-local polygon arrays shrink to the class's [`Capacity`] — private arrays are the
/// main cost of the shader on CPU drivers (lavapipe: 2.8× faster at 9 than at 36). With 16 the
/// source is unchanged.
///
/// # Panics
/// If `source` does not contain `LTC_WGSL`'s capacity lines (a test guards them).
#[must_use]
pub fn with_capacity(source: &str, max_vertices: usize) -> String {
    let c = Capacity::for_vertices(max_vertices);
    if c.max_vertices == MAX_VERTICES {
        return source.to_owned();
    }
    assert!(CAPACITY_LINES.iter().all(|l| source.contains(l)), "ltc.wgsl capacity lines changed");
    source
        .replace(CAPACITY_LINES[0], &format!("const LTC_CAPACITY: u32 = {}u;", c.capacity))
        .replace(CAPACITY_LINES[1], &format!("const LTC_ONCE_CAPACITY: u32 = {}u;", c.once_capacity))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn declarations_follow_the_slot() {
        let d = declarations(&TABLE_BINDINGS, Slot::new(3, 7));
        assert!(d.contains("@group(3) @binding(7) var ltc_ggx_inv: texture_2d<f32>;"), "{d}");
        assert!(d.contains("@group(3) @binding(11) var ltc_lut_sampler: sampler;"), "{d}");
        let t = declarations(&LIGHT_TEXTURE_BINDINGS, Slot::new(1, 5));
        assert!(t.contains("@group(1) @binding(6) var<storage, read> ltc_light_texels: array<vec4f>;"), "{t}");
        assert!(t.contains("@group(1) @binding(7) var ltc_light_atlas: texture_2d<f32>;"), "{t}");
        assert!(t.contains("@group(1) @binding(8) var ltc_light_atlas_sampler: sampler;"), "{t}");
        assert_eq!(d.matches("@group").count(), TABLE_BINDINGS.len());
    }

    #[test]
    fn the_libraries_declare_no_bindings_themselves() {
        // Every binding comes from the tables above, so a slot moves all of them.
        for src in [LTC_WGSL, LIGHT_TEXTURE_WGSL] {
            assert!(!src.contains("@group") && !src.contains("@binding"));
        }
        for b in TABLE_BINDINGS {
            assert!(LTC_WGSL.contains(b.name), "ltc.wgsl does not use {}", b.name);
        }
        // The atlas is touched only by ATLAS_FETCH_WGSL, which the composing functions add.
        assert!(!ATLAS_FETCH_WGSL.contains("@group") && !ATLAS_FETCH_WGSL.contains("@binding"));
        for b in LIGHT_TEXTURE_BINDINGS {
            let user = if b.name.starts_with("ltc_light_atlas") { ATLAS_FETCH_WGSL } else { LIGHT_TEXTURE_WGSL };
            assert!(user.contains(b.name), "light_texture.wgsl does not use {}", b.name);
        }
        assert!(LIGHT_TEXTURE_WGSL.contains("ltc_light_atlas_bilinear("));
        assert!(!LIGHTING_WGSL.contains("@group") && !LIGHTING_WGSL.contains("@binding"));
        for b in &LIGHTING_BINDINGS[9..] {
            assert!(LIGHTING_WGSL.contains(b.name), "lighting.wgsl does not use {}", b.name);
        }
    }

    #[test]
    fn capacity_classes() {
        assert_eq!(Capacity::for_vertices(3), Capacity { max_vertices: 4, capacity: 9, once_capacity: 6 });
        assert_eq!(Capacity::for_vertices(8), Capacity { max_vertices: 8, capacity: 18, once_capacity: 12 });
        assert_eq!(Capacity::for_vertices(9), Capacity { max_vertices: 16, capacity: 36, once_capacity: 24 });
        let src = with_capacity(LTC_WGSL, 4);
        assert!(src.contains("const LTC_CAPACITY: u32 = 9u;") && src.contains("const LTC_ONCE_CAPACITY: u32 = 6u;"));
        assert_eq!(with_capacity(LTC_WGSL, 16), LTC_WGSL);
    }
}
