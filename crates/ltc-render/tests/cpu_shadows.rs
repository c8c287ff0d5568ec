//! The CPU fallback's shadowed render (`cpu::render_shadowed`, no GPU): without an occluder it
//! is `cpu::render` byte for byte; under a plane that hides the light the floor is black; under
//! a half-plane the far sides are black and unchanged, and the penumbra between is in between.

use glam::{Mat4, Vec3};
use ltc_render::cpu::{CpuShadows, render, render_shadowed};
use ltc_render::{Camera, HdrImage, Mesh, PbrMaterial, RenderSettings, Scene};

const W: u32 = 48;
const H: u32 = 32;

/// A floor lit by a 1 × 1 light at y = 2, optionally with an occluder plane at y = 1 whose
/// x-extent is `occluder` (the light spans x ∈ [−0.5, 0.5]).
fn scene(occluder: Option<(f32, f32)>) -> (Scene, RenderSettings) {
    let mut scene = Scene::new("shadows");
    let floor = scene.add_mesh(Mesh::floor(3.0));
    let m = scene.add_material(PbrMaterial::new(Vec3::splat(0.8), 0.0, 0.6));
    scene.add_instance(floor, m, Mat4::IDENTITY);
    if let Some((x0, x1)) = occluder {
        let quad = scene.add_mesh(Mesh::floor(0.5));
        let t = Mat4::from_translation(Vec3::new(0.5 * (x0 + x1), 1.0, 0.0))
            * Mat4::from_scale(Vec3::new(x1 - x0, 1.0, 8.0));
        scene.add_instance(quad, m, t);
    }
    scene.add_rect_light(Vec3::new(0.0, 2.0, 0.0), Vec3::X * 0.5, Vec3::Z * 0.5, Vec3::splat(6.0), false).unwrap();
    // The eye below the occluder, looking down at the floor: every pixel shows the floor.
    let settings = RenderSettings {
        camera: Some(Camera::look_at(Vec3::new(0.0, 0.8, 0.0), Vec3::ZERO, -Vec3::Z, 1.2)),
        show_lights: false,
        background: Vec3::ZERO,
        ..RenderSettings::default()
    };
    (scene, settings)
}

fn lum(im: &HdrImage, x: u32, y: u32) -> f32 {
    let c = im.rgba[(y * im.width + x) as usize];
    c[0] + c[1] + c[2]
}

#[test]
fn unoccluded_is_render_exactly() {
    let (s, st) = scene(None);
    let plain = render(&s, W, H, &st).unwrap();
    let shadowed = render_shadowed(&s, W, H, &st, &CpuShadows { samples: 8, seed: 3 }).unwrap();
    assert!(plain.rgba.iter().all(|c| c[0] > 0.0), "every pixel is lit floor");
    assert_eq!(plain.rgba, shadowed.rgba);
    // An occluder beside the light, out of every shadow ray's way, changes nothing either.
    let (s, st) = scene(Some((2.0, 2.5)));
    assert_eq!(render(&s, W, H, &st).unwrap().rgba, plain.rgba);
    assert_eq!(render_shadowed(&s, W, H, &st, &CpuShadows { samples: 8, seed: 3 }).unwrap().rgba, plain.rgba);
}

#[test]
fn fully_occluded_is_black() {
    let (s, st) = scene(Some((-3.0, 3.0)));
    let plain = render(&s, W, H, &st).unwrap();
    let shadowed = render_shadowed(&s, W, H, &st, &CpuShadows::default()).unwrap();
    assert!(plain.rgba.iter().all(|c| c[0] > 0.0));
    assert!(shadowed.rgba.iter().all(|c| c[..3] == [0.0; 3]), "the occluder hides the light from every pixel");
}

#[test]
fn half_occluded_has_umbra_penumbra_and_lit_side() {
    let (s, st) = scene(Some((-3.0, 0.0)));
    let plain = render(&s, W, H, &st).unwrap();
    let shadows = CpuShadows { samples: 32, seed: 1 };
    let a = render_shadowed(&s, W, H, &st, &shadows).unwrap();
    let b = render_shadowed(&s, W, H, &st, &shadows).unwrap();
    assert_eq!(a.rgba, b.rgba, "deterministic");
    assert!(a.rgba.iter().all(|c| c.iter().all(|v| v.is_finite() && *v >= 0.0)));
    for (p, s) in plain.rgba.iter().zip(&a.rgba) {
        assert!((0..3).all(|k| s[k] <= p[k]), "{s:?} above {p:?}");
    }
    let y = H / 2;
    // The floor's x at the image's left and right edges is about ∓0.75: from x < −0.5 the
    // occluder (edge x = 0 at y = 1) hides the whole light (the light spans x ≤ 0.5 at y = 2:
    // the shadow of the edge reaches x = −0.5 on the floor), from x > 0.5 it hides none of it.
    assert_eq!(lum(&a, 0, y), 0.0, "umbra");
    assert_eq!(lum(&a, W - 1, y), lum(&plain, W - 1, y), "lit side unchanged");
    let mid = lum(&a, W / 2, y) / lum(&plain, W / 2, y);
    assert!(mid > 0.3 && mid < 0.7, "penumbra ratio under the edge {mid}");
}
