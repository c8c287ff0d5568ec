//! Disk, sphere, line and tube lights (`ltc_core::shapes`): closed forms, Monte Carlo, the f64
//! reference, degenerate inputs and the per-shape accuracy corpus.
//!
//! The accuracy table of `docs/ACCURACY.md` ("Disk, sphere, line and tube lights") is printed by
//! `cargo test --release -p ltc-core --test shapes -- --ignored --nocapture shape_accuracy_report`.

mod common;

use common::{plane_axes, representative_ltcs};
use glam::{Mat3, Vec3};
use ltc_core::brdf::{Ggx, Lambert, view_dir};
use ltc_core::ground_truth::directional_albedo;
use ltc_core::ground_truth::shapes::shape_integral;
use ltc_core::rng::Pcg32;
use ltc_core::shapes::{LocalShape, integrate_shape, integrate_shape_f64};
use ltc_core::{
    Disk, HorizonMode, Line, Ltc, LtcError, Material, Polygon, PolygonLight, ShadeOptions, ShadingPoint, Shape,
    ShapeError, ShapeLight, Sphere, Tables, Tube, shade, shade_shape, try_shade_shape,
};

const SHAPES: [&str; 4] = ["disk", "sphere", "line", "tube"];
const FAMILIES: [&str; 7] =
    ["ordinary", "straddling horizon", "grazing view", "near-mirror roughness", "huge", "tiny", "close"];

/// One accuracy case: a light in the frame of a point at the origin with normal `z`, seen from
/// `view_dir(cos_view)` (so world = local), and a roughness.
#[derive(Clone, Copy, Debug)]
struct Case {
    light: ShapeLight,
    cos_view: f32,
    roughness: f32,
}

fn unit_dir(elevation: f32, azimuth: f32) -> Vec3 {
    let (se, ce) = elevation.sin_cos();
    Vec3::new(ce * azimuth.cos(), ce * azimuth.sin(), se)
}

/// A random unit vector.
fn random_unit(r: &mut Pcg32) -> Vec3 {
    let z = 2.0 * r.next_f32() - 1.0;
    let phi = std::f32::consts::TAU * r.next_f32();
    let s = (1.0 - z * z).max(0.0).sqrt();
    Vec3::new(s * phi.cos(), s * phi.sin(), z)
}

/// A disk centred at `c` of radius `s` (aspect in [0.3, 1], random in-plane rotation) whose front
/// faces the origin, tilted by up to `tilt` rad.
fn facing_disk(r: &mut Pcg32, c: Vec3, s: f32, tilt: f32) -> Disk {
    let to_origin = -c.normalize();
    let (a, _) = plane_axes(to_origin);
    let n = Mat3::from_axis_angle(Mat3::from_axis_angle(to_origin, 6.3 * r.next_f32()) * a, tilt * r.next_f32())
        * to_origin;
    let (e1, e2) = plane_axes(n);
    let rot = 6.3 * r.next_f32();
    let (u, v) = (rot.cos() * e1 + rot.sin() * e2, -rot.sin() * e1 + rot.cos() * e2);
    let aspect = 0.3 + 0.7 * r.next_f32();
    Disk::new(c, s * u, s * aspect * v)
}

/// A segment centred at `c`, of half-length `half`, in a random direction.
fn segment(r: &mut Pcg32, c: Vec3, half: f32) -> (Vec3, Vec3) {
    let d = random_unit(r);
    (c - half * d, c + half * d)
}

/// The distance from the origin to the segment.
fn seg_dist(a: Vec3, b: Vec3) -> f32 {
    let d = b - a;
    let t = (-a.dot(d) / d.length_squared()).clamp(0.0, 1.0);
    (a + t * d).length()
}

/// Builds shape `kind` around centre `c` with size `s` (radius; half-length for segments).
/// `close` gives the distance from the shape's surface as a fraction of its size, for the
/// "close" family; lines get a radius of 1% of their distance (thin), tubes 30% of it.
fn make(r: &mut Pcg32, kind: &str, c: Vec3, s: f32) -> Shape {
    match kind {
        "disk" => Shape::Disk(facing_disk(r, c, s, 1.0)),
        "sphere" => Shape::Sphere(Sphere::new(c, s.min(0.9 * c.length()))),
        "line" => {
            let (a, b) = segment(r, c, s);
            Shape::Line(Line::new(a, b, 0.01 * seg_dist(a, b)))
        }
        _ => {
            let (a, b) = segment(r, c, s);
            Shape::Tube(Tube::new(a, b, 0.3 * seg_dist(a, b)))
        }
    }
}

/// The corpus of one shape and family: `n` seeded cases.
fn corpus(kind: &str, family: &str, n: usize, seed: u64) -> Vec<Case> {
    let mut r = Pcg32::new(seed, 77);
    (0..n)
        .map(|_| {
            let mut cos_view = 0.3 + 0.7 * r.next_f32();
            let mut roughness = 0.2 + 0.7 * r.next_f32();
            let az = 6.3 * r.next_f32();
            let dist = 1.0 + 2.0 * r.next_f32();
            let ordinary_dir = unit_dir(0.35 + 1.0 * r.next_f32(), az);
            let size = dist * (0.1 + 0.5 * r.next_f32());
            let shape = match family {
                "straddling horizon" => {
                    let c = dist * unit_dir(0.4 * r.next_f32() - 0.2, az);
                    let s = dist * (0.4 + 0.5 * r.next_f32());
                    make(&mut r, kind, c, s)
                }
                "grazing view" => {
                    cos_view = 0.02 + 0.13 * r.next_f32();
                    make(&mut r, kind, dist * ordinary_dir, size)
                }
                "near-mirror roughness" => {
                    roughness = 0.03 + 0.07 * r.next_f32();
                    // Around the mirror direction of the view, so the sharp lobe meets the light.
                    let v = Vec3::new((1.0 - cos_view * cos_view).sqrt(), 0.0, cos_view);
                    let mirror = Vec3::new(-v.x, 0.0, v.z);
                    let d = (mirror + 0.2 * random_unit(&mut r)).normalize();
                    let d = Vec3::new(d.x, d.y, d.z.abs().max(0.2)).normalize();
                    make(&mut r, kind, dist * d, size)
                }
                "huge" => {
                    let s = dist * (5.0 + 45.0 * r.next_f32());
                    match kind {
                        // A sphere of radius s whose surface is `dist` from the point.
                        "sphere" => Shape::Sphere(Sphere::new((s + dist) * ordinary_dir, s)),
                        _ => make(&mut r, kind, dist * ordinary_dir, s),
                    }
                }
                "tiny" => {
                    let s = dist * (1e-3 + 9e-3 * r.next_f32());
                    make(&mut r, kind, dist * ordinary_dir, s)
                }
                "close" => {
                    // The point 1–10% of the light's size from its surface.
                    let gap = 0.01 + 0.09 * r.next_f32();
                    let s = 1.0;
                    match kind {
                        "disk" => {
                            // In front of the disk, near its plane, within its outline.
                            let d = facing_disk(&mut r, ordinary_dir * gap, s, 0.0);
                            let (x, y) = (r.next_f32(), r.next_f32());
                            let off = 0.5 * (x * d.axis_u() + y * d.axis_v());
                            Shape::Disk(Disk::new(d.center() + off, d.axis_u(), d.axis_v()))
                        }
                        "sphere" => Shape::Sphere(Sphere::new((s * (1.0 + gap)) * ordinary_dir, s)),
                        "line" => {
                            let (a, b) = segment(&mut r, gap * ordinary_dir, s);
                            Shape::Line(Line::new(a, b, 0.01 * seg_dist(a, b)))
                        }
                        _ => {
                            let radius = 0.3;
                            let (a, b) = segment(&mut r, (radius * (1.0 + gap)) * ordinary_dir, s);
                            let d = seg_dist(a, b);
                            Shape::Tube(Tube::new(a, b, radius.min(d / (1.0 + gap))))
                        }
                    }
                }
                _ => make(&mut r, kind, dist * ordinary_dir, size),
            };
            Case { light: ShapeLight { shape, radiance: Vec3::ONE, two_sided: false }, cos_view, roughness }
        })
        .collect()
}

fn point(cos_view: f32) -> ShadingPoint {
    ShadingPoint {
        position: Vec3::ZERO,
        normal: Vec3::Z,
        view: Vec3::new((1.0 - cos_view * cos_view).max(0.0).sqrt(), 0.0, cos_view),
    }
}

fn local(light: &ShapeLight) -> LocalShape {
    LocalShape::new(&light.shape, Vec3::ZERO, Mat3::IDENTITY)
}

/// The same light as a polygon through [`shade`] (exact clipping): a disk, or a sphere's tangent
/// circle, as its area-preserving 16-gon; `None` for lines and tubes (already polygon outlines).
/// Its error beside the shape's separates the table's fit from the shape's method.
fn polygon_twin(light: &ShapeLight) -> Option<PolygonLight> {
    let polygon = match light.shape {
        Shape::Disk(d) => area_preserving_ngon(d.center(), d.axis_u(), d.axis_v(), 16),
        Shape::Sphere(s) => {
            let c = s.center();
            let cos2 = 1.0 - s.radius() * s.radius() / c.length_squared();
            let (e1, e2) = plane_axes(c.normalize());
            let rd = s.radius() * cos2.sqrt();
            area_preserving_ngon(c * cos2, rd * e1, rd * e2, 16)
        }
        _ => return None,
    };
    // Two-sided: the tangent circle's winding is not the point's concern.
    Some(PolygonLight { polygon, radiance: light.radiance, two_sided: true })
}

/// Per case: (GGX lobe error, Lambert lobe error, the truth's relative σ, the GGX lobe error of
/// [`polygon_twin`] or NaN).
fn case_errors(case: &Case, samples: usize, seed: u64, options: ShadeOptions) -> (f64, f64, f64, f64) {
    let table = ltc_core::defaults::ggx();
    let tables = Tables { ggx: table, diffuse: None };
    // F0 = 1: the specular is norm × the LTC integral, what the ground truth integrates (F = 1).
    let metal = Material { base_color: Vec3::ONE, metallic: 1.0, roughness: case.roughness, dielectric_f0: 0.04 };
    let p = point(case.cos_view);
    let est = f64::from(shade_shape(&p, &case.light, &metal, tables, options).specular.x);
    let twin = polygon_twin(&case.light).map(|l| f64::from(shade(&p, &l, &metal, tables, options).specular.x));
    let wo = view_dir(f64::from(case.cos_view));
    let ggx = Ggx::from_roughness(f64::from(case.roughness));
    let l64 = local(&case.light).to_f64();
    let gt = shape_integral(&ggx, wo, &l64, case.light.two_sided, samples, seed);
    let albedo = directional_albedo(&ggx, wo, samples, seed ^ 0xa1b);
    let lam_est = f64::from(integrate_shape(&Ltc::IDENTITY, &local(&case.light), false, options, Some(table)));
    let lam = shape_integral(&Lambert, wo, &l64, false, samples, seed ^ 0x1a3);
    let sigma = gt.std_error / gt.value.max(1e-4 * albedo.value);
    let twin_err = twin.map_or(f64::NAN, |t| (t - gt.value).abs() / albedo.value);
    ((est - gt.value).abs() / albedo.value, (lam_est - lam.value).abs(), sigma, twin_err)
}

fn quantile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// `(p90, max)` of the GGX and Lambert lobe errors, the truth's σ p90, and `(p90, max)` of the
/// polygon twin's GGX lobe error (NaN without one), per family.
type FamilyStats = (f64, f64, f64, f64, f64, f64, f64);

fn family_stats(kind: &str, family: &str, n: usize, samples: usize, options: ShadeOptions) -> FamilyStats {
    let cases = corpus(kind, family, n, 1000 + n as u64);
    // Two threads, order-preserving: the numbers do not depend on the thread count.
    let errs: Vec<(f64, f64, f64, f64)> = std::thread::scope(|s| {
        let half = cases.len().div_ceil(2);
        let hs: Vec<_> = cases
            .chunks(half.max(1))
            .enumerate()
            .map(|(k, chunk)| {
                s.spawn(move || {
                    chunk
                        .iter()
                        .enumerate()
                        .map(|(i, c)| case_errors(c, samples, (k * half + i) as u64, options))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        hs.into_iter().flat_map(|h| h.join().expect("worker")).collect()
    });
    let mut g: Vec<f64> = errs.iter().map(|e| e.0).collect();
    let mut l: Vec<f64> = errs.iter().map(|e| e.1).collect();
    let mut s: Vec<f64> = errs.iter().map(|e| e.2).collect();
    let mut t: Vec<f64> = errs.iter().map(|e| e.3).collect();
    let (t90, tmax) = if t[0].is_nan() { (f64::NAN, f64::NAN) } else { (quantile(&mut t, 0.9), quantile(&mut t, 1.0)) };
    (
        quantile(&mut g, 0.9),
        quantile(&mut g, 1.0),
        quantile(&mut l, 0.9),
        quantile(&mut l, 1.0),
        quantile(&mut s, 0.9),
        t90,
        tmax,
    )
}

fn pct(x: f64) -> String {
    format!("{:.3}%", 100.0 * x)
}

#[test]
fn lambert_disk_facing_the_point_is_r2_over_r2_plus_h2() {
    let table = ltc_core::defaults::ggx();
    for (r, h) in [(1.0_f32, 1.0_f32), (0.05, 2.0), (20.0, 1.0), (0.5, 0.01)] {
        let disk = Disk::circle(Vec3::new(0.0, 0.0, h), -Vec3::Z, r);
        let light = ShapeLight { shape: Shape::Disk(disk), radiance: Vec3::ONE, two_sided: false };
        let exact = f64::from(r * r) / f64::from(r * r + h * h);
        let ltc =
            f64::from(integrate_shape(&Ltc::IDENTITY, &local(&light), false, ShadeOptions::default(), Some(table)));
        // The cone of a disk on its axis is exactly the sphere's: only f32 rounding (~1e-6).
        assert!((ltc - exact).abs() < 2e-6 * exact.max(1e-2), "r {r} h {h}: {ltc} vs {exact}");
        let mc = shape_integral(&Lambert, view_dir(0.7), &local(&light).to_f64(), false, 100_000, 5);
        // Two estimators of one number: 5 σ of the Monte Carlo.
        assert!((mc.value - exact).abs() < 5.0 * mc.std_error + 1e-9, "r {r} h {h}: {mc:?} vs {exact}");
    }
}

#[test]
fn lambert_sphere_above_the_horizon_is_sin2_sigma_cos_theta() {
    let table = ltc_core::defaults::ggx();
    for (c, radius) in
        [(Vec3::new(0.5, 0.3, 2.0), 0.7_f32), (Vec3::new(-1.0, 0.2, 1.5), 0.1), (Vec3::new(0.0, 0.0, 3.0), 2.9)]
    {
        let light = ShapeLight { shape: Shape::Sphere(Sphere::new(c, radius)), radiance: Vec3::ONE, two_sided: false };
        let sin2 = f64::from(radius * radius) / f64::from(c.length_squared());
        let exact = sin2 * f64::from(c.z / c.length());
        let ltc =
            f64::from(integrate_shape(&Ltc::IDENTITY, &local(&light), false, ShadeOptions::default(), Some(table)));
        // The identity lobe uses the sphere's own cone: exact up to f32 rounding.
        assert!((ltc - exact).abs() < 2e-6, "{ltc} vs {exact}");
        let mc = shape_integral(&Lambert, view_dir(0.4), &local(&light).to_f64(), false, 100_000, 7);
        assert!((mc.value - exact).abs() < 5.0 * mc.std_error + 1e-9, "{mc:?} vs {exact}");
    }
}

#[test]
fn lambert_sphere_straddling_the_horizon_is_exact_for_the_identity_lobe() {
    // The horizon-clipped sphere formula is exact for a sphere; only the Monte Carlo's 5σ.
    let table = ltc_core::defaults::ggx();
    let light = ShapeLight {
        shape: Shape::Sphere(Sphere::new(Vec3::new(1.0, 0.5, 0.2), 0.8)),
        radiance: Vec3::ONE,
        two_sided: false,
    };
    let ltc = f64::from(integrate_shape(&Ltc::IDENTITY, &local(&light), false, ShadeOptions::default(), Some(table)));
    let mc = shape_integral(&Lambert, view_dir(0.9), &local(&light).to_f64(), false, 200_000, 8);
    assert!((mc.value - ltc).abs() < 5.0 * mc.std_error + 2e-6, "{mc:?} vs {ltc}");
}

#[test]
fn f32_matches_the_f64_reference() {
    // Same method, the f64 side with an independent eigen-solver (Jacobi) for the ellipse's cone.
    // Bound: 2e-4 absolute on integrals ≤ 1. The f32 cone agrees with the Jacobi one to 1.3e-4 on
    // the most eccentric, largest ellipses (see the unit test in shapes.rs), typically ~1e-6; the
    // line's closed form loses ~ε/ψ² where both ends are ψ from its axis direction.
    let options = ShadeOptions::default();
    let mut worst = [0.0_f64; 4];
    for (k, kind) in SHAPES.iter().enumerate() {
        for family in FAMILIES {
            for case in corpus(kind, family, 24, 5) {
                for l in representative_ltcs() {
                    let loc = local(&case.light);
                    let a = f64::from(integrate_shape(&l.ltc, &loc, false, options, None));
                    let b = integrate_shape_f64(&l.f64(), &loc.to_f64(), false);
                    assert!((a - b).abs() < 2e-4, "{kind} {family} {}: {a} vs {b} for {case:?}", l.name);
                    worst[k] = worst[k].max((a - b).abs());
                }
            }
        }
    }
    eprintln!("f32 vs f64 reference, max |Δ| per shape {SHAPES:?}: {worst:?}");
}

/// Bounds per shape and family on the GGX lobe error `(p90, max)`, from the measurement printed
/// by this test (12 cases, 2^15 samples: the truth's own σ is ≲ 0.5% of the lobe for disks,
/// spheres and tubes, up to a few % of the (small) value for thin lines). Each is the measured
/// value rounded up with ~1.5× headroom for the Monte Carlo noise. The method is geometrically
/// exact (ellipses above both horizons) or a polygon outline within ~1e-5 of the shape's (the
/// 16-vertex visible arc of an ellipse, the tube's 10-vertex outline), so what remains is the
/// table's own fit error, largest at grazing views — where a polygon of the same shape through
/// `shade` has the same error (`true_disk_against_the_octagon`: 0.693% vs 0.692%).
fn ggx_bound(kind: &str, family: &str) -> (f64, f64) {
    match (kind, family) {
        // Thin cylinders: their outline quad; the fit along a thin strip (measured ≤ 0.09/0.12%).
        ("line", _) => (0.002, 0.003),
        // The table at grazing views (measured: disk 2.2/5.1%, sphere 2.6/2.8%, tube 2.8/2.9%).
        ("disk", "grazing view") => (0.035, 0.08),
        ("sphere", "grazing view") => (0.04, 0.045),
        ("tube", "grazing view") => (0.045, 0.045),
        // Huge spheres: their tangent circle straddles the horizon (16-vertex visible arc); the
        // fit over most of the hemisphere (measured 1.4/1.7%).
        ("sphere", "huge") => (0.022, 0.026),
        // Measured ≤ 1.06% p90, ≤ 1.4% max.
        ("disk" | "sphere", _) => (0.016, 0.021),
        // Measured ≤ 0.8% p90, ≤ 0.9% max.
        ("tube", _) => (0.012, 0.014),
        _ => (0.05, 0.2),
    }
}

#[test]
fn ltc_against_monte_carlo_per_shape_and_family() {
    let options = ShadeOptions::default();
    let mut failures = Vec::new();
    for kind in SHAPES {
        for family in FAMILIES {
            let (g90, gmax, l90, lmax, s90, ..) = family_stats(kind, family, 12, 1 << 15, options);
            eprintln!(
                "{kind:>6} {family:<22} ggx p90 {} max {}  lambert p90 {} max {}  truth σ p90 {}",
                pct(g90),
                pct(gmax),
                pct(l90),
                pct(lmax),
                pct(s90)
            );
            let (b90, bmax) = ggx_bound(kind, family);
            if !(g90 <= b90 && gmax <= bmax) {
                failures.push(format!("{kind} {family}: p90 {g90} max {gmax} vs bounds {b90} {bmax}"));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// The table of `docs/ACCURACY.md`: 64 cases per family, 2^17 samples per strategy.
#[test]
#[ignore = "the report: about four minutes in release"]
fn shape_accuracy_report() {
    for (title, options) in [
        ("default: HorizonMode::Clip", ShadeOptions::default()),
        (
            "HorizonMode::SphereTable: the equivalent sphere through the table's sphere channel",
            ShadeOptions { horizon: HorizonMode::SphereTable, ..ShadeOptions::default() },
        ),
    ] {
        println!(
            "\n{title}\n\n| shape | family | GGX lobe p90 | GGX lobe max | Lambert p90 | Lambert max | truth σ p90 | \
             16-gon twin p90 | 16-gon twin max |"
        );
        println!("|---|---|---:|---:|---:|---:|---:|---:|---:|");
        for kind in SHAPES {
            for family in FAMILIES {
                let (g90, gmax, l90, lmax, s90, t90, tmax) = family_stats(kind, family, 64, 1 << 17, options);
                let twin = |x: f64| if x.is_nan() { "—".to_string() } else { pct(x) };
                println!(
                    "| {kind} | {family} | {} | {} | {} | {} | {} | {} | {} |",
                    pct(g90),
                    pct(gmax),
                    pct(l90),
                    pct(lmax),
                    pct(s90),
                    twin(t90),
                    twin(tmax)
                );
            }
        }
    }
    println!("\ntrue disk vs octagon, mean GGX lobe error (64 disks per family, 2^17 samples)\n");
    println!("| family | true disk | octagon |\n|---|---:|---:|");
    for family in FAMILIES {
        let (d, o) = disk_and_octagon_errors(family, 64, 1 << 17);
        println!("| {family} | {} | {} |", pct(d), pct(o));
    }
}

/// The polygon ltc-render builds for a disk (`ltc_render::scene::disk_polygon`, restated here:
/// ltc-core cannot depend on ltc-render): the regular n-gon with the disk's area, mapped onto the
/// ellipse `(center, u, v)` (an affine map keeps the area ratio).
fn area_preserving_ngon(center: Vec3, u: Vec3, v: Vec3, n: usize) -> Polygon {
    let k = n as f32;
    let rr = (std::f32::consts::TAU / (k * (std::f32::consts::TAU / k).sin())).sqrt();
    let v: Vec<Vec3> = (0..n)
        .map(|i| {
            let phi = std::f32::consts::TAU * i as f32 / k;
            center + rr * (phi.cos() * u + phi.sin() * v)
        })
        .collect();
    Polygon::new(&v)
}

#[test]
fn true_disk_against_the_octagon() {
    // The disk corpus of every family (ellipses included: an affine image of the area-preserving
    // octagon keeps the ellipse's area), shaded as the true disk (`shade_shape`) and as ltc-render's
    // octagon (`shade`, exact clipping), both through the same table, both against the Monte Carlo
    // of the true disk; 16 cases per family, 2^15 samples.
    let mut failures = Vec::new();
    for family in FAMILIES {
        let (d, o) = disk_and_octagon_errors(family, 16, 1 << 15);
        eprintln!("{family:<22} mean GGX lobe error: true disk {}  octagon {}", pct(d), pct(o));
        // Far from the horizon both are the table's own fit error and differ by less than the
        // truth's noise (measured: ordinary 0.4193% vs 0.4189%): a tie within 2% of the error
        // (+1e-6 for the tiny family's zeros) counts as "at least as accurate".
        if d.is_nan() || d > 1.02 * o + 1e-6 {
            failures.push(format!("{family}: true disk {d} vs octagon {o}"));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// Mean GGX lobe errors `(true disk, octagon)` over `n` disks of `family`.
fn disk_and_octagon_errors(family: &str, n: usize, samples: usize) -> (f64, f64) {
    let table = ltc_core::defaults::ggx();
    let tables = Tables { ggx: table, diffuse: None };
    let (mut sd, mut so) = (0.0, 0.0);
    for (i, case) in corpus("disk", family, n, 2000 + n as u64).iter().enumerate() {
        let Shape::Disk(disk) = case.light.shape else { unreachable!() };
        let oct = area_preserving_ngon(disk.center(), disk.axis_u(), disk.axis_v(), 8);
        let metal = Material { base_color: Vec3::ONE, metallic: 1.0, roughness: case.roughness, dielectric_f0: 0.04 };
        let p = point(case.cos_view);
        let d = f64::from(shade_shape(&p, &case.light, &metal, tables, ShadeOptions::default()).specular.x);
        let o_light = PolygonLight { polygon: oct, radiance: Vec3::ONE, two_sided: false };
        let o = f64::from(shade(&p, &o_light, &metal, tables, ShadeOptions::default()).specular.x);
        let wo = view_dir(f64::from(case.cos_view));
        let ggx = Ggx::from_roughness(f64::from(case.roughness));
        let gt = shape_integral(&ggx, wo, &local(&case.light).to_f64(), false, samples, i as u64);
        let albedo = directional_albedo(&ggx, wo, samples, i as u64 + 100).value;
        sd += (d - gt.value).abs() / albedo;
        so += (o - gt.value).abs() / albedo;
    }
    (sd / n as f64, so / n as f64)
}

#[test]
fn degenerate_shapes_are_typed_errors() {
    let nan = f32::NAN;
    let is = |r: Result<_, LtcError>, f: fn(&ShapeError) -> bool| matches!(r, Err(LtcError::Shape(ref e)) if f(e));
    assert!(is(Disk::try_new(Vec3::ZERO, Vec3::X, Vec3::X).map(|_| ()), |e| matches!(
        e,
        ShapeError::DegenerateAxes { .. }
    )));
    assert!(is(Disk::try_new(Vec3::ZERO, Vec3::ZERO, Vec3::Y).map(|_| ()), |e| matches!(
        e,
        ShapeError::DegenerateAxes { .. }
    )));
    assert!(is(Disk::try_new(Vec3::splat(nan), Vec3::X, Vec3::Y).map(|_| ()), |e| matches!(
        e,
        ShapeError::NonFinite { .. }
    )));
    assert!(is(Disk::try_new(Vec3::ZERO, Vec3::X * f32::INFINITY, Vec3::Y).map(|_| ()), |e| matches!(
        e,
        ShapeError::NonFinite { .. }
    )));
    assert!(is(Disk::try_circle(Vec3::ZERO, Vec3::Z, 0.0).map(|_| ()), |e| matches!(e, ShapeError::Radius { .. })));
    assert!(is(Disk::try_circle(Vec3::ZERO, Vec3::ZERO, 1.0).map(|_| ()), |e| matches!(
        e,
        ShapeError::DegenerateAxes { .. }
    )));
    assert!(is(Sphere::try_new(Vec3::ZERO, 0.0).map(|_| ()), |e| matches!(e, ShapeError::Radius { .. })));
    assert!(is(Sphere::try_new(Vec3::ZERO, -1.0).map(|_| ()), |e| matches!(e, ShapeError::Radius { .. })));
    assert!(is(Sphere::try_new(Vec3::ZERO, nan).map(|_| ()), |e| matches!(e, ShapeError::NonFinite { .. })));
    assert!(is(Line::try_new(Vec3::X, Vec3::X, 0.1).map(|_| ()), |e| matches!(e, ShapeError::ZeroLength { .. })));
    assert!(is(Line::try_new(Vec3::ZERO, Vec3::X, 0.0).map(|_| ()), |e| matches!(e, ShapeError::Radius { .. })));
    assert!(is(Tube::try_new(Vec3::ZERO, Vec3::new(nan, 0.0, 0.0), 0.1).map(|_| ()), |e| matches!(
        e,
        ShapeError::NonFinite { .. }
    )));
    assert!(is(Tube::try_new(Vec3::splat(1e6), Vec3::splat(1e6), 0.1).map(|_| ()), |e| matches!(
        e,
        ShapeError::ZeroLength { .. }
    )));
    // The point inside the emitter: typed from try_, finite (the whole hemisphere) from shade.
    let table = ltc_core::defaults::ggx();
    let tables = Tables { ggx: table, diffuse: None };
    let p = point(0.6);
    let m = Material::default();
    for shape in [
        Shape::Sphere(Sphere::new(Vec3::new(0.1, 0.0, 0.2), 1.0)),
        Shape::Tube(Tube::new(Vec3::new(-1.0, 0.0, 0.1), Vec3::new(1.0, 0.0, 0.1), 0.5)),
        Shape::Line(Line::new(Vec3::new(-1.0, 0.0, 0.01), Vec3::new(1.0, 0.0, 0.01), 0.05)),
    ] {
        let light = ShapeLight { shape, radiance: Vec3::ONE, two_sided: false };
        assert!(
            matches!(
                try_shade_shape(&p, &light, &m, tables, ShadeOptions::default()),
                Err(LtcError::Shape(ShapeError::PointInside { .. }))
            ),
            "{shape:?}"
        );
        let s = shade_shape(&p, &light, &m, tables, ShadeOptions::default());
        // Lambert inside an emitter of radiance 1: the diffuse albedo exactly.
        assert!((s.diffuse - m.diffuse_color()).abs().max_element() < 1e-6, "{s:?}");
        assert!(s.total().is_finite() && s.specular.min_element() > 0.0);
    }
    // Invalid shading inputs are the polygon path's errors.
    let light =
        ShapeLight { shape: Shape::Sphere(Sphere::new(Vec3::Z * 3.0, 1.0)), radiance: Vec3::ONE, two_sided: false };
    let bad = ShadingPoint { normal: Vec3::ZERO, ..p };
    assert!(matches!(
        try_shade_shape(&bad, &light, &m, tables, ShadeOptions::default()),
        Err(LtcError::OutOfRange { .. })
    ));
    let neg = ShapeLight { radiance: -Vec3::ONE, ..light };
    assert!(matches!(try_shade_shape(&p, &neg, &m, tables, ShadeOptions::default()), Err(LtcError::OutOfRange { .. })));
}

#[test]
fn hard_cases() {
    let table = ltc_core::defaults::ggx();
    let tables = Tables { ggx: table, diffuse: None };
    let m = Material::default();
    let p = point(0.7);
    let sh = |shape: Shape, two_sided: bool| {
        shade_shape(&p, &ShapeLight { shape, radiance: Vec3::ONE, two_sided }, &m, tables, ShadeOptions::default())
    };
    // A disk seen edge-on (the point on its plane) gives 0, one- or two-sided.
    let edge_on = Disk::new(Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.5, 0.0, 0.0), Vec3::new(0.0, 0.0, 0.5));
    assert_eq!(sh(Shape::Disk(edge_on), true).total(), Vec3::ZERO);
    // Behind a one-sided disk: 0; two-sided: the same as the flipped disk in front.
    let front = Disk::circle(Vec3::Z, -Vec3::Z, 0.5);
    let back = Disk::circle(Vec3::Z, Vec3::Z, 0.5);
    assert_eq!(sh(Shape::Disk(back), false).total(), Vec3::ZERO);
    assert_eq!(sh(Shape::Disk(back), true), sh(Shape::Disk(front), false));
    // A disk touching the point (its plane through it, the point on its rim) and nearly so.
    for gap in [0.0, 1e-7, 1e-4] {
        let d = Disk::circle(Vec3::new(0.5, 0.0, gap), -Vec3::Z, 0.5);
        let s = sh(Shape::Disk(d), false);
        assert!(s.total().is_finite() && s.total().min_element() >= 0.0, "{gap}: {s:?}");
    }
    // A large disk just above the point covers the hemisphere: Lambert ≈ the albedo.
    let s = sh(Shape::Disk(Disk::circle(Vec3::Z * 1e-3, -Vec3::Z, 100.0)), false);
    assert!((s.diffuse.x - 0.8).abs() < 1e-3, "{s:?}");
    // A tube seen end-on: its near cap is all the point sees (the cap's cone contains the body's
    // and the far cap's), so it shades as the sphere at the near end, exactly; and just off the
    // axis's extension (the outline polygon) nearly so.
    let tube = Tube::new(Vec3::new(0.0, 0.0, 2.0), Vec3::new(0.0, 0.0, 4.0), 0.3);
    let s = sh(Shape::Tube(tube), false);
    let sphere = sh(Shape::Sphere(Sphere::new(Vec3::new(0.0, 0.0, 2.0), 0.3)), false);
    assert!(s.total().is_finite() && s == sphere, "{s:?} {sphere:?}");
    let off = Tube::new(Vec3::new(0.31, 0.0, 2.0), Vec3::new(0.31, 0.0, 4.0), 0.3);
    let s = sh(Shape::Tube(off), false);
    let sphere = sh(Shape::Sphere(Sphere::new(Vec3::new(0.31, 0.0, 2.0), 0.3)), false);
    // The far cap and the body peek out by a sliver; the near cap's 6-point arc keeps its area.
    assert!((s.diffuse.x / sphere.diffuse.x - 1.0).abs() < 0.03, "{s:?} {sphere:?}");
    // A line seen end-on subtends nothing.
    let line = Line::new(Vec3::new(0.0, 0.0, 2.0), Vec3::new(0.0, 0.0, 4.0), 0.01);
    assert!(sh(Shape::Line(line), false).total().max_element() < 1e-6);
    // Shapes wholly below the horizon give 0.
    for shape in [
        Shape::Sphere(Sphere::new(Vec3::new(0.0, 0.0, -2.0), 1.0)),
        Shape::Tube(Tube::new(Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 0.0, -1.0), 0.5)),
        Shape::Line(Line::new(Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 0.0, -1.0), 0.5)),
    ] {
        assert!(sh(shape, false).total().max_element() < 1e-6, "{shape:?}");
    }
}

#[test]
fn fuzzed_shapes_never_give_nan_inf_or_negative() {
    let table = ltc_core::defaults::ggx();
    let tables = Tables { ggx: table, diffuse: None };
    let mut r = Pcg32::new(99, 1);
    let mut f = |lo: f32, hi: f32| lo + (hi - lo) * r.next_f32();
    for i in 0..40_000 {
        let scale = 10f32.powf(f(-4.0, 4.0));
        let c = scale * Vec3::new(f(-1.0, 1.0), f(-1.0, 1.0), f(-1.0, 1.0));
        let size = scale * 10f32.powf(f(-4.0, 2.0));
        let d = Vec3::new(f(-1.0, 1.0), f(-1.0, 1.0), f(-1.0, 1.0));
        let e = Vec3::new(f(-1.0, 1.0), f(-1.0, 1.0), f(-1.0, 1.0));
        let shape = match i % 4 {
            0 => Disk::try_new(c, size * d, size * e).map(Shape::Disk),
            1 => Sphere::try_new(c, size).map(Shape::Sphere),
            2 => Line::try_new(c - size * d, c + size * d, size * f(1e-4, 1.0)).map(Shape::Line),
            _ => Tube::try_new(c - size * d, c + size * d, size * f(1e-3, 1.0)).map(Shape::Tube),
        };
        let Ok(shape) = shape else { continue };
        let n = Vec3::new(f(-1.0, 1.0), f(-1.0, 1.0), f(-1.0, 1.0)).normalize_or(Vec3::Z);
        let mut v = Vec3::new(f(-1.0, 1.0), f(-1.0, 1.0), f(-1.0, 1.0)).normalize_or(Vec3::Z);
        if v.dot(n) < 0.0 {
            v = -v;
        }
        let p = ShadingPoint { position: Vec3::ZERO, normal: n, view: v };
        let m = Material {
            base_color: Vec3::splat(f(0.0, 1.0)),
            metallic: f(0.0, 1.0),
            roughness: f(0.0, 1.0),
            dielectric_f0: 0.04,
        };
        let light = ShapeLight { shape, radiance: Vec3::ONE, two_sided: i % 8 < 4 };
        for horizon in [HorizonMode::Clip, HorizonMode::SphereTable] {
            let s = shade_shape(&p, &light, &m, tables, ShadeOptions { horizon, ..ShadeOptions::default() });
            let t = s.total();
            assert!(
                t.is_finite() && s.specular.min_element() >= 0.0 && s.diffuse.min_element() >= 0.0,
                "{light:?} {p:?} {m:?}: {s:?}"
            );
            // An LTC integral is at most 1: the output at most radiance × (norm + albedo) ≤ 2.
            assert!(t.max_element() <= 2.0, "{light:?} {p:?}: {s:?}");
        }
    }
}
