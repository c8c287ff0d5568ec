//! Shared helpers of the ltc-core integration tests: representative LTCs, polygon generators in the
//! local frame, the f64 twins of the f32 inputs, and small statistics.
//!
//! Every integration test file is its own crate and uses a different subset of these helpers.
#![allow(dead_code)]

use glam::{DMat3, DVec3, Mat3, Vec3};
use ltc_core::{EdgeMode, Ltc, LtcF64, LtcTable, TableBrdf};
use std::f32::consts::TAU;

/// A named LTC used across the families.
#[derive(Clone, Copy, Debug)]
pub struct NamedLtc {
    /// For messages.
    pub name: &'static str,
    /// The f32 runtime LTC.
    pub ltc: Ltc,
}

impl NamedLtc {
    /// The f64 reference twin built from the *same* `M⁻¹` the f32 path uses, so that the comparison
    /// measures the f32 evaluation only, not the rounding of a matrix inversion.
    #[must_use]
    pub fn f64(&self) -> LtcF64 {
        ltc64(&self.ltc)
    }
}

/// [`LtcF64`] from the f32 inverse, widened exactly.
#[must_use]
pub fn ltc64(l: &Ltc) -> LtcF64 {
    LtcF64::from_inverse(l.inv_m.as_dmat3()).expect("test LTCs are invertible")
}

/// The representative LTCs: Lambert, fit-like isotropic lobes from near-mirror to rough (the
/// paper's `[[m11,0,m13],[0,m22,0],[0,0,1]]`), and two general skewed ones with every coupling the
/// tables can hold (and one they cannot: a T2 coupling, which no table produces but `Ltc` allows).
#[must_use]
pub fn representative_ltcs() -> Vec<NamedLtc> {
    let iso = |name, a: f32, b: f32, c: f32| NamedLtc { name, ltc: Ltc::try_isotropic(a, b, c).unwrap() };
    vec![
        NamedLtc { name: "identity", ltc: Ltc::IDENTITY },
        iso("near-mirror", 1e-4, 1e-4, 0.0),
        iso("glossy", 0.02, 0.03, 0.0),
        iso("glossy-grazing", 0.05, 0.1, 0.6),
        iso("rough", 1.0, 0.95, 0.1),
        NamedLtc {
            name: "skewed",
            ltc: Ltc::try_from_matrix(Mat3::from_cols(
                Vec3::new(0.4, 0.0, 0.1),
                Vec3::new(0.0, 0.6, 0.0),
                Vec3::new(0.3, 0.0, 1.0),
            ))
            .unwrap(),
        },
        NamedLtc {
            name: "skewed-general",
            ltc: Ltc::try_from_matrix(Mat3::from_cols(
                Vec3::new(0.3, 0.1, -0.2),
                Vec3::new(-0.1, 0.5, 0.05),
                Vec3::new(0.6, 0.2, 1.0),
            ))
            .unwrap(),
        },
    ]
}

/// Widens vertices exactly.
#[must_use]
pub fn to_f64(v: &[Vec3]) -> Vec<DVec3> {
    v.iter().map(|x| x.as_dvec3()).collect()
}

/// A unit vector from spherical angles (polar from +z, azimuth from +x).
#[must_use]
pub fn dir(theta: f32, phi: f32) -> Vec3 {
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    Vec3::new(st * cp, st * sp, ct)
}

/// An orthonormal pair spanning the plane with unit normal `n`, ordered so that `e1 × e2 = n`.
#[must_use]
pub fn plane_axes(n: Vec3) -> (Vec3, Vec3) {
    let helper = if n.x.abs() < 0.9 { Vec3::X } else { Vec3::Y };
    let e1 = helper.cross(n).normalize();
    let e2 = n.cross(e1);
    (e1, e2)
}

/// A star-shaped polygon around `center` in the plane with front normal `front`: vertex `i` at
/// angle `phase + 2πi/n` and radius `radii[i % radii.len()]`. Counter-clockwise seen from the front
/// (ltc's winding). `radii = [r]` gives a regular n-gon (convex); alternating radii a concave star.
#[must_use]
pub fn star(center: Vec3, front: Vec3, radii: &[f32], n: usize, phase: f32) -> Vec<Vec3> {
    let (e1, e2) = plane_axes(front.normalize());
    (0..n)
        .map(|i| {
            let phi = phase + TAU * i as f32 / n as f32;
            center + radii[i % radii.len()] * (phi.cos() * e1 + phi.sin() * e2)
        })
        .collect()
}

/// A star-shaped polygon whose front faces the origin (its front normal points from `center`
/// towards the origin, tilted by `tilt` radians about an axis in the plane).
#[must_use]
pub fn facing_star(center: Vec3, tilt: f32, radii: &[f32], n: usize, phase: f32) -> Vec<Vec3> {
    let to_origin = -center.normalize();
    let (a, _) = plane_axes(to_origin);
    let front = Mat3::from_axis_angle(a, tilt) * to_origin;
    star(center, front, radii, n, phase)
}

/// Rotation about the local normal `z`.
#[must_use]
pub fn rotate_z(v: &[Vec3], angle: f32) -> Vec<Vec3> {
    let r = Mat3::from_rotation_z(angle);
    v.iter().map(|x| r * *x).collect()
}

/// Number of vertices with `z ≤ 0` (what [`ltc_core::clip_to_horizon`] counts as below).
#[must_use]
pub fn below(v: &[Vec3]) -> usize {
    v.iter().filter(|x| x.z <= 0.0).count()
}

/// `|a − b|`, and `|a − b| / |b|` (∞ when `b = 0 ≠ a`).
#[must_use]
pub fn errors(a: f64, b: f64) -> (f64, f64) {
    let abs = (a - b).abs();
    let rel = if abs == 0.0 { 0.0 } else { abs / b.abs() };
    (abs, rel)
}

/// Running maxima of the absolute and relative error of one family, for the eprintln reports.
#[derive(Clone, Debug, Default)]
pub struct Worst {
    /// Largest absolute error.
    pub abs: f64,
    /// Where the largest absolute error happened.
    pub abs_at: String,
    /// Largest relative error.
    pub rel: f64,
    /// Where the largest relative error happened.
    pub rel_at: String,
    /// Largest `|error| / (U32 · S)` (see [`condition`]).
    pub ratio: f64,
    /// Cases seen.
    pub cases: usize,
}

impl Worst {
    /// Records one comparison of `got` against the reference `want`, whose f32 condition is `s`.
    pub fn add(&mut self, got: f64, want: f64, s: f64, at: impl Fn() -> String) {
        let (abs, rel) = errors(got, want);
        self.cases += 1;
        if abs > 0.0 {
            self.ratio = self.ratio.max(abs / (U32 * s));
        }
        if abs > self.abs {
            self.abs = abs;
            self.abs_at = format!("{} S={s:.3e}", at());
        }
        if rel > self.rel {
            self.rel = rel;
            self.rel_at = at();
        }
    }

    /// Prints `family: max abs …, max rel … at …` to stderr (run with `--nocapture` to see it).
    pub fn report(&self, family: &str) {
        eprintln!(
            "{family}: {} cases, max abs error {:.3e} ({}), max rel error {:.3e} ({}), max error/(u·S) {:.3}",
            self.cases, self.abs, self.abs_at, self.rel, self.rel_at, self.ratio
        );
    }
}

/// The f32 integral and its f64 reference on the same (widened) vertices.
#[must_use]
pub fn integrate_both(l: &NamedLtc, v: &[Vec3]) -> (f64, f64) {
    (f64::from(l.ltc.integrate(v, EdgeMode::Exact)), l.f64().integrate(&to_f64(v)))
}

/// A table whose every cell holds the LTC with inverse `inv` (packed `(m00, m20, m02, m22)`, see
/// [`ltc_core::table`]), norm 1, no Fresnel, and the exact sphere channel.
#[must_use]
pub fn constant_table(inv: [f32; 4], n: usize) -> LtcTable {
    let mut t = LtcTable::identity(TableBrdf::Ggx, n);
    let mag: Vec<[f32; 4]> = t.mag_plane().to_vec();
    t = LtcTable::try_new(TableBrdf::Ggx, n, vec![inv; n * n], mag).unwrap();
    t
}

/// Packed `(m00, m20, m02, m22)` of the inverse of the isotropic LTC `(m11, m22, m13)`, divided by
/// its middle entry as the tables store it.
#[must_use]
pub fn packed_isotropic_inverse(m11: f32, m22: f32, m13: f32) -> [f32; 4] {
    let inv: DMat3 = Ltc::try_isotropic(m11, m22, m13).unwrap().m.as_dmat3().inverse();
    let s = inv.y_axis.y;
    [(inv.x_axis.x / s) as f32, (inv.x_axis.z / s) as f32, (inv.z_axis.x / s) as f32, (inv.z_axis.z / s) as f32]
}

/// f32 unit roundoff (half an ulp of 1).
pub const U32: f64 = f32::EPSILON as f64 / 2.0;

/// The first-order condition number `S` of [`Ltc::integrate`] on `v` in f32, in units of the unit
/// roundoff: the f32 result is expected within `K · U32 · S` of the exact one for a small `K`.
///
/// Model (all in f64, on the same clipped, transformed polygon the f32 path builds):
/// * vertex `i` of `M⁻¹P` carries a relative direction error `c_i · u` with
///   `c_i = 1 + (1 + e)·‖|M⁻¹|·|v_i|‖ / ‖M⁻¹ v_i‖` (componentwise rounding of the product, then
///   the normalization), `e` = `input_ulps`, the relative error the vertices already carry (0 for
///   exact inputs; a few for vertices that went through a frame change in f32);
/// * a horizon crossing `p = w_a a + w_b b` (`w_a = −b_z/(a_z − b_z)`, `w_b = a_z/(a_z − b_z)`, as
///   `clip_to_horizon` computes it) carries `c_p = (w_a |a| (4 + c_a) + w_b |b| (4 + c_b)) / |p|`:
///   ≤ 2u in each weight (a sum of same-sign terms, then a division), u in each product, u in the
///   sum, and the inherited errors of both ends, relative to `|p|`;
/// * moving an endpoint of an edge of angle `θ` by `δ` moves its term `θ n̂ / 2π` by at most
///   `δ · θ / sin θ · θ / 2π`: `θ δ/2π` for short edges (neighbouring edges share the moved vertex,
///   so only the change of the enclosed region, of order the edge length, survives) and the
///   rotation `δ / sin θ` of the great circle for near-antipodal ones;
/// * each term's own rounding (cross product of `a` and `b − a`, atan2, the ratio) is a few `u`
///   relative to the term, which is already counted by `c ≥ 1`.
///
/// `S = Σ_edges (c_a + c_b) · θ² / sin θ / 2π`.
#[must_use]
pub fn condition(inv_m: Mat3, v: &[Vec3], input_ulps: f64) -> f64 {
    let pts: Vec<(DVec3, f64)> = v.iter().map(|x| (x.as_dvec3(), input_ulps)).collect();
    condition_of(inv_m, pts)
}

/// [`condition`] for the shading path ([`ltc_core::shade::integrate_light`] with
/// [`ltc_core::HorizonMode::Clip`]), which clips the local polygon at the surface's horizon before
/// the LTC transform: the crossing points of that first clip carry `c_p` as above.
#[must_use]
pub fn condition_shade(inv_m: Mat3, v: &[Vec3], input_ulps: f64) -> f64 {
    let pts: Vec<(DVec3, f64)> = v.iter().map(|x| (x.as_dvec3(), input_ulps)).collect();
    condition_of(inv_m, clip_with_condition(&pts))
}

/// f64 Sutherland–Hodgman, as `clip_to_horizon`, carrying every vertex's relative error (in u).
fn clip_with_condition(pts: &[(DVec3, f64)]) -> Vec<(DVec3, f64)> {
    let n = pts.len();
    let mut out = Vec::new();
    for i in 0..n {
        let (a, ca) = pts[i];
        let (b, cb) = pts[(i + 1) % n];
        if a.z > 0.0 {
            out.push((a, ca));
        }
        if (a.z > 0.0) != (b.z > 0.0) {
            let (wa, wb) = (-b.z / (a.z - b.z), a.z / (a.z - b.z));
            let mut p = wa * a + wb * b;
            p.z = 0.0;
            let cp = (wa * a.length() * (4.0 + ca) + wb * b.length() * (4.0 + cb)) / p.length();
            out.push((p, if cp.is_finite() { cp } else { 1.0 }));
        }
    }
    out
}

fn condition_of(inv_m: Mat3, pts: Vec<(DVec3, f64)>) -> f64 {
    let m = inv_m.as_dmat3();
    let abs_m = DMat3::from_cols(m.x_axis.abs(), m.y_axis.abs(), m.z_axis.abs());
    let pts: Vec<(DVec3, f64)> = pts
        .into_iter()
        .map(|(x, e)| {
            let t = m * x;
            let c = 1.0 + (1.0 + e) * (abs_m * x.abs()).length() / t.length();
            (t, if c.is_finite() { c } else { 1.0 })
        })
        .collect();
    let out = clip_with_condition(&pts);
    if out.len() < 3 {
        return 0.0;
    }
    let mut s = 0.0;
    for i in 0..out.len() {
        let (a, ca) = out[i];
        let (b, cb) = out[(i + 1) % out.len()];
        let (a, b) = (a.normalize_or_zero(), b.normalize_or_zero());
        let sin = a.cross(b).length();
        let theta = sin.atan2(a.dot(b));
        let amp = if sin > 0.0 { theta * theta / sin } else { theta };
        s += (ca + cb) * amp;
    }
    s / std::f64::consts::TAU
}

/// The f64 reference of the shading path on local vertices: clip at the surface's horizon, then
/// [`LtcF64::integrate`] (which clips at the cosine's horizon), with the facing rule of
/// [`ltc_core::shade::integrate_light`].
#[must_use]
pub fn shade_reference(l: &LtcF64, local: &[DVec3], facing: f32, two_sided: bool) -> f64 {
    if facing == 0.0 || (!two_sided && facing < 0.0) {
        return 0.0;
    }
    let above = ltc_core::polygon::clip_to_horizon_f64(local);
    (f64::from(facing) * l.integrate(&above)).max(0.0)
}

/// Asserts `|got − want| ≤ k · U32 · S` (see [`condition`]) and records the comparison.
#[track_caller]
pub fn check(worst: &mut Worst, got: f64, want: f64, s: f64, k: f64, what: impl Fn() -> String) {
    assert!(got.is_finite(), "non-finite result {got} for {}", what());
    let bound = k * U32 * s;
    assert!(
        (got - want).abs() <= bound,
        "{}: f32 {got:e} vs f64 {want:e}, error {:e} > bound {bound:e}",
        what(),
        (got - want).abs()
    );
    worst.add(got, want, s, what);
}

/// Compares the f32 [`Ltc::integrate`] with the f64 reference on the same vertices under the
/// condition model with `k` (each family says why its `k`).
#[track_caller]
pub fn check_integrate(worst: &mut Worst, l: &NamedLtc, v: &[Vec3], k: f64, what: impl Fn() -> String) -> f64 {
    let (a, b) = integrate_both(l, v);
    let s = condition(l.ltc.inv_m, v, 0.0);
    check(worst, a, b, s, k, || format!("{} / {}", l.name, what()));
    // The default edge integral (the θ/sin θ polynomial) on the same vertices: its own relative
    // error per edge term is ≤ 2.6e-7 ≈ 4.4u (edge.rs tests), so it gets 5 more units of u·S.
    let poly = f64::from(l.ltc.integrate(v, EdgeMode::Polynomial));
    check(worst, poly, b, s, k + 5.0, || format!("{} / {} (polynomial edges)", l.name, what()));
    b
}

/// Family 1's polygons: for every `n` in 3..=16, a convex regular n-gon and (n ≥ 6) a concave
/// star, shifted vertically so that exactly `k` vertices lie below the horizon, for every k in
/// 0..=n; plus the 16-vertex comb whose clipping reaches [`ltc_core::MAX_CLIPPED_VERTICES`].
#[must_use]
pub fn horizon_family() -> Vec<(String, Vec<Vec3>)> {
    let mut out = Vec::new();
    // A steep plane (front mostly horizontal, towards the origin) so that the vertices spread in z.
    let center = Vec3::new(1.5, -0.2, 0.0);
    let front = Vec3::new(-1.0, 0.3, 0.35).normalize();
    for n in 3..=16 {
        for concave in [false, true] {
            if concave && n < 6 {
                continue;
            }
            let radii: &[f32] = if concave { &[1.0, 0.4] } else { &[1.0] };
            let base = star(center, front, radii, n, 0.37);
            let mut z: Vec<f32> = base.iter().map(|v| v.z).collect();
            z.sort_by(f32::total_cmp);
            for k in 0..=n {
                let shift = match k {
                    0 => -z[0] + 0.1,
                    _ if k == n => -z[n - 1] - 0.1,
                    _ => -0.5 * (z[k - 1] + z[k]),
                };
                let v: Vec<Vec3> = base.iter().map(|p| *p + Vec3::new(0.0, 0.0, shift)).collect();
                assert_eq!(below(&v), k, "tie in z for n = {n}");
                out.push((format!("n={n} {} k={k}", if concave { "concave" } else { "convex" }), v));
            }
        }
    }
    let comb: Vec<Vec3> =
        (0..16).map(|i| Vec3::new(i as f32 - 7.5, 1.0, if i % 2 == 0 { 1.0 } else { -1.0 })).collect();
    out.push(("comb n=16 k=8".into(), comb));
    out
}

/// Family 7's tiny polygons: squares and triangles of solid angle ≈ `omega` sr at polar angles
/// 0..75° and several azimuths and distances, facing the origin.
#[must_use]
pub fn tiny_family(omega: f32) -> Vec<(String, Vec<Vec3>)> {
    let mut out = Vec::new();
    for (ti, theta) in [0.0_f32, 0.3, 0.7, 1.0, 1.309].into_iter().enumerate() {
        for phi in [0.0_f32, 0.8, 2.0, 4.0] {
            for dist in [1.0_f32, 100.0] {
                for n in [3usize, 4] {
                    // Area of the regular n-gon of circumradius r: n r² sin(2π/n)/2; Ω ≈ area/d².
                    // The plane is tilted by `tilt` from facing the origin: Ω ≈ area·cos(tilt)/d².
                    let tilt = 0.2 * ti as f32;
                    let area = omega * dist * dist / tilt.cos();
                    let r = (2.0 * area / (n as f32 * (TAU / n as f32).sin())).sqrt();
                    let v = facing_star(dist * dir(theta, phi), tilt, &[r], n, 0.1);
                    out.push((format!("θ={theta} φ={phi} d={dist} n={n}"), v));
                }
            }
        }
    }
    out
}

/// Family 7's huge polygons: quads and a triangle at height `h` spanning up to 10⁴·h, leaving a
/// band of ~1e-4 rad above the horizon uncovered.
#[must_use]
pub fn huge_family() -> Vec<(String, Vec<Vec3>)> {
    let mut out = Vec::new();
    for s in [1e2_f32, 1e3, 1e4] {
        for h in [1.0_f32, 0.01] {
            // Counter-clockwise seen from below: the front faces down, towards the origin.
            let q = [(-1.0, -1.0), (-1.0, 1.0), (1.0, 1.0), (1.0, -1.0)];
            out.push((
                format!("quad ±{s}h h={h}"),
                q.iter().map(|(x, y)| Vec3::new(x * s * h, y * s * h, h)).collect(),
            ));
            let tri = star(Vec3::new(0.0, 0.0, h), -Vec3::Z, &[2.0 * s * h], 3, 0.4);
            out.push((format!("triangle r={}h h={h}", 2.0 * s), tri));
        }
    }
    out
}

/// Σ over the edges of the clipped `M⁻¹P` of `|θ_i n̂_i · ẑ| / 2π` (f64): the mass a per-edge
/// relative error multiplies. Also returns the largest edge angle.
#[must_use]
pub fn edge_mass(inv_m: Mat3, v: &[Vec3]) -> (f64, f64) {
    let m = inv_m.as_dmat3();
    let t: Vec<DVec3> = v.iter().map(|x| m * x.as_dvec3()).collect();
    let c = ltc_core::polygon::clip_to_horizon_f64(&t);
    if c.len() < 3 {
        return (0.0, 0.0);
    }
    let (mut mass, mut max_theta) = (0.0_f64, 0.0_f64);
    for i in 0..c.len() {
        let (a, b) = (c[i].normalize_or_zero(), c[(i + 1) % c.len()].normalize_or_zero());
        let e = ltc_core::edge::edge_vector_f64(a, b);
        mass += e.z.abs();
        max_theta = max_theta.max(a.cross(b).length().atan2(a.dot(b)));
    }
    (mass / std::f64::consts::TAU, max_theta)
}

/// A fit-like synthetic GGX table (so that the shading tests do not move whenever the embedded
/// default tables are rebaked): cell `(t, a)` holds the isotropic
/// LTC with `m11 = α(1 + sin θ)`, `m22 = α`, `m13 = 0.6 sin θ (1 − r)`, `α = max(r², 1e-4)`, a norm
/// falling from 1 to 0.5 and a Fresnel term below it; the sphere channel is exact.
#[must_use]
pub fn synthetic_table(n: usize) -> LtcTable {
    let identity = LtcTable::identity(TableBrdf::Ggx, n);
    let mut inv = Vec::with_capacity(n * n);
    let mut mag = identity.mag_plane().to_vec();
    for t in 0..n {
        for a in 0..n {
            let r = a as f32 / (n - 1) as f32;
            let v = t as f32 / (n - 1) as f32;
            let cos = 1.0 - v * v;
            let sin = (1.0 - cos * cos).max(0.0).sqrt();
            let alpha = (r * r).max(1e-4);
            inv.push(packed_isotropic_inverse(alpha * (1.0 + sin), alpha, 0.6 * sin * (1.0 - r)));
            let norm = 1.0 - 0.5 * r * sin;
            mag[t * n + a][0] = norm;
            mag[t * n + a][1] = 0.1 * norm * sin;
        }
    }
    LtcTable::try_new(TableBrdf::Ggx, n, inv, mag).unwrap()
}

/// The local frame `(T1, T2, N)` of [`ltc_core::shade::shading_frame`] computed independently in
/// f64 (rows), with the same fallback tangent when the view is along the normal.
#[must_use]
pub fn frame_f64(n: Vec3, v: Vec3) -> DMat3 {
    let (n, v) = (n.as_dvec3(), v.as_dvec3());
    let t = v - n * n.dot(v);
    let t1 = if t.length_squared() > 1e-12 { t.normalize() } else { ltc_core::numerics::orthonormal_basis_f64(n).0 };
    DMat3::from_cols(t1, n.cross(t1), n).transpose()
}

/// A unit vector, uniform on the sphere.
pub fn random_unit(r: &mut ltc_core::rng::Pcg32) -> Vec3 {
    let z = 2.0 * r.next_f32() - 1.0;
    let phi = TAU * r.next_f32();
    let s = (1.0 - z * z).max(0.0).sqrt();
    Vec3::new(s * phi.cos(), s * phi.sin(), z)
}

/// `10^x` for `x` uniform in `[lo, hi]`.
pub fn log_uniform(r: &mut ltc_core::rng::Pcg32, lo: f32, hi: f32) -> f32 {
    10f32.powf(lo + (hi - lo) * r.next_f32())
}
