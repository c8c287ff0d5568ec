//! Validates every shader and every pipeline-key variant with naga (no GPU needed), and checks
//! the WGSL constants and struct layouts against the Rust side.

use ltc_render::conformance::{ConfCase, ConfResult, TexConfCase, TexConfResult};
use ltc_render::gpu::{GpuDraw, GpuFrame, GpuLight, GpuMaterial, GpuPointLight, GpuPost, GpuVertex};
use ltc_render::light_texture::{GpuLightTexture, GpuPrefilterStep};
use ltc_render::shaders::{self, PipelineKey};
use naga::valid::{Capabilities, ValidationFlags, Validator};
use std::mem::{offset_of, size_of};

fn parse(name: &str, src: &str) -> (naga::Module, naga::valid::ModuleInfo) {
    let module = naga::front::wgsl::parse_str(src).unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(src)));
    let info = Validator::new(ValidationFlags::all(), Capabilities::all())
        .validate(&module)
        .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(src)));
    (module, info)
}

fn specialize(name: &str, module: &naga::Module, info: &naga::valid::ModuleInfo, constants: &[(&str, f64)]) {
    let map: naga::back::PipelineConstants = constants.iter().map(|(k, v)| ((*k).to_owned(), *v)).collect();
    let (m, _) = naga::back::pipeline_constants::process_overrides(module, info, None, &map)
        .unwrap_or_else(|e| panic!("{name} {constants:?}: {e}"));
    let info = Validator::new(ValidationFlags::all(), Capabilities::all())
        .validate(&m)
        .unwrap_or_else(|e| panic!("{name} {constants:?}: {e:?}"));
    // Also generate SPIR-V (what wgpu's Vulkan backend does at pipeline creation), so backend
    // bugs show up here rather than on a GPU.
    let opts = naga::back::spv::Options::default();
    naga::back::spv::write_vec(&m, &info, &opts, None).unwrap_or_else(|e| panic!("{name} {constants:?}: SPIR-V: {e}"));
}

#[test]
fn every_shader_and_variant_validates() {
    let mut sources = shaders::all_sources();
    sources.push(("kernel bench", ltc_render::kernel_bench::source()));
    for (name, src) in &sources {
        let (module, info) = parse(name, src);
        match *name {
            n if n.starts_with("scene") => {
                let (mut n, mut textured) = (0, 0);
                for key in PipelineKey::all_variants() {
                    for debug in [0, 4] {
                        specialize(name, &module, &info, &key.constants(debug));
                        n += 1;
                        textured += usize::from(key.contains(PipelineKey::TEXTURED));
                    }
                }
                assert!(textured > 0 && textured < n, "the TEXTURED flag must be among the validated variants");
                eprintln!("{name}: {n} variants validated ({textured} textured)");
            }
            "kernel bench" => {
                for variant in 0..4 {
                    for edge in 0..3 {
                        for horizon in 0..3 {
                            let c = [
                                ("BENCH_VARIANT", f64::from(variant)),
                                ("BENCH_EDGE", f64::from(edge)),
                                ("BENCH_HORIZON", f64::from(horizon)),
                            ];
                            specialize(name, &module, &info, &c);
                        }
                    }
                }
            }
            "tonemap" => {
                for t in 0..3 {
                    for s in [0.0, 1.0] {
                        specialize(name, &module, &info, &[("TONEMAP", f64::from(t)), ("ENCODE_SRGB", s)]);
                    }
                }
            }
            _ => specialize(name, &module, &info, &[]),
        }
    }
}

fn find_struct<'a>(module: &'a naga::Module, name: &str) -> (naga::Handle<naga::Type>, &'a [naga::StructMember], u32) {
    for (h, ty) in module.types.iter() {
        if ty.name.as_deref() == Some(name)
            && let naga::TypeInner::Struct { members, span } = &ty.inner
        {
            return (h, members, *span);
        }
    }
    panic!("struct {name} not found");
}

fn check_layout(module: &naga::Module, wgsl: &str, rust_size: usize, rust_offsets: &[(&str, usize)]) {
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    let (h, members, span) = find_struct(module, wgsl);
    assert_eq!(layouter[h].size as usize, rust_size, "size of {wgsl}");
    assert_eq!(span as usize, rust_size, "span of {wgsl}");
    for (field, off) in rust_offsets {
        let m = members
            .iter()
            .find(|m| m.name.as_deref() == Some(*field))
            .unwrap_or_else(|| panic!("{wgsl}.{field} missing in WGSL"));
        assert_eq!(m.offset as usize, *off, "offset of {wgsl}.{field}");
    }
    assert_eq!(members.len(), rust_offsets.len(), "{wgsl}: member count differs from the Rust twin");
}

macro_rules! offsets {
    ($t:ty; $($f:ident),*) => { &[$((stringify!($f), offset_of!($t, $f))),*] };
}

#[test]
fn struct_layouts_match_rust() {
    let scene = naga::front::wgsl::parse_str(&shaders::scene_source(16)).unwrap();
    check_layout(
        &scene,
        "LtcLight",
        size_of::<GpuLight>(),
        offsets!(GpuLight; vertices, normal, radiance, bounds, count, flags, range, texture),
    );
    check_layout(
        &scene,
        "Frame",
        size_of::<GpuFrame>(),
        &[
            ("view_proj", offset_of!(GpuFrame, view_proj)),
            ("inv_view_proj", offset_of!(GpuFrame, inv_view_proj)),
            ("camera_position", offset_of!(GpuFrame, camera_position)),
            ("viewport", offset_of!(GpuFrame, viewport)),
            ("area_light_count", offset_of!(GpuFrame, area_light_count)),
            ("point_light_count", offset_of!(GpuFrame, point_light_count)),
            ("tile_size", offset_of!(GpuFrame, tile_size)),
            ("tiles_x", offset_of!(GpuFrame, tiles_x)),
            ("tiles_y", offset_of!(GpuFrame, tiles_y)),
            ("tile_capacity", offset_of!(GpuFrame, tile_capacity)),
            ("shadow_samples", offset_of!(GpuFrame, shadow_samples)),
            ("shadow_seed", offset_of!(GpuFrame, shadow_seed)),
            ("shadow_history", offset_of!(GpuFrame, shadow_history)),
        ],
    );
    check_layout(&scene, "PointLight", size_of::<GpuPointLight>(), offsets!(GpuPointLight; position, intensity));
    check_layout(
        &scene,
        "Material",
        size_of::<GpuMaterial>(),
        &[
            ("base_color", offset_of!(GpuMaterial, base_color)),
            ("emissive", offset_of!(GpuMaterial, emissive)),
            ("metallic", offset_of!(GpuMaterial, metallic)),
            ("roughness", offset_of!(GpuMaterial, roughness)),
            ("normal_scale", offset_of!(GpuMaterial, normal_scale)),
            ("dielectric_f0", offset_of!(GpuMaterial, dielectric_f0)),
            ("flags", offset_of!(GpuMaterial, flags)),
            ("_pad0", offset_of!(GpuMaterial, _pad)),
            ("_pad1", offset_of!(GpuMaterial, _pad) + 4),
            ("_pad2", offset_of!(GpuMaterial, _pad) + 8),
        ],
    );
    check_layout(
        &scene,
        "Draw",
        size_of::<GpuDraw>(),
        &[
            ("model", offset_of!(GpuDraw, model)),
            ("normal_matrix", offset_of!(GpuDraw, normal_matrix)),
            ("light_offset", offset_of!(GpuDraw, light_offset)),
            ("light_count", offset_of!(GpuDraw, light_count)),
            ("_pad0", offset_of!(GpuDraw, _pad)),
            ("_pad1", offset_of!(GpuDraw, _pad) + 4),
        ],
    );
    assert!(size_of::<GpuDraw>() as u64 <= ltc_render::gpu::DRAW_STRIDE);
    // The vertex layout is given to wgpu from the Rust struct; check the WGSL input types agree.
    assert_eq!(offset_of!(GpuVertex, normal), 12);
    assert_eq!(offset_of!(GpuVertex, uv), 24);
    assert_eq!(offset_of!(GpuVertex, tangent), 32);
    assert_eq!(size_of::<GpuVertex>(), 48);

    let denoise = naga::front::wgsl::parse_str(shaders::DENOISE_WGSL).unwrap();
    check_layout(
        &denoise,
        "Denoise",
        size_of::<ltc_render::gpu::GpuDenoise>(),
        &[
            ("width", offset_of!(ltc_render::gpu::GpuDenoise, width)),
            ("height", offset_of!(ltc_render::gpu::GpuDenoise, height)),
            ("slots", offset_of!(ltc_render::gpu::GpuDenoise, slots)),
            ("step", offset_of!(ltc_render::gpu::GpuDenoise, step)),
            ("sigma", offset_of!(ltc_render::gpu::GpuDenoise, sigma)),
            ("_pad0", offset_of!(ltc_render::gpu::GpuDenoise, _pad)),
            ("_pad1", offset_of!(ltc_render::gpu::GpuDenoise, _pad) + 4),
            ("_pad2", offset_of!(ltc_render::gpu::GpuDenoise, _pad) + 8),
        ],
    );

    let tonemap = naga::front::wgsl::parse_str(shaders::TONEMAP_WGSL).unwrap();
    check_layout(
        &tonemap,
        "Post",
        size_of::<GpuPost>(),
        &[
            ("exposure", offset_of!(GpuPost, exposure)),
            ("_pad0", offset_of!(GpuPost, _pad)),
            ("_pad1", offset_of!(GpuPost, _pad) + 4),
            ("_pad2", offset_of!(GpuPost, _pad) + 8),
        ],
    );
    check_layout(
        &scene,
        "LtcLightTexture",
        size_of::<GpuLightTexture>(),
        &[
            ("origin", offset_of!(GpuLightTexture, origin)),
            ("u_axis", offset_of!(GpuLightTexture, u_axis)),
            ("v_axis", offset_of!(GpuLightTexture, v_axis)),
            ("level_count", offset_of!(GpuLightTexture, level_count)),
            ("_pad", offset_of!(GpuLightTexture, _pad)),
            ("atlas_texel", offset_of!(GpuLightTexture, atlas_texel)),
            ("levels", offset_of!(GpuLightTexture, levels)),
        ],
    );
    let prefilter = naga::front::wgsl::parse_str(shaders::PREFILTER_WGSL).unwrap();
    check_layout(
        &prefilter,
        "Step",
        size_of::<GpuPrefilterStep>(),
        offsets!(GpuPrefilterStep; src, width, height, radius, dst, dst_width, dst_height, _pad0, weights, _pad1),
    );
    assert_eq!(size_of::<GpuPrefilterStep>() as u64, ltc_render::light_texture::STEP_STRIDE);
    let texconf = naga::front::wgsl::parse_str(&shaders::texture_conformance_source()).unwrap();
    check_layout(
        &texconf,
        "TexConfCase",
        size_of::<TexConfCase>(),
        offsets!(TexConfCase; local, inv_m, m, frame, sample, f, counts),
    );
    check_layout(
        &texconf,
        "TexConfResult",
        size_of::<TexConfResult>(),
        offsets!(TexConfResult; inverse, fetch, fetch_at, f_gpu, lod, sample, fetched, fetch_quad, sample_atlas),
    );
    let kb = naga::front::wgsl::parse_str(&ltc_render::kernel_bench::source()).unwrap();
    check_layout(
        &kb,
        "BenchCase",
        size_of::<ltc_render::kernel_bench::BenchCase>(),
        offsets!(ltc_render::kernel_bench::BenchCase; position, normal, view, base_color),
    );
    // Frame is declared once (frame.wgsl), composed into every stage that uses it.
    for stage in [shaders::SCENE_WGSL, shaders::LIGHTS_WGSL, shaders::CULL_WGSL] {
        assert!(!stage.contains("struct Frame"), "a stage redeclares Frame");
    }
    for src in [shaders::lights_source(), shaders::cull_source()] {
        assert_eq!(src.matches("struct Frame {").count(), 1);
        let m = naga::front::wgsl::parse_str(&src).unwrap();
        let (_, members, span) = find_struct(&m, "Frame");
        assert_eq!(span as usize, size_of::<GpuFrame>());
        assert_eq!(members.len(), 13);
    }

    let conf = naga::front::wgsl::parse_str(&shaders::compose(shaders::CONFORMANCE_WGSL)).unwrap();
    check_layout(
        &conf,
        "ConfCase",
        size_of::<ConfCase>(),
        offsets!(ConfCase; light, transformed, clipped, local, inv_m, frame, position, normal, view, f, base_color, params, counts, ellipse),
    );
    check_layout(
        &conf,
        "ConfResult",
        size_of::<ConfResult>(),
        offsets!(ConfResult; frame, facing, local, clip_count, clipped, ff_exact, ff_fast, ff_poly, ff_unclipped, sphere, integrate, specular, diffuse, specular_disney, diffuse_disney, specular_quad, diffuse_quad, specular_quad_disney, diffuse_quad_disney, ellipse_ff, ellipse_visible, circle_ff, specular_shape, diffuse_shape, specular_shape_disney, diffuse_shape_disney),
    );
}

fn constant(module: &naga::Module, name: &str) -> naga::Literal {
    let (_, c) =
        module.constants.iter().find(|(_, c)| c.name.as_deref() == Some(name)).unwrap_or_else(|| panic!("{name}"));
    match module.global_expressions[c.init] {
        naga::Expression::Literal(l) => l,
        ref e => panic!("{name} is not a literal: {e:?}"),
    }
}

#[test]
fn wgsl_constants_match_ltc_core() {
    let m = naga::front::wgsl::parse_str(&shaders::compose("")).unwrap();
    assert_eq!(constant(&m, "LTC_MAX_VERTICES"), naga::Literal::U32(ltc_core::MAX_VERTICES as u32));
    assert_eq!(constant(&m, "LTC_MAX_CLIPPED_VERTICES"), naga::Literal::U32(ltc_core::MAX_CLIPPED_VERTICES as u32));
    assert_eq!(
        constant(&m, "LTC_MAX_ONCE_CLIPPED_VERTICES"),
        naga::Literal::U32(ltc_core::MAX_ONCE_CLIPPED_VERTICES as u32)
    );
    assert_eq!(constant(&m, "LTC_INV_TWO_PI"), naga::Literal::F32(ltc_core::edge::INV_TWO_PI));
    assert_eq!(constant(&m, "LTC_PI"), naga::Literal::F32(std::f32::consts::PI));
    assert_eq!(constant(&m, "LTC_TAU"), naga::Literal::F32(std::f32::consts::TAU));
    assert_eq!(constant(&m, "LTC_FRAC_1_PI"), naga::Literal::F32(std::f32::consts::FRAC_1_PI));
    assert_eq!(constant(&m, "LTC_LIGHT_TWO_SIDED"), naga::Literal::U32(ltc_render::gpu::LIGHT_TWO_SIDED));
    assert_eq!(constant(&m, "LTC_LIGHT_TEXTURED"), naga::Literal::U32(ltc_render::gpu::LIGHT_TEXTURED));
    assert_eq!(constant(&m, "LTC_LIGHT_HIDDEN"), naga::Literal::U32(ltc_render::gpu::LIGHT_HIDDEN));
    assert_eq!(constant(&m, "LTC_LIGHT_CONVEX_QUAD"), naga::Literal::U32(ltc_render::gpu::LIGHT_CONVEX_QUAD));
    assert_eq!(constant(&m, "LTC_LIGHT_CONVEX"), naga::Literal::U32(ltc_render::gpu::LIGHT_CONVEX));
    // Shape lights (ltc_core::shapes; ltc_render::gpu::GpuLight::for_area's packing).
    {
        use ltc_render::gpu::{LIGHT_SHAPE_SHIFT, SHAPE_DISK, SHAPE_LINE, SHAPE_SLOT, SHAPE_SPHERE, SHAPE_TUBE};
        assert_eq!(constant(&m, "LTC_LIGHT_SHAPE_SHIFT"), naga::Literal::U32(LIGHT_SHAPE_SHIFT));
        assert_eq!(constant(&m, "LTC_SHAPE_DISK"), naga::Literal::U32(SHAPE_DISK));
        assert_eq!(constant(&m, "LTC_SHAPE_SPHERE"), naga::Literal::U32(SHAPE_SPHERE));
        assert_eq!(constant(&m, "LTC_SHAPE_LINE"), naga::Literal::U32(SHAPE_LINE));
        assert_eq!(constant(&m, "LTC_SHAPE_TUBE"), naga::Literal::U32(SHAPE_TUBE));
        assert_eq!(constant(&m, "LTC_SHAPE_SLOT"), naga::Literal::U32(SHAPE_SLOT as u32));
        assert_eq!(constant(&m, "LTC_CIRCLE_TOLERANCE"), naga::Literal::F32(ltc_core::shapes::CIRCLE_TOLERANCE));
        assert_eq!(constant(&m, "LTC_TUBE_ARC_POINTS"), naga::Literal::U32(ltc_core::shapes::TUBE_ARC_POINTS as u32));
        assert_eq!(
            constant(&m, "LTC_ELLIPSE_POLYGON_VERTICES"),
            naga::Literal::U32(ltc_core::shapes::ELLIPSE_POLYGON_VERTICES as u32)
        );
        // The kinds' path bits (lighting.wgsl), in the kinds' order.
        use ltc_render::gpu::{PATH_SHAPES, shape_path};
        for (name, kind) in [
            ("LTC_PATH_DISKS", SHAPE_DISK),
            ("LTC_PATH_SPHERES", SHAPE_SPHERE),
            ("LTC_PATH_LINES", SHAPE_LINE),
            ("LTC_PATH_TUBES", SHAPE_TUBE),
        ] {
            assert_eq!(constant(&m, name), naga::Literal::U32(shape_path(kind)), "{name}");
        }
        assert_eq!(constant(&m, "LTC_PATH_SHAPES"), naga::Literal::U32(PATH_SHAPES));
        let general = ltc_render::gpu::PATH_TEXTURED_GENERAL;
        assert_eq!(constant(&m, "LTC_PATH_TEXTURED_GENERAL"), naga::Literal::U32(general));
        let sampler = ltc_render::gpu::PATH_TEXTURE_SAMPLER;
        assert_eq!(constant(&m, "LTC_PATH_TEXTURE_SAMPLER"), naga::Literal::U32(sampler));
        let ellipses = ltc_render::gpu::PATH_ELLIPSES;
        assert_eq!(constant(&m, "LTC_PATH_ELLIPSES"), naga::Literal::U32(ellipses));
        assert_eq!(constant(&m, "LTC_PATHS_ALL"), naga::Literal::U32(PATH_SHAPES | general | sampler | ellipses | 15));
    }
    // The edge modes follow ltc_core::EdgeMode's order.
    assert_eq!(constant(&m, "LTC_EDGE_POLYNOMIAL"), naga::Literal::U32(0));
    assert_eq!(constant(&m, "LTC_EDGE_EXACT"), naga::Literal::U32(1));
    assert_eq!(constant(&m, "LTC_EDGE_FAST"), naga::Literal::U32(2));
    for (k, c) in ltc_core::edge::THETA_OVER_SIN.iter().enumerate() {
        assert_eq!(constant(&m, &format!("LTC_THETA_OVER_SIN_{k}")), naga::Literal::F32(*c), "coefficient {k}");
    }
    // The horizon modes follow ltc_core::HorizonMode's order.
    assert_eq!(constant(&m, "LTC_HORIZON_CLIP"), naga::Literal::U32(0));
    assert_eq!(constant(&m, "LTC_HORIZON_SPHERE"), naga::Literal::U32(1));
    assert_eq!(constant(&m, "LTC_HORIZON_SPHERE_TABLE"), naga::Literal::U32(2));
    // Textured lights (ltc_core::texture).
    assert_eq!(constant(&m, "LTC_LEVEL_GROWTH"), naga::Literal::F32(ltc_core::texture::LEVEL_GROWTH));
    assert_eq!(constant(&m, "LTC_LN_LEVEL_GROWTH"), naga::Literal::F32(ltc_core::texture::LEVEL_GROWTH.ln()));
    assert_eq!(constant(&m, "LTC_DEFAULT_FOOTPRINT"), naga::Literal::F32(ltc_core::texture::DEFAULT_FOOTPRINT));
    assert_eq!(constant(&m, "LTC_F32_MIN_POSITIVE"), naga::Literal::F32(f32::MIN_POSITIVE));
    let t = naga::front::wgsl::parse_str(&shaders::compose("")).unwrap();
    assert_eq!(
        constant(&t, "LTC_MAX_TEXTURE_LEVELS"),
        naga::Literal::U32(ltc_render::light_texture::MAX_LEVELS as u32)
    );
    let s = naga::front::wgsl::parse_str(&shaders::scene_source(16)).unwrap();
    // Shadows (ltc_core::shadow, ltc_render::bvh and gpu::pack_bvh).
    assert_eq!(constant(&s, "LTC_SHADOW_STREAM"), naga::Literal::U32(ltc_core::shadow::SHADOW_STREAM));
    assert_eq!(constant(&s, "LTC_SHADOW_RAY_SHRINK"), naga::Literal::F32(ltc_core::shadow::SHADOW_RAY_SHRINK));
    assert_eq!(
        constant(&s, "LTC_MIN_SPHERICAL_SOLID_ANGLE"),
        naga::Literal::F32(ltc_core::ground_truth::MIN_SPHERICAL_SOLID_ANGLE as f32)
    );
    assert_eq!(constant(&s, "LTC_BVH_T_MIN"), naga::Literal::F32(ltc_render::bvh::T_MIN));
    assert_eq!(constant(&s, "LTC_BVH_STACK"), naga::Literal::U32(ltc_render::gpu::BVH_MAX_DEPTH as u32));
    assert_eq!(constant(&s, "LTC_NO_SHADOW_SLOT"), naga::Literal::U32(ltc_render::gpu::NO_SHADOW_SLOT));
    // The denoiser and its CPU twin (cpu.rs's atrous).
    let d = naga::front::wgsl::parse_str(shaders::DENOISE_WGSL).unwrap();
    assert_eq!(constant(&d, "DENOISE_NORMAL_POWER"), naga::Literal::F32(ltc_render::cpu::DENOISE_NORMAL_POWER));
    assert_eq!(constant(&d, "DENOISE_DEPTH_SIGMA"), naga::Literal::F32(ltc_render::cpu::DENOISE_DEPTH_SIGMA));
    let (_, k) = d.constants.iter().find(|(_, c)| c.name.as_deref() == Some("DENOISE_KERNEL")).expect("DENOISE_KERNEL");
    let naga::Expression::Compose { ref components, .. } = d.global_expressions[k.init] else {
        panic!("DENOISE_KERNEL is not an array constructor")
    };
    let kernel: Vec<naga::Literal> = components
        .iter()
        .map(|&c| match d.global_expressions[c] {
            naga::Expression::Literal(l) => l,
            ref e => panic!("a DENOISE_KERNEL weight is not a literal: {e:?}"),
        })
        .collect();
    assert_eq!(kernel, ltc_render::cpu::DENOISE_KERNEL.map(naga::Literal::F32).to_vec());
    assert_eq!(constant(&s, "MATERIAL_NORMAL_MAP"), naga::Literal::U32(ltc_render::gpu::MATERIAL_NORMAL_MAP));
    assert_eq!(constant(&s, "MATERIAL_DOUBLE_SIDED"), naga::Literal::U32(ltc_render::gpu::MATERIAL_DOUBLE_SIDED));
}

#[test]
fn every_twin_function_exists() {
    // The names the style guide promises (ltc_ + the Rust name).
    let m = naga::front::wgsl::parse_str(&shaders::compose("")).unwrap();
    for f in [
        "ltc_clip_to_horizon",
        "ltc_edge_vector",
        "ltc_edge_vector_fast",
        "ltc_edge_vector_poly",
        "ltc_shade_convex_quad",
        "ltc_theta_over_sin",
        "ltc_form_factor_vector",
        "ltc_sphere_form_factor",
        "ltc_shading_frame",
        "ltc_integrate_light",
        "ltc_shade_light",
        "ltc_integrate",
        "ltc_local_polygon",
        "ltc_fetch_point",
        "ltc_fetch_point_at",
        "ltc_fetch_form_factor",
        "ltc_lod_for_sigma",
        "ltc_texture_frame_uv",
        "ltc_inverse",
        // Twins of ltc_core::shapes (shapes.wgsl).
        "ltc_ellipse_form_factor",
        "ltc_cone_root",
        "ltc_cone",
        "ltc_combine_lobes",
        "ltc_capsule_outline",
        "ltc_line_outline",
        "ltc_cap_arc",
        "ltc_ellipse_form_factor_z",
        "ltc_circle_form_factor_z",
        "ltc_is_circle",
        "ltc_lambert_ellipse",
        "ltc_ellipse_visible_polygon",
        "ltc_cone_axis",
        "ltc_cone_section",
        "ltc_circle_section",
        "ltc_visible_arc",
        "ltc_straddling_circle_lambert",
        "ltc_inverse_quadratic_integral",
        "ltc_horizon_normal",
        "ltc_third_angle_sin_cos",
        "ltc_sphere_circle",
        "ltc_ellipse_lobes",
        "ltc_visible_ellipse_lobes",
        "ltc_line_lobes",
        "ltc_tube_lobes",
        "ltc_shade_shape",
    ] {
        assert!(m.functions.iter().any(|(_, x)| x.name.as_deref() == Some(f)), "{f} missing from ltc.wgsl");
    }
    // Twins of ltc_core::shadow, ltc_core::rng, ground_truth's polygon sampler (shadow.wgsl) and
    // ltc_render::bvh (bvh.wgsl), in the forward pass.
    let s = naga::front::wgsl::parse_str(&shaders::scene_source(16)).unwrap();
    for f in [
        "ltc_pcg4d",
        "ltc_unit_float",
        "ltc_shadow_pixel_seed",
        "ltc_shadow_numbers",
        "ltc_concentric_disk",
        "ltc_cone_direction",
        "ltc_triangle_solid_angle",
        "ltc_sample_spherical_triangle",
        "ltc_shadow_ratio",
        "ltc_shadow_visible",
    ] {
        assert!(s.functions.iter().any(|(_, x)| x.name.as_deref() == Some(f)), "{f} missing from the scene shader");
    }
    // Twins of ltc_core::texture's sampling and shading in light_texture.wgsl.
    let t = naga::front::wgsl::parse_str(&shaders::compose("")).unwrap();
    for f in ["ltc_texture_bilinear", "ltc_texture_sample", "ltc_fetch_textured", "ltc_shade_textured_light"] {
        assert!(t.functions.iter().any(|(_, x)| x.name.as_deref() == Some(f)), "{f} missing from light_texture.wgsl");
    }
}

/// The layouts ltc-render creates for ltc-wgsl's bindings (`bindings::layout_entries`) match
/// what the composed shaders declare: same group and binding, same resource class.
#[test]
fn ltc_wgsl_bindings_match_the_rust_layouts() {
    use ltc_render::bindings::frame;
    use ltc_wgsl::{LIGHTING_BINDINGS, Slot};
    let module = naga::front::wgsl::parse_str(&shaders::scene_source(16)).unwrap();
    // The renderer's frame group: the numbers of `bindings::frame`.
    for (name, binding) in [
        ("frame", frame::FRAME),
        ("light_indices", frame::LIGHT_INDICES),
        ("tile_lights", frame::TILE_LISTS),
        ("point_lights", frame::POINT_LIGHTS),
        ("shadow_bvh", frame::SHADOW_BVH),
        ("shadow_sum_buffer", frame::SHADOW_SUMS),
    ] {
        let (_, g) = module.global_variables.iter().find(|(_, g)| g.name.as_deref() == Some(name)).expect(name);
        let rb = g.binding.as_ref().expect("bound");
        assert_eq!((rb.group, rb.binding), (1, binding), "{name}");
    }
    // The lighting layer's group, as LtcLighting creates it (group 0 in ltc-render).
    for (slot, set) in [(Slot::new(shaders::LIGHTING_GROUP, 0), &LIGHTING_BINDINGS[..])] {
        let entries = ltc_render::bindings::layout_entries(set, slot, wgpu::ShaderStages::FRAGMENT);
        assert_eq!(entries.len(), set.len());
        for (entry, b) in entries.iter().zip(set) {
            let (_, g) = module
                .global_variables
                .iter()
                .find(|(_, g)| g.name.as_deref() == Some(b.name))
                .unwrap_or_else(|| panic!("{} not declared", b.name));
            let rb = g.binding.as_ref().expect("bound");
            assert_eq!((rb.group, rb.binding), (slot.group, entry.binding), "{}", b.name);
            let ty = &module.types[g.ty].inner;
            let ok = match (entry.ty, ty) {
                (
                    wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true }, ..
                    },
                    naga::TypeInner::Image {
                        class: naga::ImageClass::Sampled { kind: naga::ScalarKind::Float, .. },
                        ..
                    },
                ) => true,
                (
                    wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    naga::TypeInner::Sampler { comparison: false },
                ) => true,
                (wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Storage { read_only: true }, .. }, _) => {
                    g.space == naga::AddressSpace::Storage { access: naga::StorageAccess::LOAD }
                }
                (wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Uniform, .. }, _) => {
                    g.space == naga::AddressSpace::Uniform
                }
                _ => false,
            };
            assert!(ok, "{}: layout {:?} vs WGSL {ty:?}", b.name, entry.ty);
        }
    }
}
