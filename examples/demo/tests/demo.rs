//! The egui demo on lavapipe, headless (egui_kittest's wgpu renderer, no display): it starts on
//! the default scene with the first material selected, moving the roughness slider changes the
//! rendered viewport and keeps it finite ("all materials" sets every material), resizes and a
//! zero-sized viewport are survived, a broken glTF shows an error, a scene light is picked by
//! a click and moved by dragging (in XZ, and vertically with ctrl) while a drag elsewhere
//! orbits, the shadows checkbox shadows the floor, and the error view produces finite
//! statistics.
//!
//! Nothing here knows the default scene's layout: lights and materials come from `app.scene()`.
//!
//! GPU policy (as `ltc-tests`): with `LTC_REQUIRE_GPU=1` a missing adapter fails; without it
//! the test prints a SKIPPED line and passes.

use eframe::egui;
use egui::accesskit::Role;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use glam::{Vec2, Vec3};
use ltc_demo::pick::{LightId, ray_polygon};
use ltc_demo::{DemoApp, Options, ViewMode, wgpu_setup};
use std::io::Write as _;

fn gpu_or_skip(test: &str) -> bool {
    match ltc_render::GpuContext::new_headless() {
        Ok(_) => true,
        Err(e) => {
            let required = std::env::var("LTC_REQUIRE_GPU").is_ok_and(|v| v == "1");
            assert!(!required, "{test}: LTC_REQUIRE_GPU=1 but no GPU adapter: {e}");
            let _ = writeln!(
                std::io::stderr(),
                "SKIPPED {test}: no GPU adapter ({e}); set LTC_REQUIRE_GPU=1 to make this a failure"
            );
            false
        }
    }
}

fn harness(size: egui::Vec2, options: Options) -> Harness<'static, DemoApp> {
    Harness::builder().with_size(size).wgpu_setup(wgpu_setup()).build_eframe(move |cc| DemoApp::new(cc, options))
}

fn mean_abs_diff(a: &[u8], b: &[u8]) -> f64 {
    a.iter().zip(b).map(|(x, y)| f64::from(x.abs_diff(*y))).sum::<f64>() / a.len() as f64
}

#[test]
fn demo_starts_and_roughness_slider_changes_the_viewport() {
    if !gpu_or_skip("demo_starts_and_roughness_slider_changes_the_viewport") {
        return;
    }
    let t = std::time::Instant::now();
    let mut h = harness(egui::vec2(900.0, 600.0), Options::default());
    h.run_steps(2);
    let app = h.state();
    assert!(app.scene_error().is_none(), "{:?}", app.scene_error());
    assert!(app.scene().lights.len() >= 3, "default scene has its lights");
    let (w, hgt) = app.viewport_px();
    assert!(w > 100 && hgt > 100, "viewport {w}×{hgt}");
    let (ldr0, hdr0) = app.read_viewport().expect("a frame was rendered");
    assert_eq!((ldr0.width, ldr0.height), (w, hgt));
    assert!(hdr0.rgba.iter().all(|p| p.iter().all(|c| c.is_finite())), "non-finite HDR pixel");
    let lit = ldr0.rgba8.chunks_exact(4).filter(|p| p[..3].iter().any(|c| *c > 20)).count();
    assert!(lit > ldr0.rgba8.len() / 40, "the LTC view is nearly black: {lit} lit pixels");
    let stats = app.frame_stats().expect("frame stats");
    eprintln!(
        "first frame {w}×{hgt}: GPU {:?}, CPU {:.1} ms, startup {:.2} s",
        stats.gpu,
        stats.cpu_ms,
        t.elapsed().as_secs_f64()
    );

    // The material panel opens on the first material, with its own values: where a
    // metallic-roughness texture multiplies the factors, it says so and shows the effective range.
    let app = h.state();
    assert_eq!(app.selected_material(), Some(0), "the panel edits the first material");
    let m0 = &app.scene().materials[0];
    assert!(
        app.scene().instances.iter().any(|i| i.material == 0),
        "material 0 ({}) draws nothing: the roughness check below could not see it",
        m0.name
    );
    if m0.metallic_roughness_texture.is_some() {
        assert!(h.query_by_label_contains("effective roughness").is_some(), "no effective range shown for {}", m0.name);
    }

    // Move the roughness slider (the first material) through accesskit, as a screen reader would.
    let before = h.state().roughness().expect("a material");
    h.get_by_role_and_label(Role::Slider, "roughness").set_value_accesskit(0.3);
    h.run_steps(2);
    let after = h.state().roughness().expect("a material");
    assert!((after - 0.3).abs() < 1e-3 && (before - after).abs() > 0.05, "roughness {before} → {after}");
    let (ldr1, hdr1) = h.state().read_viewport().expect("frame after the slider moved");
    assert!(hdr1.rgba.iter().all(|p| p.iter().all(|c| c.is_finite())), "non-finite HDR pixel after the change");
    let d = mean_abs_diff(&ldr0.rgba8, &ldr1.rgba8);
    assert!(d > 0.5, "the viewport did not change when the roughness moved (mean |Δ| = {d:.3} levels)");
    let others: Vec<f32> = h.state().materials().iter().skip(1).map(|m| m.roughness).collect();
    let originals: Vec<f32> = h.state().scene().materials.iter().skip(1).map(|m| m.roughness).collect();
    assert_eq!(others, originals, "editing material 0 changed others");

    // "All materials": one slider move sets every material's factor.
    h.state_mut().set_selected_material(None);
    h.run_steps(1);
    h.get_by_role_and_label(Role::Slider, "roughness").set_value_accesskit(0.55);
    h.run_steps(2);
    let all: Vec<f32> = h.state().materials().iter().map(|m| m.roughness).collect();
    assert!(all.iter().all(|r| (r - 0.55).abs() < 1e-3), "all materials: {all:?}");
    eprintln!(
        "roughness {before:.2} → {after:.2}: mean |Δ| {d:.2} levels, GPU {:?}",
        h.state().frame_stats().and_then(|s| s.gpu.clone())
    );

    // The UI as egui draws it (the viewport texture composited by egui-wgpu) is not black.
    let shot = h.render().expect("egui render");
    let center = shot.get_pixel(shot.width() * 2 / 3, shot.height() / 2);
    assert!(shot.pixels().any(|p| p.0 != center.0), "uniform screenshot");

    // Resize, then a window narrower than the side panel (a 0-wide viewport), then back.
    h.set_size(egui::vec2(700.0, 420.0));
    h.run_steps(2);
    let (w2, h2) = h.state().viewport_px();
    assert!(w2 < w && h2 < hgt, "{w2}×{h2} after resize");
    assert_eq!(h.state().read_viewport().map(|(l, _)| (l.width, l.height)), Ok((w2, h2)));
    h.set_size(egui::vec2(200.0, 200.0));
    h.run_steps(2);
    h.set_size(egui::vec2(800.0, 500.0));
    h.run_steps(2);
    let (ldr2, _) = h.state().read_viewport().expect("frame after the zero-size viewport");
    assert_eq!((ldr2.width, ldr2.height), h.state().viewport_px());

    // A textured light (the checkerboard) changes the image and stays finite (in a small
    // window: the textured shading path costs ~17× the constant one on lavapipe).
    h.set_size(egui::vec2(480.0, 320.0));
    h.run_steps(2);
    let (ldr1, _) = h.state().read_viewport().expect("small frame");
    let tt = std::time::Instant::now();
    h.get_by_label("textured").click_accesskit();
    h.run_steps(2);
    eprintln!(
        "textured light: {:.2} s for 2 steps, GPU {:?}",
        tt.elapsed().as_secs_f64(),
        h.state().frame_stats().and_then(|s| s.gpu.clone())
    );
    let (ldr_t, hdr_t) = h.state().read_viewport().expect("frame with a textured light");
    assert!(hdr_t.rgba.iter().all(|p| p.iter().all(|c| c.is_finite())), "non-finite HDR pixel, textured light");
    let dt = mean_abs_diff(&ldr1.rgba8, &ldr_t.rgba8);
    assert!(dt > 0.05, "the textured light changed nothing (mean |Δ| = {dt:.3} levels)");
    assert!(h.state().frame_stats().is_some_and(|s| s.key.contains(ltc_render::PipelineKey::TEXTURED)));

    // Area-light shadows: the checkbox uploads the scene's BVH and compiles the shadow path in;
    // the default scene's spheres and box shadow the floor, so the image darkens somewhere and
    // brightens nowhere (the estimator only removes light).
    let ts = std::time::Instant::now();
    h.get_by_label("area-light shadows").click_accesskit();
    h.run_steps(2);
    assert!(h.state().scene_error().is_none(), "{:?}", h.state().scene_error());
    assert!(
        h.state().frame_stats().is_some_and(|s| s.key.contains(ltc_render::PipelineKey::SHADOWS)),
        "{:?}",
        h.state().frame_stats().map(|s| s.key)
    );
    let (ldr_s, hdr_s) = h.state().read_viewport().expect("frame with shadows");
    assert!(hdr_s.rgba.iter().all(|p| p.iter().all(|c| c.is_finite() && *c >= 0.0)), "shadowed HDR pixel");
    let darker =
        hdr_t.rgba.iter().zip(&hdr_s.rgba).filter(|(a, b)| b[0] + b[1] + b[2] < 0.9 * (a[0] + a[1] + a[2])).count();
    assert!(darker > 100, "shadows darkened only {darker} pixels");
    eprintln!(
        "shadows: {:.2} s for 2 steps, {darker} pixels darker, mean |Δ| {:.2} levels, GPU {:?}",
        ts.elapsed().as_secs_f64(),
        mean_abs_diff(&ldr_t.rgba8, &ldr_s.rgba8),
        h.state().frame_stats().and_then(|s| s.gpu.clone())
    );

    // A broken file is an error in the UI, the scene stays.
    let dir = std::env::temp_dir().join(format!("ltc-demo-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let broken = dir.join("broken.gltf");
    std::fs::write(
        &broken,
        b"{ \"asset\": { \"version\": \"2.0\" }, \"buffers\": [ { \"uri\": \"missing.bin\", \"byteLength\": 12 } ] }",
    )
    .unwrap();
    let lights = h.state().scene().lights.len();
    assert!(h.state_mut().load(&broken).is_err());
    h.run_steps(1);
    assert!(h.state().scene_error().is_some_and(|e| e.contains("broken.gltf")), "{:?}", h.state().scene_error());
    assert_eq!(h.state().scene().lights.len(), lights);
    std::fs::remove_dir_all(&dir).ok();
    eprintln!("demo test: {:.2} s", t.elapsed().as_secs_f64());
}

/// Where a world point lands in the viewport (points), by the camera's own projection.
fn project(app: &DemoApp, p: Vec3) -> Option<egui::Pos2> {
    let (w, h) = app.viewport_px();
    let r = app.viewport_rect();
    let c = app.camera().view_proj(w as f32 / h as f32) * p.extend(1.0);
    (c.w > 1e-3).then(|| {
        let n = c.truncate() / c.w;
        egui::pos2(r.min.x + 0.5 * (n.x + 1.0) * r.width(), r.min.y + 0.5 * (1.0 - n.y) * r.height())
    })
}

/// The primary ray through a viewport position (points).
fn ray(app: &DemoApp, p: egui::Pos2) -> (Vec3, Vec3) {
    let (w, h) = app.viewport_px();
    let r = app.viewport_rect();
    let px = Vec2::new((p.x - r.min.x) / r.width() * w as f32, (p.y - r.min.y) / r.height() * h as f32);
    app.camera().ray(px, w, h)
}

/// Press at `from`, move to `to` in `steps` pointer moves, release there.
fn drag(h: &mut Harness<'static, DemoApp>, from: egui::Pos2, to: egui::Pos2, modifiers: egui::Modifiers) {
    h.event(egui::Event::ModifiersChanged(modifiers));
    h.event(egui::Event::PointerMoved(from));
    h.event(egui::Event::PointerButton { pos: from, button: egui::PointerButton::Primary, pressed: true, modifiers });
    let steps = 4;
    for k in 1..=steps {
        h.event(egui::Event::PointerMoved(from + (to - from) * (k as f32 / steps as f32)));
    }
    h.event(egui::Event::PointerButton { pos: to, button: egui::PointerButton::Primary, pressed: false, modifiers });
    h.event(egui::Event::ModifiersChanged(egui::Modifiers::NONE));
    h.event(egui::Event::PointerGone);
    h.run_steps(2);
}

fn centroids(app: &DemoApp) -> Vec<Vec3> {
    app.rendered_scene().expect("scene").lights.iter().map(|l| l.light.polygon.centroid()).collect()
}

#[test]
fn lights_are_picked_and_dragged_and_empty_space_still_orbits() {
    if !gpu_or_skip("lights_are_picked_and_dragged_and_empty_space_still_orbits") {
        return;
    }
    let t = std::time::Instant::now();
    let mut h = harness(egui::vec2(760.0, 480.0), Options::default());
    h.run_steps(2);
    // The scene's lights are the subject: the demo light (last in the rendered scene) goes.
    h.get_by_label("demo light").click_accesskit();
    h.run_steps(2);
    let app = h.state();
    let n = app.scene().lights.len();
    assert_eq!(app.rendered_scene().unwrap().lights.len(), n, "the demo light is off");
    let rect = app.viewport_rect();
    let inner = rect.shrink(100.0);
    // The light that covers most of the screen with its centroid well inside the viewport.
    let area = |pts: &[egui::Pos2]| {
        0.5 * (0..pts.len())
            .map(|k| {
                let (a, b) = (pts[k], pts[(k + 1) % pts.len()]);
                a.x * b.y - b.x * a.y
            })
            .sum::<f32>()
            .abs()
    };
    let (i, p0) = (0..n)
        .filter_map(|i| {
            let l = &app.scene().lights[i].light.polygon;
            let c = project(app, l.centroid()).filter(|p| inner.contains(*p))?;
            let pts: Option<Vec<egui::Pos2>> = l.vertices().iter().map(|v| project(app, *v)).collect();
            Some((i, c, area(&pts?)))
        })
        .max_by(|a, b| a.2.total_cmp(&b.2))
        .map(|(i, c, _)| (i, c))
        .expect("a scene light whose centroid is inside the viewport");
    let name = app.light_name(LightId::Scene(i));
    let c0 = centroids(app);
    let cam0 = app.camera();
    let (ldr0, _) = app.read_viewport().expect("first frame");

    // Drag it right and down the screen: it moves in the horizontal plane through the grabbed
    // point (the centroid), which follows the pointer.
    let p1 = p0 + egui::vec2(70.0, 12.0);
    drag(&mut h, p0, p1, egui::Modifiers::NONE);
    let app = h.state();
    assert_eq!(app.selected_light(), Some(LightId::Scene(i)), "clicking {name}'s centroid at {p0:?}");
    assert_eq!(app.camera(), cam0, "dragging a light orbited the camera");
    let hit = |p| {
        let (o, d) = ray(app, p);
        let t = (c0[i].y - o.y) / d.y;
        assert!(t > 0.0, "the plane through {name} is behind the eye");
        o + t * d
    };
    let expected = hit(p1) - hit(p0);
    let c1 = centroids(app);
    let moved = c1[i] - c0[i];
    eprintln!("dragged {name} by {moved} (expected {expected})");
    assert!(expected.length() > 0.05, "a 71-point drag should move {name} visibly: {expected}");
    assert!(moved.y.abs() < 1e-4, "{name} left its horizontal plane: {moved}");
    assert!(
        (moved - expected).length() < 0.02 * expected.length() + 1e-3,
        "{name} moved by {moved}, expected {expected}"
    );
    // Every other light stays, or moves with it (lights of the same emissive mesh).
    for j in (0..n).filter(|&j| j != i) {
        let d = c1[j] - c0[j];
        assert!(d.length() < 1e-5 || (d - moved).length() < 1e-4, "light {j} moved by {d}");
    }
    let (ldr1, hdr1) = app.read_viewport().expect("frame after the drag");
    assert!(hdr1.rgba.iter().all(|p| p.iter().all(|c| c.is_finite())), "non-finite HDR pixel after the drag");
    let d = mean_abs_diff(&ldr0.rgba8, &ldr1.rgba8);
    assert!(d > 0.2, "moving {name} did not change the viewport (mean |Δ| = {d:.3} levels)");

    // Ctrl+drag up: straight up, x and z stay.
    let p2 = project(app, c1[i]).expect("the moved light is in front");
    drag(&mut h, p2, p2 - egui::vec2(0.0, 40.0), egui::Modifiers::COMMAND);
    let app = h.state();
    let c2 = centroids(app);
    let up = c2[i] - c1[i];
    eprintln!("ctrl+dragged {name} by {up}");
    assert!(up.y > 0.05 && up.x.abs() < 1e-4 && up.z.abs() < 1e-4, "ctrl+drag moved {name} by {up}");

    // A drag on empty space orbits: find a point no light covers, low in the viewport.
    let lights = app.rendered_scene().unwrap().lights;
    let empty = (1..8)
        .flat_map(|k| (1..8).map(move |m| (k, m)))
        .map(|(k, m)| {
            egui::pos2(rect.left() + rect.width() * k as f32 / 8.0, rect.bottom() - rect.height() * m as f32 / 16.0)
        })
        .find(|p| {
            let (o, d) = ray(app, *p);
            lights.iter().all(|l| ray_polygon(o, d, &l.light.polygon).is_none())
        })
        .expect("a point of the viewport without lights");
    let cam2 = app.camera();
    drag(&mut h, empty, empty + egui::vec2(80.0, 0.0), egui::Modifiers::NONE);
    let app = h.state();
    assert_ne!(app.camera(), cam2, "a drag on empty space did not orbit");
    assert_eq!(centroids(app), c2, "a drag on empty space moved a light");
    assert_eq!(app.selected_light(), Some(LightId::Scene(i)), "a drag is not a click: the selection stays");
    eprintln!("pick and drag test: {:.2} s", t.elapsed().as_secs_f64());
}

#[test]
fn error_view_accumulates_finite_statistics() {
    if !gpu_or_skip("error_view_accumulates_finite_statistics") {
        return;
    }
    let t = std::time::Instant::now();
    let mut h = harness(egui::vec2(640.0, 400.0), Options { view: Some(ViewMode::Error), ..Options::default() });
    while h.state().reference_images().is_none_or(|i| i.passes < 2) {
        assert!(t.elapsed().as_secs() < 60, "no two Monte Carlo passes in 60 s");
        std::thread::sleep(std::time::Duration::from_millis(20));
        h.step();
    }
    let images = h.state().reference_images().unwrap();
    let stats = h.state().error_stats().unwrap();
    assert!(stats.pixels > 100, "{stats:?}");
    assert!(stats.mean.is_finite() && stats.max.is_finite() && stats.mean < 1.0, "{stats:?}");
    assert!(images.ground_truth.iter().all(|c| c.is_finite()));
    eprintln!(
        "error view {}×{}: {} passes, mean {:.2}%, max {:.1}%, noise {:?}, {:.0} ms/pass, {:.2} s",
        images.width,
        images.height,
        images.passes,
        100.0 * stats.mean,
        100.0 * stats.max,
        stats.noise,
        images.pass_ms,
        t.elapsed().as_secs_f64()
    );
}
