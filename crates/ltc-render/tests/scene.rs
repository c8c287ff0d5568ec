//! glTF loading and scene checks (no GPU needed).

use glam::Vec3;
use ltc_render::{Scene, SceneError};
use std::path::{Path, PathBuf};

fn assets() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenes")
}

fn tmp(name: &str, contents: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ltc-render-scene-tests-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, contents).unwrap();
    p
}

#[test]
fn classic_scene_loads_with_every_light_kind() {
    let s = Scene::load_gltf(&assets().join("classic.gltf")).unwrap();
    assert!(s.camera.is_some());
    let counts: Vec<usize> = s.lights.iter().map(|l| l.light.polygon.len()).collect();
    // rect, disk (a true disk), straddling rect from EXT_lights_area; triangle and pentagon from
    // emissive primitives.
    assert_eq!(s.lights.len(), 5, "{counts:?}");
    for n in [3, 4, 5] {
        assert!(counts.contains(&n), "no {n}-gon light in {counts:?}");
    }
    let disk = s.lights.iter().find(|l| l.name == "disk").unwrap();
    assert!(matches!(disk.shape, Some(ltc_core::Shape::Disk(_))), "{:?}", disk.shape);
    // As polygons (the octagon of the scene's first goldens) on request.
    let octagons = Scene::load_gltf_with(
        &assets().join("classic.gltf"),
        ltc_render::GltfOptions::disks_as_polygons(ltc_render::gltf_scene::DISK_SEGMENTS),
    )
    .unwrap();
    let disk = octagons.lights.iter().find(|l| l.name == "disk").unwrap();
    assert!(disk.shape.is_none() && disk.light.polygon.len() == ltc_render::gltf_scene::DISK_SEGMENTS);
    assert!(s.lights.iter().any(|l| l.light.two_sided), "the double-sided emissive triangle is two-sided");
    // The overhead rectangle emits downwards (EXT_lights_area: local −Z, node rotated).
    let overhead = s.lights.iter().find(|l| l.name == "overhead").unwrap();
    assert!(overhead.light.polygon.normal().y < -0.99);
    // The one through the floor straddles y = 0.
    let through = s.lights.iter().find(|l| l.name == "through the floor").unwrap();
    let ys: Vec<f32> = through.light.polygon.vertices().iter().map(|v| v.y).collect();
    assert!(ys.iter().any(|y| *y < 0.0) && ys.iter().any(|y| *y > 0.0), "{ys:?}");
    // Emissive lights take colour × strength and are not drawn twice.
    let tri = s.lights.iter().find(|l| l.light.polygon.len() == 3).unwrap();
    assert!((tri.light.radiance - Vec3::new(6.0, 2.7, 0.6)).length() < 1e-4);
    assert!(!tri.visible);
}

/// The showcase (`assets/scenes/default.gltf`) has what the README and the scene script say it
/// has: a floor whose roughness spans mirror-like to rough, a backdrop, quad, triangle, hexagon
/// and textured lights, one of them straddling the floor's horizon, one two-sided, and both
/// metallic and dielectric objects in view.
#[test]
fn showcase_scene_has_what_it_promises() {
    let s = Scene::load_gltf(&assets().join("default.gltf")).unwrap();
    let camera = s.camera.expect("the scene has a camera");
    let counts: Vec<usize> = s.lights.iter().map(|l| l.light.polygon.len()).collect();
    for n in [3, 4, 6] {
        assert!(counts.contains(&n), "no {n}-gon light in {counts:?}");
    }
    assert!(s.lights.iter().any(|l| l.light.two_sided), "a two-sided light");
    let textured: Vec<_> = s.lights.iter().filter(|l| l.texture.is_some()).collect();
    assert_eq!(textured.len(), 1, "the screen is the one textured light");
    assert_eq!(textured[0].light.polygon.len(), 4);
    // The floor is y = 0; some light reaches below it and above it.
    let straddles = s.lights.iter().any(|l| {
        let ys: Vec<f32> = l.light.polygon.vertices().iter().map(|v| v.y).collect();
        ys.iter().any(|y| *y < -0.05) && ys.iter().any(|y| *y > 0.05)
    });
    assert!(straddles, "no light straddles the floor's horizon");
    // The floor's roughness comes from its metallic-roughness texture (G, linear): from below
    // 0.05 to above 0.6 across it.
    let floor = s.materials.iter().find(|m| m.name.starts_with("floor")).expect("a floor material");
    let tex = &s.textures[floor.metallic_roughness_texture.expect("the floor's roughness is a texture")];
    let g: Vec<f32> = tex.rgba8.chunks_exact(4).map(|p| f32::from(p[1]) / 255.0 * floor.roughness).collect();
    let (lo, hi) = g.iter().fold((1.0f32, 0.0f32), |(lo, hi), r| (lo.min(*r), hi.max(*r)));
    assert!(lo < 0.05 && hi > 0.6, "floor roughness spans {lo}..{hi}");
    // Metallic and dielectric objects, and every light in front of the camera.
    let non_emissive = s.materials.iter().filter(|m| m.emissive == Vec3::ZERO);
    let (metals, dielectrics): (Vec<_>, Vec<_>) =
        non_emissive.partition(|m| m.metallic > 0.5 && m.metallic_roughness_texture.is_none());
    assert!(metals.len() >= 2 && dielectrics.len() >= 3, "{} metals, {} dielectrics", metals.len(), dielectrics.len());
    let forward = camera.world_from_camera.transform_vector3(-Vec3::Z);
    for l in &s.lights {
        let to = l.light.polygon.centroid() - camera.position();
        assert!(to.dot(forward) > 0.0, "{} is behind the camera", l.name);
    }
}

#[test]
fn broken_files_are_typed_errors_naming_the_file() {
    let missing = Path::new("/nonexistent/scene.gltf");
    match Scene::load_gltf(missing) {
        Err(e @ SceneError::Gltf { .. }) => assert!(e.to_string().contains("/nonexistent/scene.gltf"), "{e}"),
        other => panic!("{other:?}"),
    }
    let garbage = tmp("garbage.gltf", "{ this is not json");
    assert!(matches!(Scene::load_gltf(&garbage), Err(SceneError::Gltf { .. })));
    let no_buffer =
        tmp("nobuf.gltf", r#"{"asset":{"version":"2.0"},"buffers":[{"uri":"missing.bin","byteLength":12}]}"#);
    match Scene::load_gltf(&no_buffer) {
        Err(e @ SceneError::MissingBuffer { buffer: 0, .. }) => {
            assert!(e.to_string().contains("missing.bin"), "the message names the missing file: {e}");
        }
        other => panic!("{other:?}"),
    }
    std::fs::write(no_buffer.with_file_name("short.bin"), [0u8; 8]).unwrap();
    let short = tmp("short.gltf", r#"{"asset":{"version":"2.0"},"buffers":[{"uri":"short.bin","byteLength":12}]}"#);
    match Scene::load_gltf(&short) {
        Err(e @ SceneError::MissingBuffer { .. }) => assert!(e.to_string().contains("short.bin"), "{e}"),
        other => panic!("{other:?}"),
    }
    // A dangling POSITION accessor panicked inside gltf-json's validation (found by the fuzz).
    let dangling_position = tmp(
        "dangling_position.gltf",
        r#"{"asset":{"version":"2.0"},"meshes":[{"primitives":[{"attributes":{"POSITION":7}}]}]}"#,
    );
    match Scene::load_gltf(&dangling_position) {
        Err(e @ SceneError::Gltf { .. }) => assert!(e.to_string().contains("POSITION accessor 7"), "{e}"),
        other => panic!("{other:?}"),
    }
    // Float indices reached gltf's `unreachable!()` (found by the fuzz): a typed error now.
    let float_indices = tmp(
        "float_indices.gltf",
        r#"{"asset":{"version":"2.0"},
            "buffers":[{"byteLength":12,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAA"}],
            "bufferViews":[{"buffer":0,"byteLength":12}],
            "accessors":[{"bufferView":0,"componentType":5126,"count":1,"type":"VEC3","min":[0,0,0],"max":[0,0,0]},
                         {"bufferView":0,"componentType":5126,"count":3,"type":"SCALAR"}],
            "meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}]}"#,
    );
    match Scene::load_gltf(&float_indices) {
        Err(e @ SceneError::Invalid { .. }) => assert!(e.to_string().contains("indices accessor 1"), "{e}"),
        other => panic!("{other:?}"),
    }
    let sourceless = tmp("sourceless.gltf", r#"{"asset":{"version":"2.0"},"images":[{"name":"no uri"}]}"#);
    match Scene::load_gltf(&sourceless) {
        Err(e @ SceneError::Gltf { .. }) => assert!(e.to_string().contains("image 0"), "{e}"),
        other => panic!("{other:?}"),
    }
    let no_image = tmp("noimage.gltf", r#"{"asset":{"version":"2.0"},"images":[{"uri":"missing.png"}]}"#);
    match Scene::load_gltf(&no_image) {
        Err(SceneError::MissingTexture { image: 0, uri, .. }) => assert_eq!(uri, "missing.png"),
        other => panic!("{other:?}"),
    }
    let bad_light = tmp(
        "badlight.gltf",
        r#"{"asset":{"version":"2.0"},"extensions":{"EXT_lights_area":{"lights":[{"type":"hexagon"}]}},
            "scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"extensions":{"EXT_lights_area":{"light":0}}}]}"#,
    );
    match Scene::load_gltf(&bad_light) {
        Err(e @ SceneError::Invalid { .. }) => assert!(e.to_string().contains("hexagon"), "{e}"),
        other => panic!("{other:?}"),
    }
    let dangling = tmp(
        "dangling.gltf",
        r#"{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"extensions":{"EXT_lights_area":{"light":3}}}]}"#,
    );
    assert!(matches!(Scene::load_gltf(&dangling), Err(SceneError::Invalid { .. })));
}

#[test]
fn ext_lights_area_sizes_follow_the_draft() {
    // A 2 × 1 rect (size 1, aspect 2) scaled by 3 (max |scale|), and a disk of diameter 2.
    let p = tmp(
        "lights.gltf",
        r#"{"asset":{"version":"2.0"},"extensions":{"EXT_lights_area":{"lights":[
            {"type":"rect","size":1.0,"rect":{"aspect":2.0},"intensity":10,"color":[1,0.5,0.25]},
            {"type":"disk","size":2.0}]}},
            "scene":0,"scenes":[{"nodes":[0,1]}],
            "nodes":[{"scale":[3,-1,1],"extensions":{"EXT_lights_area":{"light":0}}},
                     {"translation":[0,5,0],"extensions":{"EXT_lights_area":{"light":1}}}]}"#,
    );
    let s = Scene::load_gltf(&p).unwrap();
    let rect = &s.lights.iter().find(|l| l.light.polygon.len() == 4).unwrap().light;
    assert!((rect.polygon.area() - 18.0).abs() < 1e-3, "{}", rect.polygon.area());
    assert!((rect.radiance - Vec3::new(10.0, 5.0, 2.5)).length() < 1e-5);
    assert!(rect.polygon.normal().z < -0.99, "emits towards −Z");
    let disk = s.lights.iter().find(|l| l.shape.is_some()).unwrap();
    let Some(ltc_core::Shape::Disk(d)) = disk.shape else { panic!("{:?}", disk.shape) };
    assert!((d.area() - std::f32::consts::PI).abs() < 1e-4, "a true disk of radius 1: {}", d.area());
    assert!(d.normal().z < -0.99, "emits towards −Z: {}", d.normal());
    assert!((d.center() - Vec3::new(0.0, 5.0, 0.0)).length() < 1e-6);
    assert_eq!(disk.light.radiance, Vec3::splat(1000.0), "default intensity 1000 nits");
    // Its outline bounds it and faces the same way.
    assert!(disk.light.polygon.normal().z < -0.99);
    // As an area-preserving n-gon with the option.
    let s = Scene::load_gltf_with(&p, ltc_render::GltfOptions::disks_as_polygons(8)).unwrap();
    let disk = &s.lights.iter().find(|l| l.light.polygon.len() == 8).unwrap().light;
    assert!(
        (disk.polygon.area() - std::f32::consts::PI).abs() < 1e-3,
        "area-preserving n-gon: {}",
        disk.polygon.area()
    );
    assert!(disk.polygon.normal().z < -0.99);
}

/// ltc's `sphere` and `tube` types of `EXT_lights_area` (beyond the draft's rect and disk).
#[test]
fn ext_lights_area_spheres_and_tubes() {
    let p = tmp(
        "shapes.gltf",
        r#"{"asset":{"version":"2.0"},"extensions":{"EXT_lights_area":{"lights":[
            {"type":"sphere","size":0.5,"intensity":2},
            {"type":"tube","size":2.0,"tube":{"radius":0.1}}]}},
            "scene":0,"scenes":[{"nodes":[0,1]}],
            "nodes":[{"translation":[1,2,3],"extensions":{"EXT_lights_area":{"light":0}}},
                     {"scale":[2,2,2],"extensions":{"EXT_lights_area":{"light":1}}}]}"#,
    );
    let s = Scene::load_gltf(&p).unwrap();
    let shapes: Vec<ltc_core::Shape> = s.lights.iter().filter_map(|l| l.shape).collect();
    let Some(&ltc_core::Shape::Sphere(sph)) = shapes.iter().find(|x| matches!(x, ltc_core::Shape::Sphere(_))) else {
        panic!("{shapes:?}")
    };
    assert!((sph.center() - Vec3::new(1.0, 2.0, 3.0)).length() < 1e-6 && (sph.radius() - 0.25).abs() < 1e-6);
    let Some(&ltc_core::Shape::Tube(t)) = shapes.iter().find(|x| matches!(x, ltc_core::Shape::Tube(_))) else {
        panic!("{shapes:?}")
    };
    let (a, b) = t.ends();
    // Length scale·size = 4 along local X, radius scale·0.1 = 0.2.
    assert!((a - Vec3::new(-2.0, 0.0, 0.0)).length() < 1e-5 && (b - Vec3::new(2.0, 0.0, 0.0)).length() < 1e-5);
    assert!((t.radius() - 0.2).abs() < 1e-6);
    assert!(s.lights.iter().all(|l| l.light.two_sided), "spheres and tubes emit all around");
}

#[test]
fn emissive_quad_becomes_one_polygon_light() {
    let mesh = ltc_render::Mesh {
        positions: vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y],
        normals: vec![Vec3::Z; 4],
        uvs: vec![glam::Vec2::ZERO; 4],
        tangents: None,
        indices: vec![0, 1, 2, 0, 2, 3],
    };
    let l = ltc_render::gltf_scene::emissive_lights(&mesh, glam::Mat4::IDENTITY, Vec3::ONE, false);
    assert_eq!(l.len(), 1);
    assert_eq!(l[0].polygon.len(), 4);
    assert!(l[0].polygon.normal().z > 0.99, "front = the triangles' front");
}

#[test]
fn textured_scene_fits_texture_frames_to_the_emissive_uvs() {
    use ltc_render::LightImage;
    let s = Scene::load_gltf(&assets().join("textured.gltf")).unwrap();
    let textured: Vec<_> = s.lights.iter().filter(|l| l.texture.is_some()).collect();
    assert_eq!(textured.len(), 2, "the screen (quad) and the rosette (hexagon)");
    assert_eq!(s.light_images.len(), 2);
    assert!(s.has_textured_lights());
    for l in &textured {
        let t = l.texture.unwrap();
        let im: &LightImage = &s.light_images[t.image];
        assert!(im.texels.iter().all(|c| c.is_finite() && c.min_element() >= 0.0));
        // The mesh's UVs are affine ((x + 1)/2, (1 − y)/2): vertex uv ∈ {0, ½ ± …, 1}; the quad's
        // corners land exactly on the uv square's corners.
        let uvs: Vec<glam::Vec2> = l.light.polygon.vertices().iter().map(|v| t.frame.uv(*v)).collect();
        for uv in &uvs {
            assert!(uv.min_element() > -1e-4 && uv.max_element() < 1.0 + 1e-4, "{} {uvs:?}", l.name);
        }
        if l.light.polygon.len() == 4 {
            let mut corners: Vec<(i32, i32)> =
                uvs.iter().map(|u| ((u.x * 1e3).round() as i32, (u.y * 1e3).round() as i32)).collect();
            corners.sort_unstable();
            assert_eq!(corners, vec![(0, 0), (0, 1000), (1000, 0), (1000, 1000)], "{uvs:?}");
            // v grows downwards on the screen (image row 0 at its top edge).
            let top = l.light.polygon.vertices().iter().zip(&uvs).max_by(|a, b| a.0.y.total_cmp(&b.0.y)).unwrap();
            assert!(top.1.y < 0.5, "{uvs:?}");
        }
    }
}

#[test]
fn light_textures_load_from_png_jpeg_exr_and_hdr() {
    use ltc_render::{HdrImage, Image, LightImage};
    let dir = std::env::temp_dir().join(format!("ltc-render-light-textures-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (w, h) = (6u32, 4u32);
    let rgba8: Vec<u8> = (0..w * h).flat_map(|i| [(i * 10) as u8, 128, 255 - (i * 10) as u8, 255]).collect();
    let png = dir.join("t.png");
    ltc_render::write_png(&png, &Image { width: w, height: h, rgba8: rgba8.clone() }).unwrap();
    let p = LightImage::load(&png).unwrap();
    assert_eq!((p.width, p.height), (w, h));
    // sRGB-decoded: 128/255 → 0.2158.
    assert!((p.texels[0].y - 0.2158).abs() < 1e-3, "{}", p.texels[0]);
    let hdr_px: Vec<[f32; 4]> = (0..w * h).map(|i| [i as f32 * 0.5, 2.0, 7.5, 1.0]).collect();
    let exr = dir.join("t.exr");
    ltc_render::write_exr(&exr, &HdrImage { width: w, height: h, rgba: hdr_px.clone() }).unwrap();
    let e = LightImage::load(&exr).unwrap();
    assert_eq!((e.width, e.height), (w, h));
    // Deterministic bytes: an image of several tiles (130 × 70: 3 × 2 of exr's 64² tiles),
    // written twice.
    let big: Vec<[f32; 4]> = (0..130 * 70).map(|i| [(i % 97) as f32 * 0.25, (i / 130) as f32, 1.0, 1.0]).collect();
    let (b1, b2) = (dir.join("b1.exr"), dir.join("b2.exr"));
    for b in [&b1, &b2] {
        ltc_render::write_exr(b, &HdrImage { width: 130, height: 70, rgba: big.clone() }).unwrap();
    }
    assert_eq!(std::fs::read(&b1).unwrap(), std::fs::read(&b2).unwrap(), "two writes of one image differ");
    let back = LightImage::load(&b1).unwrap();
    assert_eq!(back.texels[131], Vec3::new(34.0 * 0.25, 1.0, 1.0));
    assert!((e.texels[5] - Vec3::new(2.5, 2.0, 7.5)).abs().max_element() < 1e-2, "{}", e.texels[5]);
    let rgb: Vec<image::Rgb<f32>> = hdr_px.iter().map(|p| image::Rgb([p[0], p[1], p[2]])).collect();
    let hdr = dir.join("t.hdr");
    image::codecs::hdr::HdrEncoder::new(std::fs::File::create(&hdr).unwrap())
        .encode(&rgb, w as usize, h as usize)
        .unwrap();
    let r = LightImage::load(&hdr).unwrap();
    assert!((r.texels[5] - Vec3::new(2.5, 2.0, 7.5)).abs().max_element() < 0.1, "{}", r.texels[5]);
    let jpg = dir.join("t.jpg");
    let rgb8: Vec<u8> = rgba8.chunks_exact(4).flat_map(|c| [c[0], c[1], c[2]]).collect();
    image::save_buffer(&jpg, &rgb8, w, h, image::ExtendedColorType::Rgb8).unwrap();
    let j = LightImage::load(&jpg).unwrap();
    assert_eq!(j.texels.len(), (w * h) as usize);
    // Missing or undecodable: a typed error naming the file.
    for bad in [dir.join("missing.png"), tmp("garbage.exr", "not an exr"), tmp("garbage.png", "not a png")] {
        match LightImage::load(&bad) {
            Err(e @ SceneError::LightTexture { .. }) => {
                assert!(e.to_string().contains(&*bad.file_name().unwrap().to_string_lossy()), "{e}");
            }
            other => panic!("{}: expected SceneError::LightTexture, got {other:?}", bad.display()),
        }
    }
}

#[test]
fn textured_light_validation() {
    let mut s = Scene::new("t");
    s.add_rect_light(Vec3::Y, Vec3::X, Vec3::Z, Vec3::ONE, false).unwrap();
    s.lights[0] = s.lights[0].clone().with_texture(0);
    assert!(matches!(s.validate(), Err(SceneError::Invalid { .. })), "image index out of range");
    s.add_light_image(ltc_render::LightImage {
        width: 2,
        height: 1,
        texels: vec![Vec3::ONE, -Vec3::ONE],
        name: "neg".into(),
    });
    let e = s.validate().unwrap_err().to_string();
    assert!(e.contains("neg") && e.contains("negative"), "{e}");
}

/// Truncated and bit-flipped copies of the shipped scenes (document and buffer): each loads as a
/// typed error or as a scene that passes [`Scene::validate`] — never a panic. Seeded;
/// `LTC_FUZZ_GLTF=n` sets the number of mutations per scene (default 400; `LTC_FUZZ_GLTF=40000`:
/// 80 000 mutations, 0 panics, after what it found — three unchecked assumptions of the gltf
/// crate and a debug assertion of ours — became typed errors or handled cases in `gltf_scene.rs`).
#[test]
fn mutated_gltf_files_give_typed_errors_never_panics() {
    use ltc_core::rng::Pcg32;
    let n: usize = std::env::var("LTC_FUZZ_GLTF").ok().and_then(|v| v.parse().ok()).unwrap_or(400);
    let dir = std::env::temp_dir().join(format!("ltc-render-gltf-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for png in ["rosette.png", "roughness_gradient.png", "screen.png"] {
        std::fs::copy(assets().join(png), dir.join(png)).unwrap();
    }
    let mut rng = Pcg32::new(0x6c74_635f_676c_7466, 1);
    let (mut loaded, mut errors) = (0usize, 0usize);
    for name in ["default", "textured"] {
        let doc = std::fs::read(assets().join(format!("{name}.gltf"))).unwrap();
        let bin = std::fs::read(assets().join(format!("{name}.bin"))).unwrap();
        for k in 0..n {
            let (mut d, mut b) = (doc.clone(), bin.clone());
            // Alternate what is damaged: the JSON, the buffer, or both; truncate or flip bits.
            let target: &mut Vec<u8> = if k % 3 == 1 { &mut b } else { &mut d };
            if k % 4 == 0 {
                let at = (rng.next_u32() as usize) % target.len();
                target.truncate(at);
            } else {
                for _ in 0..1 + rng.next_u32() % 8 {
                    let at = (rng.next_u32() as usize) % target.len();
                    target[at] ^= 1 << (rng.next_u32() % 8);
                }
            }
            if k % 3 == 2 {
                let at = (rng.next_u32() as usize) % b.len();
                b[at] ^= 0x80;
            }
            std::fs::write(dir.join(format!("{name}.gltf")), &d).unwrap();
            std::fs::write(dir.join(format!("{name}.bin")), &b).unwrap();
            let path = dir.join(format!("{name}.gltf"));
            let result = std::panic::catch_unwind(|| Scene::load_gltf(&path));
            match result {
                Err(_) => panic!("{name} mutation {k}: load_gltf panicked"),
                Ok(Ok(scene)) => {
                    scene.validate().unwrap_or_else(|e| panic!("{name} mutation {k}: loaded but invalid: {e}"));
                    loaded += 1;
                }
                Ok(Err(_)) => errors += 1,
            }
        }
    }
    eprintln!("glTF fuzz: {} mutations, {loaded} loaded (valid), {errors} typed errors, 0 panics", 2 * n);
    // Most mutations of the JSON break it; bit flips in vertex data mostly load. Both must occur,
    // or the fuzz is not exercising both outcomes.
    assert!(loaded > 0 && errors > 0, "loaded {loaded}, errors {errors}");
    std::fs::remove_dir_all(&dir).ok();
}
