//! `try_shade` validates what `shade` assumes, accepts every finite input its docs allow, and gives
//! `shade`'s answer on valid inputs (issue 12).

use glam::Vec3;
use ltc_core::rng::Pcg32;
use ltc_core::{LtcError, Material, Polygon, PolygonLight, ShadeOptions, ShadingPoint, Tables, shade, try_shade};

fn setup() -> (ShadingPoint, PolygonLight) {
    let light = PolygonLight {
        polygon: Polygon::rectangle(Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.5, 0.0, 0.0), Vec3::new(0.0, 0.0, 0.5)),
        radiance: Vec3::splat(10.0),
        two_sided: false,
    };
    let point = ShadingPoint { position: Vec3::ZERO, normal: Vec3::Y, view: Vec3::new(0.0, 1.0, 1.0).normalize() };
    (point, light)
}

fn tables() -> Tables<'static> {
    Tables { ggx: ltc_core::defaults::ggx(), diffuse: Some(ltc_core::defaults::disney_diffuse()) }
}

#[test]
fn rejects_materials_that_would_shade_negative() {
    let (p, l) = setup();
    let bad = [
        (Material { base_color: Vec3::new(0.5, -0.1, 0.5), ..Material::default() }, "base colour"),
        (Material { base_color: Vec3::new(1.5, 0.5, 0.5), ..Material::default() }, "base colour"),
        (Material { dielectric_f0: 2.0, ..Material::default() }, "dielectric_f0"),
        (Material { dielectric_f0: -0.01, ..Material::default() }, "dielectric_f0"),
    ];
    for (m, what) in bad {
        match try_shade(&p, &l, &m, tables(), ShadeOptions::default()) {
            Err(LtcError::OutOfRange { what: w, .. }) => assert_eq!(w, what, "{m:?}"),
            other => panic!("{m:?}: {other:?}"),
        }
    }
    let nan = Material { base_color: Vec3::new(f32::NAN, 0.5, 0.5), ..Material::default() };
    assert!(matches!(try_shade(&p, &l, &nan, tables(), ShadeOptions::default()), Err(LtcError::NonFinite { .. })));
    // The ends of the ranges are valid.
    for m in [
        Material { base_color: Vec3::ZERO, dielectric_f0: 0.0, ..Material::default() },
        Material { base_color: Vec3::ONE, dielectric_f0: 1.0, metallic: 1.0, ..Material::default() },
    ] {
        let out = try_shade(&p, &l, &m, tables(), ShadeOptions::default()).unwrap();
        assert!(out.total().min_element() >= 0.0, "{m:?}: {out:?}");
    }
}

#[test]
fn accepts_any_finite_nonzero_normal_and_view() {
    let (p, l) = setup();
    let m = Material::default();
    let want = shade(&p, &l, &m, tables(), ShadeOptions::default());
    // Lengths whose squares overflow or underflow f32.
    for (sn, sv) in [(1e20_f32, 1.0_f32), (1.0, 1e-25), (1e-30, 1e30), (3e38, 1e-38)] {
        let q = ShadingPoint { normal: p.normal * sn, view: p.view * sv, ..p };
        let got = try_shade(&q, &l, &m, tables(), ShadeOptions::default())
            .unwrap_or_else(|e| panic!("normal ×{sn}, view ×{sv}: {e}"));
        let d = (got.total() - want.total()).abs().max_element();
        assert!(d <= 1e-5 * want.total().max_element(), "×{sn} ×{sv}: {got:?} vs {want:?}");
    }
    for zero in [Vec3::ZERO, Vec3::splat(1e-45) * 0.0] {
        let q = ShadingPoint { normal: zero, ..p };
        assert!(matches!(try_shade(&q, &l, &m, tables(), ShadeOptions::default()), Err(LtcError::OutOfRange { .. })));
    }
}

/// On inputs `shade` accepts (unit vectors as `normalize` makes them), `try_shade` is `shade`, bit
/// for bit: it must not re-normalize a unit vector, whose last-ulp change flipped the facing of
/// points near a light's plane (0.064% of such results differed by more than 1e-3 of the bound).
#[test]
fn agrees_with_shade_on_valid_inputs() {
    let mut r = Pcg32::new(4, 9);
    let mut f = move || r.next_f32();
    let mut differ = 0;
    let n = 100_000_u32;
    for i in 0..n {
        let c = Vec3::new(f() - 0.5, f() - 0.5, f() - 0.5) * 4.0;
        let (e1, e2) = ltc_core::numerics::orthonormal_basis(Vec3::new(f() - 0.5, f() - 0.5, f() - 0.5).normalize());
        let l = PolygonLight {
            polygon: Polygon::rectangle(c, e1 * (0.1 + f()), e2 * (0.1 + f())),
            radiance: Vec3::splat(1.0 + f()),
            two_sided: i.is_multiple_of(3),
        };
        // Points near the light's plane (within 1e-6 … 1e-1 of it), where the facing is fragile.
        let nrm = l.polygon.normal();
        let position = c + e1 * (f() - 0.5) + e2 * (f() - 0.5) + nrm * (f() - 0.5) * 10f32.powf(-6.0 + 5.0 * f());
        let normal = Vec3::new(f() - 0.5, f() - 0.5, f() - 0.5).normalize();
        let mut view = Vec3::new(f() - 0.5, f() - 0.5, f() - 0.5).normalize();
        if view.dot(normal) < 0.0 {
            view = -view;
        }
        let p = ShadingPoint { position, normal, view };
        let m = Material { base_color: Vec3::new(f(), f(), f()), metallic: f(), roughness: f(), dielectric_f0: f() };
        let a = shade(&p, &l, &m, tables(), ShadeOptions::default());
        let b = try_shade(&p, &l, &m, tables(), ShadeOptions::default()).unwrap();
        if a != b {
            differ += 1;
        }
    }
    assert_eq!(differ, 0, "{differ} of {n} results differ");
}
