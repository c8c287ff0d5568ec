//! The shipped scenes are what their script writes, and the headless main job's dependency tree
//! holds no GUI crate.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// `target/<profile>/examples/<name>` of this test build.
fn example(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    exe.parent().and_then(Path::parent).expect("target/<profile>/deps").join("examples").join(name)
}

#[test]
fn assets_are_what_make_default_scene_writes() {
    let bin = example("make_default_scene");
    assert!(bin.exists(), "{} missing: `cargo test --workspace` builds the examples", bin.display());
    let tmp = std::env::temp_dir().join(format!("ltc-scenes-{}", std::process::id()));
    let out = Command::new(&bin).arg("--out").arg(&tmp).output().expect("spawn make_default_scene");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let mut written: Vec<_> = std::fs::read_dir(&tmp).unwrap().map(|e| e.unwrap().file_name()).collect();
    written.sort();
    // Every scene and every file it references, the showcase among them.
    for f in [
        "default.gltf",
        "default.bin",
        "shapes.gltf",
        "classic.gltf",
        "textured.gltf",
        "showcase_roughness.png",
        "screen.png",
    ] {
        assert!(written.iter().any(|w| w == f), "the script wrote no {f}: {written:?}");
    }
    for name in &written {
        let fresh = std::fs::read(tmp.join(name)).unwrap();
        let shipped = std::fs::read(root().join("assets/scenes").join(name))
            .unwrap_or_else(|e| panic!("assets/scenes/{}: {e}", name.to_string_lossy()));
        assert!(
            fresh == shipped,
            "assets/scenes/{} differs from what make_default_scene writes: run `cargo run -p ltc-examples --example make_default_scene`",
            name.to_string_lossy()
        );
    }
    std::fs::remove_dir_all(&tmp).ok();
}

/// The crates `cargo tree -e normal -p <package> [extra]` lists.
fn normal_tree_with(package: &str, extra: &[&str]) -> Vec<String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args(["tree", "--offline", "--locked", "-e", "normal", "--prefix", "none", "-p", package])
        .args(extra)
        .current_dir(root())
        .output()
        .expect("spawn cargo tree");
    assert!(out.status.success(), "cargo tree -p {package}: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.split_whitespace().next().map(str::to_owned))
        .collect()
}

fn normal_tree(package: &str) -> Vec<String> {
    normal_tree_with(package, &[])
}

const GUI: [&str; 8] = ["eframe", "egui", "egui-wgpu", "egui_plot", "egui_kittest", "winit", "zbus", "vello_cpu"];

#[test]
fn the_main_job_compiles_no_gui_crate() {
    let render = normal_tree("ltc-examples");
    assert!(render.iter().any(|c| c == "ltc-render") && render.iter().any(|c| c == "wgpu"), "{render:?}");
    let gui: Vec<_> = render.iter().filter(|c| GUI.contains(&c.as_str())).collect();
    assert!(gui.is_empty(), "the render example's dependency tree has GUI crates: {gui:?}");
    // The check sees GUI crates where they are: the demo's tree has them.
    let demo = normal_tree("ltc-demo");
    for c in ["eframe", "egui", "winit"] {
        assert!(demo.iter().any(|d| d == c), "ltc-demo's tree has no {c}?");
    }
}

/// An engine embedding ltc-render without its default features compiles no glTF loader, image
/// codec or rayon (`.ci/run` also checks that this configuration builds).
#[test]
fn ltc_render_without_default_features_is_wgpu_and_ltc_only() {
    let full = normal_tree("ltc-render");
    let lean = normal_tree_with("ltc-render", &["--no-default-features"]);
    for c in ["gltf", "image", "exr", "rayon"] {
        assert!(full.iter().any(|d| d == c), "the default ltc-render has no {c}?");
        assert!(!lean.iter().any(|d| d == c), "ltc-render without default features still pulls {c}");
    }
    for c in ["wgpu", "ltc-core", "ltc-wgsl"] {
        assert!(lean.iter().any(|d| d == c), "{c} missing: {lean:?}");
    }
}

/// The showcase casts visible soft shadows (issue: "spheres on the floor, an object under a large
/// light"): with shadows on, the floor just in front of each sphere — lit by the overhead light
/// above them and by the lights standing behind them, which the sphere hides from it — is at
/// least a third darker, while a pixel at the top of the backdrop, which nothing hides from any
/// light, keeps its unshadowed value. CPU fallback (the same estimator as the GPU), 160×90.
#[test]
fn the_showcase_casts_visible_soft_shadows() {
    use ltc_render::{RenderSettings, Scene, Shadows, cpu};
    let scene = Scene::load_gltf(&ltc_examples::default_scene_path()).unwrap();
    let camera = scene.camera.expect("the showcase has a camera");
    let (w, h) = (160u32, 90u32);
    let plain = RenderSettings::default();
    let shadowed = RenderSettings {
        shadows: Some(Shadows { samples_per_pixel: 16, denoise: 0, seed: 7, accumulate: 1 }),
        ..plain
    };
    let a = cpu::render(&scene, w, h, &plain).unwrap();
    let b = cpu::render(&scene, w, h, &shadowed).unwrap();
    let luminance = |img: &ltc_render::HdrImage, x: u32, y: u32| {
        let p = img.rgba[(y * w + x) as usize];
        0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]
    };
    let view_proj = camera.view_proj(w as f32 / h as f32);
    let spheres: Vec<_> = scene
        .instances
        .iter()
        .filter(|i| ["chrome", "gold", "red plastic"].iter().any(|m| scene.materials[i.material].name.starts_with(m)))
        .collect();
    assert_eq!(spheres.len(), 3, "the chrome, gold and red-plastic spheres");
    for s in spheres {
        let centre = s.transform.w_axis.truncate();
        let radius = s.transform.x_axis.truncate().length();
        // The floor 1.1 radii in front of the sphere's contact point, towards the camera: inside
        // the sphere's cone from there (half-angle asin(1/√(1 + 1.1²)) ≈ 42°, axis 48° from the
        // vertical), which holds the overhead light's centre and the lights behind the sphere.
        let floor = glam::Vec3::new(centre.x, 0.0, centre.z + 1.1 * radius);
        let ndc = view_proj.project_point3(floor);
        let (px, py) = (((ndc.x + 1.0) * 0.5 * w as f32) as u32, ((1.0 - ndc.y) * 0.5 * h as f32) as u32);
        let (mut lit, mut dark) = (0.0, 0.0);
        for y in py - 1..=py + 1 {
            for x in px - 1..=px + 1 {
                lit += luminance(&a, x, y);
                dark += luminance(&b, x, y);
            }
        }
        eprintln!("sphere at {centre}: floor pixel ({px}, {py}) {lit:.4} unshadowed, {dark:.4} shadowed");
        assert!(lit > 0.01, "the floor in front of the sphere at {centre} is lit: {lit}");
        assert!(dark < 0.67 * lit, "no visible shadow in front of the sphere at {centre}: {dark} of {lit}");
    }
    // The top row's middle: the backdrop 3 m up, which nothing stands between and the lights
    // (wall washer; the two-sided triangle's back) — the ratio is exactly 1 there.
    let (x, y) = (w / 2, 0);
    assert!(luminance(&a, x, y) > 0.0, "the backdrop is lit");
    assert_eq!(a.rgba[(y * w + x) as usize], b.rgba[(y * w + x) as usize], "an unoccluded pixel changed");
}
