//! An engine's own pipeline lit through `LtcLighting` (`ltc_examples::byo`) against ltc-render's
//! `Renderer` on the same scene: the same WGSL functions at the same points, so the same image
//! within the goldens' tolerance. Lights moved with `update_lights` render exactly what a fresh
//! layer with the moved lights renders, and the light buffer grows.

use ltc_render::{RenderSettings, Renderer, Tonemap};

#[test]
fn byo_pipeline_matches_the_renderer() {
    let Some((gpu, _lock)) = ltc_tests::gpu("byo_pipeline_matches_the_renderer") else { return };
    let scene = ltc_examples::byo::scene();
    let (w, h) = (192, 108);
    let byo = ltc_examples::byo::render(&gpu.device, &gpu.queue, &scene, w, h).expect("byo render");
    let renderer = Renderer::new(&gpu.device, &gpu.queue).expect("renderer");
    let prepared = renderer.prepare(&scene).expect("prepare");
    // Lights not drawn (the byo app draws only its mesh), both targets Rgba16Float.
    let settings = RenderSettings { show_lights: false, ..RenderSettings::default() };
    let reference = renderer.render_offscreen(&prepared, w, h, &settings).expect("render");
    assert!(reference.stats.key.contains(
        ltc_render::PipelineKey::TEXTURED
            | ltc_render::PipelineKey::CONVEX_QUADS
            | ltc_render::PipelineKey::GENERAL_LIGHTS
    ));
    let (a, b) = (byo.to_ldr(Tonemap::Aces, 0.0), reference.hdr.to_ldr(Tonemap::Aces, 0.0));
    let (d, _) = ltc_tests::diff_images(&a, &b, 3);
    let (la, lb) = (ltc_tests::mean_level(&a), ltc_tests::mean_level(&b));
    eprintln!("byo vs Renderer {w}×{h}: {d:?}, mean levels {la:.1} / {lb:.1}");
    // A lit image (two black frames would agree).
    assert!(la > 10.0 && lb > 10.0, "mean levels {la} / {lb}");
    // The goldens' tolerance: ≤ 0.5% of pixels off by more than 3 levels, mean ≤ 0.5 levels.
    assert!(d.over_fraction <= 0.005 && d.mean <= 0.5, "{d:?}");
}

#[test]
fn moved_lights_equal_a_fresh_layer() {
    let Some((gpu, _lock)) = ltc_tests::gpu("moved_lights_equal_a_fresh_layer") else { return };
    let (device, queue) = (&gpu.device, &gpu.queue);
    let scene = ltc_examples::byo::scene();
    let mut moved = scene.clone();
    let offset = glam::Vec3::new(0.3, 0.1, -0.2);
    for l in &mut moved.lights {
        let v: Vec<glam::Vec3> = l.light.polygon.vertices().iter().map(|p| *p + offset).collect();
        l.light.polygon = ltc_core::Polygon::new(&v);
        if let Some(t) = &mut l.texture {
            t.frame.origin += offset;
        }
    }
    let (w, h) = (96, 54);
    let before = ltc_examples::byo::render(device, queue, &scene, w, h).unwrap();
    let after = ltc_examples::byo::render(device, queue, &moved, w, h).unwrap();
    let changed = before.rgba.iter().zip(&after.rgba).filter(|(a, b)| a != b).count();
    assert!(changed > (w * h / 10) as usize, "moving the lights changed {changed} pixels");
    // One layer updated in place (the pyramid kept: the textured light moved with its frame)
    // renders exactly what a fresh layer with the moved lights renders.
    let mut layer = ltc_render::LtcLighting::new(device, queue, ltc_core::defaults::ggx(), None).unwrap();
    layer.update_lights(queue, &scene.lights, &scene.light_images).unwrap();
    layer.update_lights(queue, &moved.lights, &moved.light_images).unwrap();
    assert_eq!(layer.light_count(), moved.lights.len());
    let updated = ltc_examples::byo::render_with(device, queue, &layer, &moved, w, h).unwrap();
    assert!(updated.rgba == after.rgba, "an updated layer differs from a fresh one");
    let mut many = moved.lights.clone();
    for k in 0..40 {
        let mut l = moved.lights[0].clone();
        let v: Vec<glam::Vec3> =
            l.light.polygon.vertices().iter().map(|p| *p + glam::Vec3::X * (0.01 * k as f32)).collect();
        l.light.polygon = ltc_core::Polygon::new(&v);
        many.push(l);
    }
    layer.update_lights(queue, &many, &moved.light_images).expect("the light buffer grows");
    assert_eq!(layer.light_count(), many.len());
    // The grown buffer is bound: 40 more lights brighten the image.
    let brighter = ltc_examples::byo::render_with(device, queue, &layer, &moved, w, h).unwrap();
    let sum = |im: &ltc_render::HdrImage| im.rgba.iter().map(|p| f64::from(p[0] + p[1] + p[2])).sum::<f64>();
    assert!(sum(&brighter) > 1.5 * sum(&after), "{} vs {}", sum(&brighter), sum(&after));
    // Bad input is a typed error, not a panic or garbage on the GPU.
    let mut bad = moved.lights.clone();
    bad[0].light.radiance = glam::Vec3::NAN;
    assert!(matches!(layer.update_lights(queue, &bad, &moved.light_images), Err(ltc_render::RenderError::Scene(_))));
}
