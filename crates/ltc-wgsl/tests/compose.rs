//! ltc-wgsl composed into someone else's shader: ltc's bindings in group 2 (groups 0 and 1 are
//! the engine's, as in Bevy), validated by the workspace's naga (30) and, as a module imported
//! through naga_oil 0.22 on naga 29 (Bevy 0.19's composer), by that naga.

use ltc_wgsl::{LIGHT_TEXTURE_BINDINGS, Slot, TABLE_BINDINGS};

const TABLES: Slot = Slot::new(2, 0);
const TEXTURES: Slot = Slot::new(2, 5);

/// An engine's fragment shader: its own view uniform (group 0) and light buffer (group 1), ltc's
/// functions for the shading. Uses plain and textured lights, the convex-quad path and the
/// general one, so every binding is reachable.
const ENGINE_FRAGMENT: &str = r"
struct View { position: vec4f, light_count: u32, _pad0: u32, _pad1: u32, _pad2: u32 }
@group(0) @binding(0) var<uniform> view: View;
@group(1) @binding(0) var<storage, read> engine_lights: array<LtcLight>;

@fragment
fn fs_main(@location(0) world: vec3f, @location(1) normal: vec3f) -> @location(0) vec4f {
    let n = normalize(normal);
    let v = normalize(view.position.xyz - world);
    let m = LtcMaterial(vec3f(0.8), 0.0, 0.4, 0.04);
    let prep = ltc_prepare(world, n, v, m.roughness, false);
    var color = vec3f(0.0);
    for (var i = 0u; i < min(view.light_count, arrayLength(&engine_lights)); i++) {
        let light = engine_lights[i];
        var s: LtcShaded;
        if ((light.flags & LTC_LIGHT_TEXTURED) != 0u) {
            s = ltc_shade_textured_light(prep, light, ltc_light_textures[light.texture], m, LTC_HORIZON_CLIP, LTC_EDGE_POLYNOMIAL, false, true, true);
        } else if ((light.flags & LTC_LIGHT_CONVEX_QUAD) != 0u) {
            let q = LtcQuad(array<vec3f, 4>(light.vertices[0].xyz, light.vertices[1].xyz, light.vertices[2].xyz, light.vertices[3].xyz));
            s = ltc_shade_convex_quad(prep, q, light.normal.xyz, light.radiance.xyz, false, m, LTC_HORIZON_CLIP, LTC_EDGE_POLYNOMIAL, false);
        } else {
            s = ltc_shade_light(prep, light, m, LTC_HORIZON_SPHERE_TABLE, LTC_EDGE_POLYNOMIAL, false, true);
        }
        color += s.specular + s.diffuse;
    }
    return vec4f(color, 1.0);
}
";

/// `(name, group, binding)` of every bound global variable (naga 30).
fn bindings(module: &naga::Module) -> Vec<(String, u32, u32)> {
    module
        .global_variables
        .iter()
        .filter_map(|(_, g)| g.binding.as_ref().map(|b| (g.name.clone().unwrap_or_default(), b.group, b.binding)))
        .collect()
}

/// `engine` (which imports ltc's module) composed by naga_oil 0.22 with `module` added; the
/// composer validates the result with naga 29's validator (`Composer::default()`).
fn naga_oil_compose(module: &str, engine: &str) -> naga29::Module {
    use naga_oil::compose::{ComposableModuleDescriptor, Composer, NagaModuleDescriptor, ShaderLanguage, ShaderType};
    let mut composer = Composer::default();
    let added = composer.add_composable_module(ComposableModuleDescriptor {
        source: module,
        file_path: "ltc_lighting.wgsl",
        language: ShaderLanguage::Wgsl,
        ..Default::default()
    });
    if let Err(e) = added {
        panic!("{}", e.emit_to_string(&composer));
    }
    composer
        .make_naga_module(NagaModuleDescriptor {
            source: engine,
            file_path: "engine.wgsl",
            shader_type: ShaderType::Wgsl,
            ..Default::default()
        })
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&composer)))
}

#[test]
fn composed_at_group_2_validates_with_naga_30() {
    let src =
        format!("{}\n{}\n{ENGINE_FRAGMENT}", ltc_wgsl::ltc_source(TABLES), ltc_wgsl::light_texture_source(TEXTURES));
    let module = naga::front::wgsl::parse_str(&src).unwrap_or_else(|e| panic!("{}", e.emit_to_string(&src)));
    naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::empty())
        .validate(&module)
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&src)));
    let b = bindings(&module);
    for (slot, set) in [(TABLES, &TABLE_BINDINGS[..]), (TEXTURES, &LIGHT_TEXTURE_BINDINGS[..])] {
        for (n, binding) in slot.bindings(set) {
            assert!(b.contains(&(binding.name.to_owned(), 2, n)), "{} not at (2, {n}): {b:?}", binding.name);
        }
    }
    // Nothing of ltc's in the engine's groups: only its own two variables are there.
    let engine: Vec<_> = b.iter().filter(|(_, g, _)| *g < 2).map(|(n, _, _)| n.as_str()).collect();
    assert_eq!(engine, ["view", "engine_lights"]);
}

#[test]
fn every_capacity_class_validates() {
    for n in [3, 4, 5, 8, 16] {
        let src = format!(
            "{}\n{ENGINE_FRAGMENT}",
            ltc_wgsl::with_capacity(
                &format!("{}\n{}", ltc_wgsl::ltc_source(TABLES), ltc_wgsl::light_texture_source(TEXTURES)),
                n
            )
        );
        let module = naga::front::wgsl::parse_str(&src).unwrap_or_else(|e| panic!("{n}: {}", e.emit_to_string(&src)));
        naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::empty())
            .validate(&module)
            .unwrap_or_else(|e| panic!("{n}: {}", e.emit_to_string(&src)));
    }
}

#[test]
fn imported_through_naga_oil_validates_with_naga_29() {
    let module_src = ltc_wgsl::naga_oil_module(TABLES, Some(TEXTURES));
    let engine = format!(
        "#import {}::{{ltc_prepare, ltc_shade_light, ltc_shade_convex_quad, ltc_shade_textured_light, ltc_light_textures, \
         LtcLight, LtcMaterial, LtcShaded, LtcQuad, LTC_LIGHT_TEXTURED, LTC_LIGHT_CONVEX_QUAD, LTC_HORIZON_CLIP, \
         LTC_HORIZON_SPHERE_TABLE, LTC_EDGE_POLYNOMIAL}}\n{ENGINE_FRAGMENT}",
        ltc_wgsl::NAGA_OIL_IMPORT_PATH
    );
    let module = naga_oil_compose(&module_src, &engine);
    // naga_oil mangles imported names; the bindings keep their numbers.
    let mut tables = 0;
    for (_, g) in module.global_variables.iter() {
        let Some(b) = &g.binding else { continue };
        let name = g.name.clone().unwrap_or_default();
        if let Some(i) = TABLE_BINDINGS.iter().position(|t| name.contains(t.name)) {
            assert_eq!((b.group, b.binding), (2, i as u32), "{name}");
            tables += 1;
        } else if let Some((i, _)) = LIGHT_TEXTURE_BINDINGS
            .iter()
            .enumerate()
            .filter(|(_, t)| name.contains(t.name))
            .max_by_key(|(_, t)| t.name.len())
        {
            // The longest name contained: ltc_light_atlas_sampler also contains ltc_light_atlas.
            assert_eq!((b.group, b.binding), (2, 5 + i as u32), "{name}");
        } else {
            assert!(b.group < 2, "{name} at group {}", b.group);
        }
    }
    assert_eq!(tables, TABLE_BINDINGS.len(), "the tables are bound in the composed module");
}

#[test]
fn constants_match_ltc_core() {
    assert_eq!(ltc_wgsl::MAX_VERTICES, ltc_core::MAX_VERTICES);
    let c = ltc_wgsl::Capacity::for_vertices(16);
    assert_eq!((c.capacity, c.once_capacity), (ltc_core::MAX_CLIPPED_VERTICES, ltc_core::MAX_ONCE_CLIPPED_VERTICES));
}

/// An engine's fragment shader on the layer: ltc's whole group at 2, ltc_shade_lights in a few
/// lines.
const LAYER_FRAGMENT: &str = r"
struct View { position: vec4f }
@group(0) @binding(0) var<uniform> view: View;

@fragment
fn fs_main(@location(0) world: vec3f, @location(1) normal: vec3f) -> @location(0) vec4f {
    let n = normalize(normal);
    let s = ltc_shade_lights(world, n, normalize(view.position.xyz - world), LtcMaterial(vec3f(0.8), 0.0, 0.4, 0.04));
    return vec4f(s.specular + s.diffuse, 1.0);
}
";

#[test]
fn the_lighting_layer_validates_in_any_group_with_naga_30_and_29() {
    for group in [0, 2, 3] {
        let src = format!("{}\n{}", ltc_wgsl::lighting_source(group), LAYER_FRAGMENT.replace("@group(0)", "@group(7)"));
        let module = naga::front::wgsl::parse_str(&src).unwrap_or_else(|e| panic!("{}", e.emit_to_string(&src)));
        naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::empty())
            .validate(&module)
            .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&src)));
        let b = bindings(&module);
        for (i, binding) in ltc_wgsl::LIGHTING_BINDINGS.iter().enumerate() {
            assert!(
                b.contains(&(binding.name.to_owned(), group, i as u32)),
                "{} not at ({group}, {i}): {b:?}",
                binding.name
            );
        }
    }
    let engine =
        format!("#import {}::{{ltc_shade_lights, LtcMaterial}}\n{LAYER_FRAGMENT}", ltc_wgsl::NAGA_OIL_IMPORT_PATH);
    let module = naga_oil_compose(&ltc_wgsl::naga_oil_lighting_module(2), &engine);
    let bound: Vec<(u32, u32)> =
        module.global_variables.iter().filter_map(|(_, g)| g.binding.as_ref().map(|b| (b.group, b.binding))).collect();
    for i in 0..ltc_wgsl::LIGHTING_BINDINGS.len() as u32 {
        assert!(bound.contains(&(2, i)), "binding (2, {i}) missing after naga_oil: {bound:?}");
    }
}

/// The shadow estimator composes after the lighting source with the caller's visibility query
/// and vertex access (here: the layer's lights) and validates with naga 30.
#[test]
fn the_shadow_estimator_validates_with_a_callers_visibility_query() {
    let fragment = r"
fn ltc_shadow_visible(origin: vec3f, direction: vec3f, t_max: f32) -> bool {
    return dot(origin, direction) < t_max;
}

fn ltc_shadow_vertex(light: u32, k: u32) -> vec3f {
    return ltc_lights[light].vertices[k].xyz;
}

fn ltc_shadow_triangles(light: u32, count: u32) -> u32 {
    return count - 2u;
}

fn ltc_shadow_triangle(light: u32, k: u32, count: u32) -> vec3u {
    return ltc_fan_triangle(k, count);
}

@fragment
fn fs_main(@location(0) world: vec3f, @location(1) normal: vec3f) -> @location(0) vec4f {
    let p = ltc_prepare(world, normalize(normal), vec3f(0.0, 0.0, 1.0), 0.4, false);
    let seed = ltc_shadow_pixel_seed(7u, 0u, 1u);
    let m = LtcMaterial(vec3f(0.8), 0.0, 0.4, 0.04);
    let r = ltc_shadow_ratio(p, 0u, ltc_lights[0].count, world, seed, 16u, ltc_shadow_strategies(m));
    return vec4f(r.specular, r.diffuse, f32(r.rays), f32(r.blocked));
}
";
    let src = format!("{}\n{}\n{fragment}", ltc_wgsl::lighting_source(0), ltc_wgsl::SHADOW_WGSL);
    let module = naga::front::wgsl::parse_str(&src).unwrap_or_else(|e| panic!("{}", e.emit_to_string(&src)));
    naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::empty())
        .validate(&module)
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&src)));
}

/// The uniform flavour (WebGL2 / GLES 3.0 class: no storage buffers) validates with naga 30 in
/// any group, binds exactly `LIGHTING_UNIFORM_BINDINGS`, no storage buffer at all, and the GLSL
/// ES 3.0 writer (what wgpu's GL backend runs on WebGL2) accepts it.
#[test]
fn the_uniform_lighting_layer_validates_and_writes_glsl_es_300() {
    for group in [0, 2] {
        let src = format!(
            "{}\n{}",
            ltc_wgsl::lighting_uniform_source(group, 51),
            LAYER_FRAGMENT.replace("@group(0)", "@group(3)")
        );
        let module = naga::front::wgsl::parse_str(&src).unwrap_or_else(|e| panic!("{}", e.emit_to_string(&src)));
        let info = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::empty())
            .validate(&module)
            .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&src)));
        let b = bindings(&module);
        for (i, binding) in ltc_wgsl::LIGHTING_UNIFORM_BINDINGS.iter().enumerate() {
            assert!(b.contains(&(binding.name.to_owned(), group, i as u32)), "{} not at ({group}, {i})", binding.name);
        }
        assert!(
            !module.global_variables.iter().any(|(_, g)| matches!(g.space, naga::AddressSpace::Storage { .. })),
            "a storage buffer in the uniform flavour"
        );
        let entry =
            module.entry_points.iter().find(|e| e.stage == naga::ShaderStage::Fragment).expect("a fragment stage");
        let options = naga::back::glsl::Options {
            version: naga::back::glsl::Version::Embedded { version: 300, is_webgl: true },
            ..Default::default()
        };
        let pipeline = naga::back::glsl::PipelineOptions {
            shader_stage: naga::ShaderStage::Fragment,
            entry_point: entry.name.clone(),
            multiview: None,
        };
        let mut out = String::new();
        naga::back::glsl::Writer::new(
            &mut out,
            &module,
            &info,
            &options,
            &pipeline,
            naga::proc::BoundsCheckPolicies::default(),
        )
        .and_then(|mut w| w.write())
        .unwrap_or_else(|e| panic!("GLSL ES 3.00: {e}"));
        assert!(out.contains("uniform"), "no uniform block in the GLSL");
    }
}
