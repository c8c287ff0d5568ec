//! Edge integrals of the clamped cosine, the vector form factor, and the horizon-clipped sphere
//! approximation.
//!
//! The irradiance (form factor) of a polygon `P` with unit vertices `v_i` seen from the origin is
//! `E = 1/(2π) Σ_i θ_i · n̂_i · ẑ` (Lambert 1760; Arvo 1995 eq. 8, Heitz et al. 2016 eq. 11), where
//! `θ_i` is the angle of edge `(v_i, v_{i+1})` and `n̂_i` the unit normal of its great circle. The
//! vector `F = 1/(2π) Σ θ_i n̂_i` is the *vector form factor*.
//!
//! Sign: ltc's fronts are counter-clockwise seen from the front, so a polygon facing the origin
//! runs clockwise around it and `Σ θ_i n̂_i` (with `n̂_i = v_i × v_{i+1}`) points *away* from it;
//! [`form_factor_vector`] negates the sum so that a front-facing polygon gives `F·n > 0`.
//!
//! [`form_factor_z`] and [`form_factor_z_pair`] (the clipped path of [`crate::shade()`]) integrate
//! their edges in [`LANES`] f32 lanes, bit for bit the scalar edges: the same operations in the
//! same order, with correctly rounded vector square roots and divides.
//!
//! Twins: `ltc_edge_vector`, `ltc_edge_vector_fast`, `ltc_form_factor_vector`,
//! `ltc_sphere_form_factor` in `ltc.wgsl`.

use crate::batch::{F32x8, LANES, Vec3x8};
use crate::numerics::safe_sqrt;
use glam::{DVec3, Vec3};
use std::f32::consts::FRAC_1_PI;

/// `1 / (2π)`.
pub const INV_TWO_PI: f32 = 0.5 * FRAC_1_PI;

/// Exact edge vector `θ · (a × b)/|a × b|` for unit `a`, `b`, with `θ = atan2(|a×b|, a·b)`:
/// accurate for very short edges (θ/sin θ → 1) and up to near-antipodal ones, where the great
/// circle itself is undefined and only the length π of the result is meaningful.
#[inline]
#[must_use]
pub fn edge_vector(a: Vec3, b: Vec3) -> Vec3 {
    // a × (b − a) = a × b, but for a short edge its products are |b − a| small instead of O(1)
    // and cancelling: with a × b, lights of 1e-8 sr off the zenith came out 10× off (or negative).
    let c = a.cross(b - a);
    let s = c.length();
    let theta = s.atan2(a.dot(b));
    // θ / sin θ, with its limit 1 at s = 0 (coincident vertices contribute c = 0 anyway).
    let k = if s > 0.0 { theta / s } else { 1.0 };
    c * k
}

/// Coefficients of [`theta_over_sin`], lowest degree first: the degree-9 polynomial in
/// `x = 1 − cos θ` interpolating `θ / sin θ` at the Chebyshev nodes of `x ∈ [0, 1]` (θ ≤ 90°).
/// Relative error 1.3e-8 in exact arithmetic, about 1e-7 evaluated in f32; `C[0] = 1` is the
/// limit at `θ = 0`, so short edges need no special case. Shared by the scalar path, the batch
/// kernel ([`crate::batch`]) and the WGSL twin (`LTC_THETA_OVER_SIN`, checked by a naga test).
pub const THETA_OVER_SIN: [f32; 10] = [
    1.0,
    0.333_335_37,
    0.133_266_57,
    0.057_977_803,
    0.020_163_49,
    0.030_059_176,
    -0.033_552_997,
    0.050_975_76,
    -0.032_591_69,
    0.011_162_824,
];

/// `θ / sin θ` for `x = 1 − cos θ ∈ [0, 1]` by the polynomial [`THETA_OVER_SIN`], evaluated by
/// Estrin's scheme (pairs, then powers `x²`, `x⁴`, `x⁸`): 5 dependent steps instead of Horner's
/// 9 multiply-adds, which is what an edge integral waits on. The batch and WGSL twins use the same
/// order of operations.
#[inline(always)]
#[must_use]
pub fn theta_over_sin(x: f32) -> f32 {
    estrin9(x, THETA_OVER_SIN)
}

/// Estrin's scheme for the degree-9 polynomial with coefficients `c` (lowest first), for any
/// number type: the scalar [`theta_over_sin`] and the lane-wise `batch::theta_over_sin` share it.
#[inline(always)]
#[must_use]
pub fn estrin9<T>(x: T, c: [T; 10]) -> T
where
    T: Copy + std::ops::Add<Output = T> + std::ops::Mul<Output = T>,
{
    estrin9_by(x, c, |a, b, c| a * b + c)
}

/// [`estrin9`] with each `a b + c` step done by `madd` (the batched kernel passes a fused
/// multiply-add where the CPU has one).
#[inline(always)]
#[must_use]
pub fn estrin9_by<T>(x: T, c: [T; 10], madd: impl Fn(T, T, T) -> T) -> T
where
    T: Copy + std::ops::Mul<Output = T>,
{
    let x2 = x * x;
    let x4 = x2 * x2;
    let p01 = madd(c[1], x, c[0]);
    let p23 = madd(c[3], x, c[2]);
    let p45 = madd(c[5], x, c[4]);
    let p67 = madd(c[7], x, c[6]);
    let p89 = madd(c[9], x, c[8]);
    let p03 = madd(p23, x2, p01);
    let p47 = madd(p67, x2, p45);
    madd(madd(p89, x4, p47), x4, p03)
}

/// `θ / sin θ` over the whole range `cos θ ∈ [−1, 1]` without atan2, from `cos θ` and the
/// length `sin θ = |a × (b − a)|`: [`theta_over_sin`] of `1 − cos θ` for acute angles; for obtuse
/// ones, `π / sin θ − θ'/sin θ'` with the supplement `θ' = π − θ` (`sin θ' = sin θ`,
/// `1 − cos θ' = 1 + cos θ`). `π / sin θ ≥ π` and `θ'/sin θ' ≤ π/2`, so the difference loses at
/// most one bit, and near-antipodal edges keep the accuracy of `sin θ` itself (Exact's atan2 has
/// the same dependence). Branch-free: one polynomial at `1 − |cos θ|` (exactly `1 − cos θ` or
/// `1 + cos θ`) and a select — the sign of `cos θ` varies from edge to edge, and a mispredicted
/// branch cost more than the square root it saved. The WGSL twin has the same operations.
#[inline(always)]
#[must_use]
pub fn theta_over_sin_select(cos_theta: f32, sin_theta: f32) -> f32 {
    let g = theta_over_sin(1.0 - cos_theta.abs());
    // max(): coincident or zero vectors give sin θ = 0 with a zero cross product, 0·large = 0.
    let obtuse = std::f32::consts::PI / sin_theta.max(1e-30) - g;
    if cos_theta > 0.0 { g } else { obtuse }
}

/// The edge vector of [`edge_vector`] with `θ/sin θ` from [`theta_over_sin_select`] instead of
/// libm's atan2 and a divide: the same quality (relative error of `θ/sin θ` at most 2.6e-7 over the
/// whole range, measured in this module's tests) at a fraction of the cost. The default edge
/// integral ([`EdgeMode::Polynomial`]).
///
/// Twin: `ltc_edge_vector_poly` (WGSL).
#[inline]
#[must_use]
pub fn edge_vector_poly(a: Vec3, b: Vec3) -> Vec3 {
    // a × (b − a): see `edge_vector`.
    let c = a.cross(b - a);
    let d = a.dot(b);
    c * theta_over_sin_select(d, c.length())
}

/// `z` of [`edge_vector_poly`], bit for bit (the hot path of clipped integration, where only the
/// form factor's `z` is used; the compiler drops what `z` does not need).
#[inline(always)]
#[must_use]
pub fn edge_vector_poly_z(a: Vec3, b: Vec3) -> f32 {
    let c = a.cross(b - a);
    c.z * theta_over_sin_select(a.dot(b), c.length())
}

/// The fast cubic rational fit of `θ / sin θ` used by production shaders (Heitz & Hill 2017,
/// "Real-Time Line- and Disk-Light Shading", ltc_code `IntegrateEdgeVec`), with the obtuse
/// branch's `sin θ` taken from the cross product instead of `√(1 − x²)`. Its largest relative
/// error against the f64 [`edge_vector_f64`] (3e-6 over the whole range) is measured in this
/// module's tests.
#[inline]
#[must_use]
pub fn edge_vector_fast(a: Vec3, b: Vec3) -> Vec3 {
    let x = a.dot(b);
    // For x < 0, θ/sin θ = π/sin θ − θ'/sin θ with θ' = π − θ, the angle whose cosine is |x|.
    let v = fast_fit(x.abs());
    // a × (b − a), not a × b: see `edge_vector`.
    let c = a.cross(b - a);
    // sin θ = |c|, not √(1 − x²): near antipodal edges 1 − x² cancels to a few ulps (and the
    // shaders clamp it at 1e-7), so π/√(1 − x²) and the length |c| it multiplies disagreed and
    // the edge came out up to ~1.5× too long — integrals of a normalized lobe reached 1.29 (clip)
    // and 1.41 (sphere table). With |c| the product |c|·π/|c| is π to rounding, as in
    // `theta_over_sin_select`; max(): coincident vertices give c = 0, and 0·large = 0.
    let theta_sintheta = if x > 0.0 { v } else { std::f32::consts::PI / c.length().max(1e-30) - v };
    c * theta_sintheta
}

/// `θ/sin θ` of the fast cubic rational fit at `y = cos θ ≥ 0` (Heitz & Hill 2017; the fit
/// approximates θ/(2π sin θ), ×2π puts it in the units of `edge_vector`), for any number type:
/// [`edge_vector_fast`], its lane twin and the batch kernel's share it, in one order of
/// operations (so the lane twin is the scalar one to the bit).
#[inline(always)]
pub(crate) fn fast_fit<T>(y: T) -> T
where
    T: Copy + std::ops::Add<f32, Output = T> + std::ops::Mul<Output = T> + std::ops::Mul<f32, Output = T>,
    T: std::ops::Div<Output = T>,
{
    let p = (y * 0.014_520_6 + 0.496_515_5) * y + 0.854_398_5;
    let q = (y + 4.161_672_4) * y + 3.417_594;
    p * std::f32::consts::TAU / q
}

/// f64 twin of [`edge_vector`] for the reference path.
#[inline]
#[must_use]
pub fn edge_vector_f64(a: DVec3, b: DVec3) -> DVec3 {
    let c = a.cross(b);
    let s = c.length();
    let theta = s.atan2(a.dot(b));
    let k = if s > 0.0 { theta / s } else { 1.0 };
    c * k
}

/// Which edge integral to use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum EdgeMode {
    /// [`edge_vector_poly`]: exact quality (relative error ≤ 2.6e-7 over the whole range of
    /// angles, near-antipodal edges included) without libm's atan2. The default.
    #[default]
    Polynomial,
    /// [`edge_vector`]: libm's atan2, the reference.
    Exact,
    /// [`edge_vector_fast`]: the cubic rational fit of the authors' shaders, with `sin θ` from the
    /// cross product (relative error of `θ/sin θ` ≤ 3e-6 over the whole range, measured in this
    /// module's tests; the shaders' `√(1 − x²)` was off by 5e-3 and unbounded near antipodal edges).
    Fast,
}

impl EdgeMode {
    /// The edge vector of unit (or zero) `a`, `b` in this mode.
    #[inline(always)]
    #[must_use]
    pub fn edge_vector(self, a: Vec3, b: Vec3) -> Vec3 {
        match self {
            Self::Polynomial => edge_vector_poly(a, b),
            Self::Exact => edge_vector(a, b),
            Self::Fast => edge_vector_fast(a, b),
        }
    }
}

/// Vector form factor `F` of the polygon with (not necessarily unit) vertices `v` seen from the
/// origin; zero vertices are tolerated and contribute nothing. A front-facing polygon (see the
/// module docs) has `F` pointing towards it; `F.z` is its form factor to a surface with normal `ẑ`
/// if it lies entirely above the horizon.
#[must_use]
pub fn form_factor_vector(v: &[Vec3], mode: EdgeMode) -> Vec3 {
    // One loop per mode (the mode is not re-tested per edge).
    -INV_TWO_PI
        * match mode {
            EdgeMode::Polynomial => sum_edges(v, Vec3::ZERO, edge_vector_poly),
            EdgeMode::Exact => sum_edges(v, Vec3::ZERO, edge_vector),
            EdgeMode::Fast => sum_edges(v, Vec3::ZERO, edge_vector_fast),
        }
}

/// `z` of [`form_factor_vector`], bit for bit (the same sums in the same order), computing only
/// what `z` needs: the form factor to a surface with normal `ẑ` of a polygon wholly above the
/// horizon, i.e. the LTC integral of a clipped polygon.
#[must_use]
pub fn form_factor_z(v: &[Vec3], mode: EdgeMode) -> f32 {
    form_factor_z_pair(v, &[], mode).0
}

/// [`form_factor_z`] of two polygons at once, bit for bit: the specular and the diffuse lobe of
/// [`crate::shade()`]. With [`EdgeMode::Polynomial`] and [`EdgeMode::Fast`] the edges of both are
/// integrated [`LANES`] at a time: a quad light's 4 + 4 edges are one pass of vector
/// instructions instead of eight scalar edges, each with its own square roots and divides.
/// [`EdgeMode::Exact`] (libm's atan2) stays scalar.
#[must_use]
pub fn form_factor_z_pair(p: &[Vec3], q: &[Vec3], mode: EdgeMode) -> (f32, f32) {
    let fast = match mode {
        EdgeMode::Exact => {
            let exact = |v: &[Vec3]| -INV_TWO_PI * sum_edges(v, 0.0, |a, b| edge_vector(a, b).z);
            return (exact(p), exact(q));
        }
        EdgeMode::Polynomial => false,
        EdgeMode::Fast => true,
    };
    // Fewer than 3 vertices integrate to 0, as in `sum_edges`.
    let np = if p.len() < 3 { 0 } else { p.len() };
    let nq = if q.len() < 3 { 0 } else { q.len() };
    if np <= 4 && nq <= 4 {
        return small_pair(p, q, np, nq, fast);
    }
    // Vertex `i` of `p` then `q` (edge `i` starts there), each normalized once: pass `k`
    // normalizes vertices `k..k + LANES` and looks one pass ahead for its last edge's end, so
    // every edge's ends come from lanes already normalized (lane-wise normalization is the same
    // in every lane: the sums are those of normalizing each edge's ends, bit for bit).
    let total = np + nq;
    let unit = |k: usize| {
        let mut a = Vec3x8::default();
        for j in 0..LANES {
            let i = k + j;
            let v = if i < np {
                p[i]
            } else if i < total {
                q[i - np]
            } else {
                Vec3::ZERO
            };
            (a.x.0[j], a.y.0[j], a.z.0[j]) = (v.x, v.y, v.z);
        }
        a.normalize_or_zero()
    };
    let mut cur = unit(0);
    // The first vertices, where each polygon's last edge ends.
    let first_p = cur.lane(0);
    let mut first_q = if np < LANES { cur.lane(np) } else { Vec3::ZERO };
    let (mut sp, mut sq) = (0.0, 0.0);
    for k in (0..total).step_by(LANES) {
        let next = if k + LANES < total { unit(k + LANES) } else { Vec3x8::default() };
        if np >= k + LANES && np < k + 2 * LANES {
            first_q = next.lane(np - k - LANES);
        }
        let mut b = Vec3x8::default();
        for j in 0..LANES {
            let i = k + j;
            let e = if i + 1 == np {
                first_p
            } else if i + 1 == total {
                first_q
            } else if j + 1 < LANES {
                cur.lane(j + 1)
            } else {
                next.lane(0)
            };
            (b.x.0[j], b.y.0[j], b.z.0[j]) = (e.x, e.y, e.z);
        }
        let ez = edge_z_lanes(cur, b, fast);
        // Summed in the scalar loop's order.
        for j in 0..LANES.min(total - k) {
            if k + j < np {
                sp += ez.0[j];
            } else {
                sq += ez.0[j];
            }
        }
        cur = next;
    }
    (-INV_TWO_PI * sp, -INV_TWO_PI * sq)
}

/// [`form_factor_z_pair`] for two polygons of at most 4 vertices (`np`, `nq` ∈ {0, 3, 4}: the
/// common case of a triangle or quad light above both horizons): `p` in lanes 0–3, `q` in lanes
/// 4–7, each vertex normalized once and the edges' ends taken by rotating each half.
#[inline(always)]
fn small_pair(p: &[Vec3], q: &[Vec3], np: usize, nq: usize, fast: bool) -> (f32, f32) {
    let (u, ends) = small_pair_lanes(p, q, np, nq);
    let ez = edge_z_lanes(u, ends, fast);
    let (mut sp, mut sq) = (0.0, 0.0);
    for j in 0..np {
        sp += ez.0[j];
    }
    for j in 0..nq {
        sq += ez.0[j + 4];
    }
    (-INV_TWO_PI * sp, -INV_TWO_PI * sq)
}

/// [`form_factor_vector`] of two polygons at once, bit for bit (the same sums in the same
/// order): both lobes' unclipped vector form factors, the input of the sphere approximation
/// ([`crate::HorizonMode::Sphere`], [`crate::HorizonMode::SphereTable`]). Two polygons of at most
/// 4 vertices (a triangle or quad light) take one lane pass, as in [`form_factor_z_pair`];
/// larger ones and [`EdgeMode::Exact`] the scalar loop.
#[must_use]
pub fn form_factor_vector_pair(p: &[Vec3], q: &[Vec3], mode: EdgeMode) -> (Vec3, Vec3) {
    let fast = match mode {
        EdgeMode::Exact => return (form_factor_vector(p, mode), form_factor_vector(q, mode)),
        EdgeMode::Polynomial => false,
        EdgeMode::Fast => true,
    };
    let np = if p.len() < 3 { 0 } else { p.len() };
    let nq = if q.len() < 3 { 0 } else { q.len() };
    if np > 4 || nq > 4 {
        return (form_factor_vector(p, mode), form_factor_vector(q, mode));
    }
    let (u, ends) = small_pair_lanes(p, q, np, nq);
    let (c, k) = edge_lanes(u, ends, fast);
    let e = Vec3x8 { x: c.x * k, y: c.y * k, z: c.z * k };
    let (mut sp, mut sq) = (Vec3::ZERO, Vec3::ZERO);
    for j in 0..np {
        sp += e.lane(j);
    }
    for j in 0..nq {
        sq += e.lane(j + 4);
    }
    (-INV_TWO_PI * sp, -INV_TWO_PI * sq)
}

/// The lanes of [`small_pair`]: `p` in lanes 0–3 and `q` in lanes 4–7, normalized, and each
/// edge's end (its polygon's next vertex).
#[inline(always)]
fn small_pair_lanes(p: &[Vec3], q: &[Vec3], np: usize, nq: usize) -> (Vec3x8, Vec3x8) {
    let mut a = Vec3x8::default();
    for j in 0..4 {
        let (s, t) = (if j < np { p[j] } else { Vec3::ZERO }, if j < nq { q[j] } else { Vec3::ZERO });
        (a.x.0[j], a.y.0[j], a.z.0[j]) = (s.x, s.y, s.z);
        (a.x.0[j + 4], a.y.0[j + 4], a.z.0[j + 4]) = (t.x, t.y, t.z);
    }
    let u = a.normalize_or_zero();
    // The end of edge j is vertex j + 1 of its polygon: a rotation of each half by one, of 4 lanes
    // for a quad and of the first 3 for a triangle (lane 3 is then not summed).
    const QUAD: [usize; 4] = [1, 2, 3, 0];
    const TRI: [usize; 4] = [1, 2, 0, 3];
    let rotate = |x: F32x8| {
        let (rp, rq) = (if np == 3 { TRI } else { QUAD }, if nq == 3 { TRI } else { QUAD });
        let mut o = [0.0; LANES];
        for j in 0..4 {
            o[j] = x.0[rp[j]];
            o[j + 4] = x.0[rq[j] + 4];
        }
        F32x8(o)
    };
    (u, Vec3x8 { x: rotate(u.x), y: rotate(u.y), z: rotate(u.z) })
}

/// `z` of [`edge_vector_poly`] (`fast = false`) or of [`edge_vector_fast`] for unit (or zero)
/// `a`, `b`, lane-wise and bit for bit: the same operations in the same order (`+` and `×`
/// commuted where the lane type wants the vector first, which IEEE rounding does not see), and
/// `sqrt` and `/` are correctly rounded in vector form too. `1/sin θ` is computed only when
/// some lane's edge is obtuse (a uniform branch; most edges of a light are acute).
#[inline(always)]
fn edge_z_lanes(a: Vec3x8, b: Vec3x8, fast: bool) -> F32x8 {
    let (c, k) = edge_lanes(a, b, fast);
    c.z * k
}

/// [`edge_z_lanes`]'s two factors: the edge's `a × (b − a)` and its `θ/sin θ` (the edge vector
/// is their product, as in [`edge_vector_poly`] and [`edge_vector_fast`]).
#[inline(always)]
fn edge_lanes(a: Vec3x8, b: Vec3x8, fast: bool) -> (Vec3x8, F32x8) {
    let c = a.cross(b - a);
    let d = a.dot(b);
    let pos = d.gt(F32x8::splat(0.0));
    let g = if fast { fast_fit(d.abs()) } else { crate::batch::theta_over_sin(F32x8::splat(1.0) - d.abs()) };
    let k = if crate::batch::all(pos) {
        g
    } else {
        let sin = c.length_squared().sqrt().max(F32x8::splat(1e-30));
        pos.select(g, F32x8::splat(std::f32::consts::PI) / sin - g)
    };
    (c, k)
}

/// `Σ edge(v̂_i, v̂_{i+1})` over the closed polygon `v` (each vertex normalized once; zero
/// vertices contribute nothing; fewer than 3 vertices give `zero`).
#[inline(always)]
fn sum_edges<T: Copy + std::ops::AddAssign>(v: &[Vec3], zero: T, edge: impl Fn(Vec3, Vec3) -> T) -> T {
    let n = v.len();
    let mut sum = zero;
    if n < 3 {
        return sum;
    }
    let first = v[0].normalize_or_zero();
    let mut a = first;
    for i in 0..n {
        let b = if i + 1 == n { first } else { v[i + 1].normalize_or_zero() };
        sum += edge(a, b);
        a = b;
    }
    sum
}

/// f64 twin of [`form_factor_vector`] (exact edges).
#[must_use]
pub fn form_factor_vector_f64(v: &[DVec3]) -> DVec3 {
    let n = v.len();
    if n < 3 {
        return DVec3::ZERO;
    }
    let mut sum = DVec3::ZERO;
    for i in 0..n {
        sum += edge_vector_f64(v[i].normalize_or_zero(), v[(i + 1) % n].normalize_or_zero());
    }
    -sum / std::f64::consts::TAU
}

/// Horizon-clipped sphere form factor: the form factor, to a surface with normal `ẑ`, of a sphere
/// whose unclipped vector form factor is `f` (`|f| = sin²σ`, σ the angular radius; `f/|f|` the
/// direction to its centre), with the part below the horizon removed. Exact (Snyder 1996, the
/// formula in Lagarde & de Rousiers 2014, "Moving Frostbite to PBR", §4.7.3). Used instead of
/// polygon clipping by the sphere approximation (Heitz's "horizon-clipped sphere").
#[must_use]
pub fn sphere_form_factor(f: Vec3) -> f32 {
    let len = f.length();
    if !(len > 0.0) {
        return 0.0;
    }
    let sin2 = len.min(1.0);
    sphere_form_factor_polar(f.z / len, sin2)
}

/// [`sphere_form_factor`] in polar form: `cos_theta` = cosine of the elevation of the sphere's
/// centre from the normal, `sin2_sigma` = sin² of its angular radius.
#[must_use]
pub fn sphere_form_factor_polar(cos_theta: f32, sin2_sigma: f32) -> f32 {
    let cos_theta = cos_theta.clamp(-1.0, 1.0);
    let sin2 = sin2_sigma.clamp(0.0, 1.0);
    let sin_sigma = sin2.sqrt();
    if cos_theta >= sin_sigma {
        return sin2 * cos_theta; // wholly above the horizon: the unclipped cosine law
    }
    if cos_theta <= -sin_sigma {
        return 0.0; // wholly below
    }
    let x = safe_sqrt(1.0 / sin2 - 1.0); // cot σ
    let sin_theta = safe_sqrt(1.0 - cos_theta * cos_theta);
    // |cos θ| < sin σ ⇒ sin θ > cos σ ≥ 0 and |y| < 1 up to rounding.
    let y = (-x * cos_theta / sin_theta).clamp(-1.0, 1.0);
    let s = sin_theta * safe_sqrt(1.0 - y * y);
    let e = (cos_theta * y.acos() - x * s) * sin2 + s.atan2(x);
    (e * FRAC_1_PI).max(0.0)
}

/// f64 twin of [`sphere_form_factor`] (the reference of the disk, sphere and tube lights,
/// [`crate::shapes::integrate_shape_f64`]).
#[must_use]
pub fn sphere_form_factor_f64(f: DVec3) -> f64 {
    let len = f.length();
    if !(len > 0.0) {
        return 0.0;
    }
    let sin2 = len.min(1.0);
    let cos_theta = (f.z / len).clamp(-1.0, 1.0);
    let sin_sigma = sin2.sqrt();
    if cos_theta >= sin_sigma {
        return sin2 * cos_theta;
    }
    if cos_theta <= -sin_sigma {
        return 0.0;
    }
    let x = (1.0 / sin2 - 1.0).max(0.0).sqrt();
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    let y = (-x * cos_theta / sin_theta).clamp(-1.0, 1.0);
    let s = sin_theta * (1.0 - y * y).max(0.0).sqrt();
    let e = (cos_theta * y.acos() - x * s) * sin2 + s.atan2(x);
    (e * std::f64::consts::FRAC_1_PI).max(0.0)
}

/// The cheap approximation `max((|f|² + f.z) / (|f| + 1), 0)` of [`sphere_form_factor`] from the
/// authors' reference shaders; kept for comparison (its error is measured in the tests).
#[must_use]
pub fn sphere_form_factor_cheap(f: Vec3) -> f32 {
    let l = f.length();
    ((l * l + f.z) / (l + 1.0)).max(0.0)
}

/// Reference: the clipped sphere form factor by numerical quadrature over the cap (f64), used to
/// check [`sphere_form_factor`] independently.
#[must_use]
pub fn sphere_form_factor_quadrature(cos_theta: f64, sin2_sigma: f64, steps: usize) -> f64 {
    // Integrate max(z, 0)/π over the cap of half-angle σ around the axis at elevation θ, in the
    // cap's own polar coordinates (midpoint rule in both directions).
    let sigma = sin2_sigma.sqrt().asin();
    let st = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    let axis = DVec3::new(st, 0.0, cos_theta);
    let (t1, t2) = crate::numerics::orthonormal_basis_f64(axis);
    let mut sum = 0.0;
    let d_a = sigma / steps as f64;
    let d_p = std::f64::consts::TAU / steps as f64;
    for i in 0..steps {
        let a = (i as f64 + 0.5) * d_a;
        let (sa, ca) = a.sin_cos();
        for j in 0..steps {
            let p = (j as f64 + 0.5) * d_p;
            let w = ca * axis + sa * (p.cos() * t1 + p.sin() * t2);
            sum += w.z.max(0.0) * sa;
        }
    }
    sum * d_a * d_p / std::f64::consts::PI
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Angles over the whole range (0, π): a uniform grid of `samples` plus geometric approaches
    /// to 0 and π down to 1e-6 rad.
    fn angles(samples: usize) -> Vec<f64> {
        let mut thetas: Vec<f64> = (1..samples).map(|i| std::f64::consts::PI * i as f64 / samples as f64).collect();
        for k in 0..60 {
            let t = 10f64.powf(-6.0 + 5.0 * k as f64 / 60.0);
            thetas.push(t);
            thetas.push(std::f64::consts::PI - t);
        }
        thetas
    }

    /// Largest relative error of `edge_vector_fast(x̂, b).z` against the f64 edge vector of the same
    /// f32 inputs, over the whole range of angles: a uniform grid of θ in (0, π) plus geometric
    /// approaches to 0 and π down to 1e-6 rad.
    fn max_fast_rel_error(samples: usize) -> (f64, f64) {
        let mut worst = (0.0, 0.0);
        for theta in angles(samples) {
            let a = Vec3::X;
            let b = Vec3::new(theta.cos() as f32, theta.sin() as f32, 0.0);
            let e = edge_vector_f64(a.as_dvec3(), b.as_dvec3()).z;
            let f = f64::from(edge_vector_fast(a, b).z);
            let r = ((f - e) / e).abs();
            if r > worst.0 {
                worst = (r, theta);
            }
        }
        worst
    }

    #[test]
    fn fast_edge_fit_relative_error() {
        let (worst, at) = max_fast_rel_error(200_000);
        // Measured 1.7e-6 (at θ ≈ 0.018), near-antipodal edges included. With sin θ from
        // √(1 − x²) (the authors' shaders) the obtuse branch was off by 5.2e-3 at θ ≈ 3.0 and
        // without bound closer to π, which let integrals exceed 1 (issue 12).
        eprintln!("fast edge fit: max relative error {worst:e} at θ = {at}");
        assert!(worst < 3e-6, "{worst} at {at}");
    }

    /// Relative error of `θ/sin θ` from [`theta_over_sin_select`] (what the edges use) against f64 over the whole range
    /// of angles, near-antipodal ones included: θ on a uniform grid plus geometric approaches to
    /// 0 and π (down to 1e-6 rad), with f32 inputs `cos θ`, `sin θ` rounded from f64 and the
    /// reference evaluated at those rounded inputs' own angle.
    fn poly_worst_relative_error() -> (f64, f64) {
        let mut worst = (0.0, 0.0);
        for theta in angles(200_000) {
            let (c, s) = (theta.cos() as f32, theta.sin() as f32);
            // The angle the f32 inputs represent (they are unit to within an ulp).
            let t = f64::from(s).atan2(f64::from(c));
            let exact = t / t.sin();
            let got = f64::from(theta_over_sin_select(c, s));
            let r = (got - exact).abs() / exact;
            if r > worst.0 {
                worst = (r, theta);
            }
        }
        worst
    }

    #[test]
    fn polynomial_edge_relative_error_over_the_whole_range() {
        let (worst, at) = poly_worst_relative_error();
        eprintln!("polynomial θ/sin θ: max relative error {worst:e} at θ = {at}");
        // The bound; the polynomial's own error is 1.3e-8 and f32 evaluation adds a few
        // ulps (the obtuse branch loses at most one bit in π/sin θ − θ'/sin θ').
        assert!(worst <= 1e-6, "{worst} at {at}");
    }

    #[test]
    fn polynomial_edge_matches_the_f64_edge_vector() {
        // Random unit vector pairs at every angle: the whole vector (not only θ/sin θ) against
        // the f64 reference, relative to its length θ. The cross product of f32 inputs has an
        // absolute error of ~2 ulps, i.e. a relative error of 2u/sin θ: the bound says so.
        let mut r = crate::rng::Pcg32::new(17, 3);
        let mut unit = || {
            let z = 2.0 * r.next_f64() - 1.0;
            let p = std::f64::consts::TAU * r.next_f64();
            let s = (1.0 - z * z).sqrt();
            DVec3::new(s * p.cos(), s * p.sin(), z)
        };
        let mut worst = 0.0_f64;
        for i in 0..200_000 {
            let a = unit();
            // Angles spread over (0, π), half of them within 1e-3 of 0 or π.
            let mut b = unit();
            if i % 2 == 0 {
                let eps = 10f64.powf(-6.0 + 3.0 * (i % 7) as f64 / 6.0);
                b = if i % 4 == 0 { (a + eps * b).normalize() } else { (-a + eps * b).normalize() };
            }
            let (a32, b32) = (a.as_vec3().normalize(), b.as_vec3().normalize());
            let reference = edge_vector_f64(a32.as_dvec3(), b32.as_dvec3());
            let got = edge_vector_poly(a32, b32).as_dvec3();
            let sin = reference.length().sin();
            let bound = 1e-6 + 4.0 * f64::from(f32::EPSILON) / sin.max(1e-30);
            let err = (got - reference).length() / reference.length().max(1e-30);
            assert!(err <= bound, "{err} > {bound} for {a32} {b32}");
            worst = worst.max(err / bound);
        }
        eprintln!("polynomial edge vector vs f64: worst error / bound = {worst}");
    }

    #[test]
    fn polynomial_z_is_the_vector_z() {
        let mut r = crate::rng::Pcg32::new(5, 5);
        for _ in 0..10_000 {
            let a =
                Vec3::new(r.next_f64() as f32 - 0.5, r.next_f64() as f32 - 0.5, r.next_f64() as f32 - 0.5).normalize();
            let b =
                Vec3::new(r.next_f64() as f32 - 0.5, r.next_f64() as f32 - 0.5, r.next_f64() as f32 - 0.5).normalize();
            assert_eq!(edge_vector_poly(a, b).z.to_bits(), edge_vector_poly_z(a, b).to_bits());
        }
    }

    /// The lane paths of `form_factor_z` and `form_factor_z_pair` against the scalar
    /// `form_factor_vector(..).z`, to the bit: polygons of 0–40 vertices (both lane paths and
    /// the scalar fallback), with zero, tiny (|v|² subnormal or 0), huge and opposite vertices,
    /// edges acute and obtuse, and every mix of sizes for the pair.
    #[test]
    fn lane_form_factors_are_the_scalar_ones() {
        let mut r = crate::rng::Pcg32::new(11, 3);
        let vertex = |r: &mut crate::rng::Pcg32| {
            let v = Vec3::new(r.next_f64() as f32 - 0.5, r.next_f64() as f32 - 0.5, r.next_f64() as f32 - 0.3);
            match r.next_u32() % 16 {
                0 => Vec3::ZERO,
                1 => v * 1e-21, // |v|² subnormal: glam still normalizes it
                2 => v * 1e-25, // |v|² = 0: glam gives zero
                3 => v * 1e18,
                _ => v,
            }
        };
        let poly = |r: &mut crate::rng::Pcg32| {
            let n = match r.next_u32() % 4 {
                0 => r.next_u32() as usize % 41,
                _ => 3 + r.next_u32() as usize % 3,
            };
            let mut v: Vec<Vec3> = (0..n).map(|_| vertex(r)).collect();
            if n > 2 && r.next_u32().is_multiple_of(4) {
                v[1] = -v[0]; // an antipodal edge
            }
            v
        };
        for _ in 0..20_000 {
            let (p, q) = (poly(&mut r), poly(&mut r));
            for mode in [EdgeMode::Polynomial, EdgeMode::Fast, EdgeMode::Exact] {
                let (fp, fq) = (form_factor_vector(&p, mode).z, form_factor_vector(&q, mode).z);
                let (zp, zq) = form_factor_z_pair(&p, &q, mode);
                let msg = || format!("{mode:?} {p:?} {q:?}");
                assert_eq!(form_factor_z(&p, mode).to_bits(), fp.to_bits(), "{}", msg());
                assert_eq!((zp.to_bits(), zq.to_bits()), (fp.to_bits(), fq.to_bits()), "{}", msg());
                // The vector pair (the sphere modes'): every component, bit for bit.
                let bits = |v: Vec3| v.to_array().map(f32::to_bits);
                let (vp, vq) = form_factor_vector_pair(&p, &q, mode);
                assert_eq!(bits(vp), bits(form_factor_vector(&p, mode)), "{}", msg());
                assert_eq!(bits(vq), bits(form_factor_vector(&q, mode)), "{}", msg());
            }
        }
    }

    #[test]
    fn exact_edge_short_and_long() {
        let a = Vec3::X;
        let b = Vec3::new(1.0, 1e-6, 0.0).normalize();
        let e = edge_vector(a, b);
        assert!((e.z - 1e-6).abs() < 1e-12, "{e}");
        let c = Vec3::new((3.0_f32).cos(), (3.0_f32).sin(), 0.0);
        assert!((edge_vector(a, c).z - 3.0).abs() < 1e-5);
        assert_eq!(edge_vector(a, a), Vec3::ZERO);
        assert_eq!(edge_vector(Vec3::ZERO, a), Vec3::ZERO);
    }

    #[test]
    fn sphere_matches_quadrature() {
        let mut worst = 0.0_f64;
        for ci in 0..=20 {
            let c = -1.0 + 2.0 * ci as f64 / 20.0;
            for si in 1..=10 {
                let s2 = si as f64 / 10.0;
                let q = sphere_form_factor_quadrature(c, s2, 400);
                let a = sphere_form_factor_polar(c as f32, s2 as f32) as f64;
                worst = worst.max((a - q).abs());
            }
        }
        // Midpoint quadrature with 400² nodes is accurate to ~1e-5 here; f32 evaluation ~1e-6.
        assert!(worst < 5e-5, "{worst}");
    }

    #[test]
    fn cheap_sphere_formula_is_off_by_up_to_0_13() {
        let mut worst = 0.0_f32;
        for ci in 0..=200 {
            let c = -1.0 + 2.0 * ci as f32 / 200.0;
            for si in 1..=100 {
                let s2 = si as f32 / 100.0;
                let st = (1.0 - c * c).max(0.0).sqrt();
                let f = s2 * Vec3::new(st, 0.0, c);
                worst = worst.max((sphere_form_factor_cheap(f) - sphere_form_factor(f)).abs());
            }
        }
        eprintln!("cheap sphere formula: max abs error {worst}");
        assert!(worst > 0.1 && worst < 0.15, "{worst}");
    }

    #[test]
    fn form_factor_of_a_facing_disk_like_polygon() {
        // A regular 16-gon of radius r at height h facing the origin (CW seen from above ⇒ front
        // faces down): its form factor approaches the disk's r²/(r²+h²) for many sides.
        let n = 16;
        let (r, h) = (1.0_f32, 1.0_f32);
        let v: Vec<Vec3> = (0..n)
            .map(|i| {
                let p = -std::f32::consts::TAU * i as f32 / n as f32;
                Vec3::new(r * p.cos(), r * p.sin(), h)
            })
            .collect();
        let f = form_factor_vector(&v, EdgeMode::Exact);
        // The inscribed 16-gon of a disk: exact value from the f64 twin, disk as a sanity bound.
        let f64v: Vec<DVec3> = v.iter().map(|x| x.as_dvec3()).collect();
        let r64 = form_factor_vector_f64(&f64v);
        assert!((f.z as f64 - r64.z).abs() < 1e-6);
        assert!(f.z > 0.45 && f.z < 0.5, "{}", f.z);
    }
}
