//! The egui demo on lavapipe, headless (egui_kittest's wgpu renderer, no display): it starts on
//! the default scene, moving the roughness slider changes the rendered viewport and keeps it
//! finite, resizes and a zero-sized viewport are survived, a broken glTF shows an error, and the
//! error view produces finite statistics.
//!
//! GPU policy (as `ltc-tests`): with `LTC_REQUIRE_GPU=1` a missing adapter fails; without it
//! the test prints a SKIPPED line and passes.

use eframe::egui;
use egui::accesskit::Role;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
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

    // Move the roughness slider (all materials) through accesskit, as a screen reader would.
    let before = h.state().roughness().expect("a material");
    h.get_by_role_and_label(Role::Slider, "roughness").set_value_accesskit(0.3);
    h.run_steps(2);
    let after = h.state().roughness().expect("a material");
    assert!((after - 0.3).abs() < 1e-3 && (before - after).abs() > 0.05, "roughness {before} → {after}");
    let (ldr1, hdr1) = h.state().read_viewport().expect("frame after the slider moved");
    assert!(hdr1.rgba.iter().all(|p| p.iter().all(|c| c.is_finite())), "non-finite HDR pixel after the change");
    let d = mean_abs_diff(&ldr0.rgba8, &ldr1.rgba8);
    assert!(d > 0.5, "the viewport did not change when the roughness moved (mean |Δ| = {d:.3} levels)");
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
