//! Batched shading: [`LANES`] shading points × one convex quad light, structure of arrays, f32 lanes.
//!
//! The same computation as [`crate::shade()`] with [`HorizonMode::Clip`](crate::HorizonMode::Clip)
//! and Lambert diffuse (`Tables { diffuse: None, .. }`), rewritten so that every step acts on
//! [`LANES`] lanes at once. Each operation of [`F32x8`] is a fixed-length loop over the lanes that
//! LLVM turns into one AVX2 instruction (the kernel is compiled twice and picked at run time:
//! AVX2 where the CPU has it, the baseline target's SSE2 otherwise); there is no per-lane branch.
//!
//! What makes it branch-free:
//! * **Clipping by segments.** Clipping a closed *convex* polygon against a plane keeps, of each
//!   edge, the part above it (possibly nothing), and adds one edge along the plane from the point
//!   where the boundary leaves the half-space to the point where it re-enters. The integral of a
//!   polygon is a sum over its directed edges in any order, so the clipped polygon is kept as a
//!   fixed list of segments: `n` clipped edges (a segment that is wholly below collapses to a point
//!   and contributes 0) plus the closing one. A quad becomes 5 segments after the surface's horizon,
//!   and 6 after the LTC's (the transformed polygon is still convex). This is why [`QuadLight`]
//!   insists on a convex quad: a concave polygon can leave the half-space twice.
//! * **θ/sin θ without atan2** (the scalar [`EdgeMode::Polynomial`], the default; the batch has no
//!   libm path, so [`EdgeMode::Exact`] runs the same polynomial). The edge integral needs
//!   `θ/sin θ` with `cos θ = a·b`. For
//!   `a·b > 0` it is the polynomial [`theta_over_sin`] (degree 9 in `1 − cos θ`, relative error
//!   < 1e-7, i.e. f32 rounding); for `a·b ≤ 0`, `π/sin θ − θ'/sin θ'` with `θ' = π − θ` and
//!   `sin θ = |a × (b − a)|` (accurate near antipodal edges, where `1 − (a·b)²` is not). The fast
//!   fit ([`EdgeMode::Fast`]) takes `sin θ` from the same length.
//! * **Table lookups** are the one gather: per lane, 4 texels × 6 channels are loaded; the
//!   bilinear weights and interpolation are lane-wise again.
//!
//! Agreement with [`crate::shade()`]: every output channel within `1e-6 × radiance + 1e-5 × |scalar|`
//! (tested on a seeded battery of 3200 points; measured max 5.1e-8 × radiance with exact edges,
//! 1.6e-8 with the fast fit; differences come from the polynomial, the summation order and one
//! reciprocal in the clip).
//!
//! Twin of: [`crate::shade::shade`] (no WGSL twin: the GPU already runs many points in lockstep).
//!
//! ```
//! use glam::Vec3;
//! use ltc_core::batch::{LANES, MaterialBatch, PointBatch, QuadLight, shade_batch};
//! use ltc_core::{EdgeMode, Material, Polygon, PolygonLight, ShadingPoint};
//!
//! let light = PolygonLight {
//!     polygon: Polygon::rectangle(Vec3::new(0.0, 2.0, 0.0), Vec3::new(0.5, 0.0, 0.0), Vec3::new(0.0, 0.0, 0.5)),
//!     radiance: Vec3::splat(10.0),
//!     two_sided: false,
//! };
//! let quad = QuadLight::try_new(&light).unwrap();
//! let points: Vec<ShadingPoint> = (0..LANES)
//!     .map(|i| ShadingPoint { position: Vec3::new(i as f32 * 0.1, 0.0, 0.0), normal: Vec3::Y, view: Vec3::Y })
//!     .collect();
//! let out = shade_batch(
//!     &PointBatch::new(&points),
//!     &MaterialBatch::splat(&Material::default()),
//!     &quad,
//!     ltc_core::defaults::ggx(),
//!     EdgeMode::Exact,
//! );
//! assert!(out.get(0).total().x > 0.0);
//! ```

// Lane loops index several arrays by the lane number on purpose: that is the shape LLVM's SLP and
// loop vectorizers turn into one instruction per operation.
#![allow(clippy::needless_range_loop)]

use crate::edge::{EdgeMode, INV_TWO_PI};
use crate::shade::{PolygonLight, Shaded, ShadingPoint};
use crate::table::LtcTable;
use crate::{Material, Polygon};
use glam::Vec3;
use std::f32::consts::{PI, TAU};
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Lanes per batch: 8 f32 = one AVX2 register.
pub const LANES: usize = 8;

/// [`LANES`] f32 values, one per shading point.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(32))]
pub struct F32x8(pub [f32; LANES]);

/// A lane mask: all bits set where true.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(C, align(32))]
pub struct Mask8(pub [u32; LANES]);

impl F32x8 {
    /// Every lane `v`.
    #[inline(always)]
    #[must_use]
    pub const fn splat(v: f32) -> Self {
        Self([v; LANES])
    }
    #[inline(always)]
    fn map(self, f: impl Fn(f32) -> f32) -> Self {
        let mut o = [0.0; LANES];
        for i in 0..LANES {
            o[i] = f(self.0[i]);
        }
        Self(o)
    }
    #[inline(always)]
    fn zip(self, b: Self, f: impl Fn(f32, f32) -> f32) -> Self {
        let mut o = [0.0; LANES];
        for i in 0..LANES {
            o[i] = f(self.0[i], b.0[i]);
        }
        Self(o)
    }
    #[inline(always)]
    fn cmp(self, b: Self, f: impl Fn(f32, f32) -> bool) -> Mask8 {
        let mut o = [0u32; LANES];
        for i in 0..LANES {
            o[i] = if f(self.0[i], b.0[i]) { u32::MAX } else { 0 };
        }
        Mask8(o)
    }
    /// Lane-wise square root.
    #[inline(always)]
    #[must_use]
    pub fn sqrt(self) -> Self {
        self.map(f32::sqrt)
    }
    /// Lane-wise `|x|`.
    #[inline(always)]
    #[must_use]
    pub fn abs(self) -> Self {
        self.map(f32::abs)
    }
    /// `a < b ? a : b` (one `minps`; no NaN special-casing).
    #[inline(always)]
    #[must_use]
    pub fn min(self, b: Self) -> Self {
        self.zip(b, |x, y| if x < y { x } else { y })
    }
    /// `a > b ? a : b` (one `maxps`).
    #[inline(always)]
    #[must_use]
    pub fn max(self, b: Self) -> Self {
        self.zip(b, |x, y| if x > y { x } else { y })
    }
    /// Clamp to `[lo, hi]`.
    #[inline(always)]
    #[must_use]
    pub fn clamp(self, lo: f32, hi: f32) -> Self {
        self.max(Self::splat(lo)).min(Self::splat(hi))
    }
    /// Lane-wise `>`.
    #[inline(always)]
    #[must_use]
    pub fn gt(self, b: Self) -> Mask8 {
        self.cmp(b, |x, y| x > y)
    }
    /// Lane-wise `<`.
    #[inline(always)]
    #[must_use]
    pub fn lt(self, b: Self) -> Mask8 {
        self.cmp(b, |x, y| x < y)
    }
    /// Lane-wise `<=`.
    #[inline(always)]
    #[must_use]
    pub fn le(self, b: Self) -> Mask8 {
        self.cmp(b, |x, y| x <= y)
    }
    /// Lane-wise `!=`.
    #[inline(always)]
    #[must_use]
    pub fn ne(self, b: Self) -> Mask8 {
        self.cmp(b, |x, y| x != y)
    }
}

impl Mask8 {
    /// `self ? a : b`, lane-wise, by bit operations (a blend).
    #[inline(always)]
    #[must_use]
    pub fn select(self, a: F32x8, b: F32x8) -> F32x8 {
        let mut o = [0.0; LANES];
        for i in 0..LANES {
            o[i] = f32::from_bits((a.0[i].to_bits() & self.0[i]) | (b.0[i].to_bits() & !self.0[i]));
        }
        F32x8(o)
    }
    /// [`Mask8::select`] for vectors.
    #[inline(always)]
    #[must_use]
    pub fn select3(self, a: Vec3x8, b: Vec3x8) -> Vec3x8 {
        Vec3x8 { x: self.select(a.x, b.x), y: self.select(a.y, b.y), z: self.select(a.z, b.z) }
    }
    /// Lane-wise and.
    #[inline(always)]
    #[must_use]
    pub fn and(self, b: Self) -> Self {
        let mut o = [0u32; LANES];
        for i in 0..LANES {
            o[i] = self.0[i] & b.0[i];
        }
        Self(o)
    }
    /// Lane-wise and-not: `self & !b`.
    #[inline(always)]
    #[must_use]
    pub fn and_not(self, b: Self) -> Self {
        let mut o = [0u32; LANES];
        for i in 0..LANES {
            o[i] = self.0[i] & !b.0[i];
        }
        Self(o)
    }
    /// Lane-wise or.
    #[inline(always)]
    #[must_use]
    pub fn or(self, b: Self) -> Self {
        let mut o = [0u32; LANES];
        for i in 0..LANES {
            o[i] = self.0[i] | b.0[i];
        }
        Self(o)
    }
    /// Lane-wise xor (`!=` of two masks).
    #[inline(always)]
    #[must_use]
    pub fn xor(self, b: Self) -> Self {
        let mut o = [0u32; LANES];
        for i in 0..LANES {
            o[i] = self.0[i] ^ b.0[i];
        }
        Self(o)
    }
}

macro_rules! lane_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for F32x8 {
            type Output = Self;
            #[inline(always)]
            fn $f(self, b: Self) -> Self {
                self.zip(b, |x, y| x $op y)
            }
        }
        impl $tr<f32> for F32x8 {
            type Output = Self;
            #[inline(always)]
            fn $f(self, b: f32) -> Self {
                self.map(|x| x $op b)
            }
        }
    };
}
lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);
lane_op!(Div, div, /);

impl Neg for F32x8 {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|x| -x)
    }
}

/// [`LANES`] 3-vectors, one component per array.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vec3x8 {
    /// x of every lane.
    pub x: F32x8,
    /// y of every lane.
    pub y: F32x8,
    /// z of every lane.
    pub z: F32x8,
}

impl Vec3x8 {
    /// Every lane `v`.
    #[inline(always)]
    #[must_use]
    pub fn splat(v: Vec3) -> Self {
        Self { x: F32x8::splat(v.x), y: F32x8::splat(v.y), z: F32x8::splat(v.z) }
    }
    /// From up to [`LANES`] vectors; missing lanes repeat the last one (0 if none).
    #[must_use]
    pub fn from_slice(v: &[Vec3]) -> Self {
        let mut o = Self::default();
        let last = v.last().copied().unwrap_or(Vec3::ZERO);
        for i in 0..LANES {
            let p = v.get(i).copied().unwrap_or(last);
            o.x.0[i] = p.x;
            o.y.0[i] = p.y;
            o.z.0[i] = p.z;
        }
        o
    }
    /// Lane `i`.
    #[must_use]
    pub fn get(&self, i: usize) -> Vec3 {
        Vec3::new(self.x.0[i], self.y.0[i], self.z.0[i])
    }
    /// Dot product, summed `(x + y) + z` as glam does.
    #[inline(always)]
    #[must_use]
    pub fn dot(self, b: Self) -> F32x8 {
        self.x * b.x + self.y * b.y + self.z * b.z
    }
    /// Cross product.
    #[inline(always)]
    #[must_use]
    pub fn cross(self, b: Self) -> Self {
        Self { x: self.y * b.z - b.y * self.z, y: self.z * b.x - b.z * self.x, z: self.x * b.y - b.x * self.y }
    }
    /// `|v|²`.
    #[inline(always)]
    #[must_use]
    pub fn length_squared(self) -> F32x8 {
        self.dot(self)
    }
    /// Each component times the lane's scalar.
    #[inline(always)]
    #[must_use]
    pub fn scale(self, s: F32x8) -> Self {
        Self { x: self.x * s, y: self.y * s, z: self.z * s }
    }
    /// `v / |v|` (times the reciprocal length, as glam's `normalize_or_zero`), and 0 for a zero
    /// vector: `|v|²` is raised to the smallest normal f32 first, so a zero vector is scaled by a
    /// finite 9.2e18 instead of ∞. (A finite-and-positive test on the reciprocal, glam's way, is
    /// turned by LLVM into a float-class test that it does not vectorize: 8 scalar tests per call.)
    /// Differs from glam only for vectors shorter than 1.1e-19.
    #[inline(always)]
    #[must_use]
    pub fn normalize_or_zero(self) -> Self {
        let r = F32x8::splat(1.0) / self.length_squared().max(F32x8::splat(f32::MIN_POSITIVE)).sqrt();
        self.scale(r)
    }
}

impl Add for Vec3x8 {
    type Output = Self;
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        Self { x: self.x + b.x, y: self.y + b.y, z: self.z + b.z }
    }
}

impl Sub for Vec3x8 {
    type Output = Self;
    #[inline(always)]
    fn sub(self, b: Self) -> Self {
        Self { x: self.x - b.x, y: self.y - b.y, z: self.z - b.z }
    }
}

/// Why a light cannot be shaded by the batched path.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BatchError {
    /// The batched path takes quads only.
    #[error("the batched path shades quads; this polygon has {got} vertices")]
    NotQuad {
        /// Vertices of the polygon.
        got: usize,
    },
    /// A concave quad can leave a half-space twice, which the branch-free clip does not handle.
    #[error("the batched path needs a convex quad")]
    NotConvex,
}

/// A convex quad light, prepared for [`shade_batch`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuadLight {
    vertices: [Vec3; 4],
    normal: Vec3,
    radiance: Vec3,
    two_sided: bool,
}

impl QuadLight {
    /// From a [`PolygonLight`] with 4 vertices forming a convex quad (rectangles, parallelograms,
    /// trapezoids; collinear corners allowed).
    ///
    /// # Errors
    /// [`BatchError::NotQuad`] or [`BatchError::NotConvex`].
    pub fn try_new(light: &PolygonLight) -> Result<Self, BatchError> {
        let v = light.polygon.vertices();
        if v.len() != 4 {
            return Err(BatchError::NotQuad { got: v.len() });
        }
        let normal = light.polygon.normal();
        if !light.polygon.is_convex() {
            return Err(BatchError::NotConvex);
        }
        Ok(Self { vertices: [v[0], v[1], v[2], v[3]], normal, radiance: light.radiance, two_sided: light.two_sided })
    }

    /// The light as a [`PolygonLight`] (for the scalar path).
    #[must_use]
    pub fn to_polygon_light(&self) -> PolygonLight {
        PolygonLight { polygon: Polygon::new(&self.vertices), radiance: self.radiance, two_sided: self.two_sided }
    }
}

/// [`LANES`] shading points.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PointBatch {
    /// World positions.
    pub position: Vec3x8,
    /// Unit normals.
    pub normal: Vec3x8,
    /// Unit directions towards the eye.
    pub view: Vec3x8,
}

impl PointBatch {
    /// From up to [`LANES`] points; missing lanes repeat the last point.
    #[must_use]
    pub fn new(points: &[ShadingPoint]) -> Self {
        let mut b = Self::default();
        let Some(last) = points.last() else { return b };
        for i in 0..LANES {
            let p = points.get(i).unwrap_or(last);
            for (dst, src) in [(&mut b.position, p.position), (&mut b.normal, p.normal), (&mut b.view, p.view)] {
                dst.x.0[i] = src.x;
                dst.y.0[i] = src.y;
                dst.z.0[i] = src.z;
            }
        }
        b
    }
}

/// [`LANES`] materials.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MaterialBatch {
    /// Linear base colour.
    pub base_color: Vec3x8,
    /// Metallic.
    pub metallic: F32x8,
    /// Perceptual roughness.
    pub roughness: F32x8,
    /// Dielectric F0.
    pub dielectric_f0: F32x8,
}

impl MaterialBatch {
    /// One material in every lane.
    #[must_use]
    pub fn splat(m: &Material) -> Self {
        Self {
            base_color: Vec3x8::splat(m.base_color),
            metallic: F32x8::splat(m.metallic),
            roughness: F32x8::splat(m.roughness),
            dielectric_f0: F32x8::splat(m.dielectric_f0),
        }
    }
    /// From up to [`LANES`] materials; missing lanes repeat the last one.
    #[must_use]
    pub fn new(materials: &[Material]) -> Self {
        let mut b = Self::splat(materials.last().unwrap_or(&Material::default()));
        for (i, m) in materials.iter().take(LANES).enumerate() {
            b.base_color.x.0[i] = m.base_color.x;
            b.base_color.y.0[i] = m.base_color.y;
            b.base_color.z.0[i] = m.base_color.z;
            b.metallic.0[i] = m.metallic;
            b.roughness.0[i] = m.roughness;
            b.dielectric_f0.0[i] = m.dielectric_f0;
        }
        b
    }
}

/// The result for [`LANES`] points.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShadedBatch {
    /// Specular radiance.
    pub specular: Vec3x8,
    /// Diffuse radiance.
    pub diffuse: Vec3x8,
}

impl ShadedBatch {
    /// Lane `i` as a [`Shaded`].
    #[must_use]
    pub fn get(&self, i: usize) -> Shaded {
        Shaded { specular: self.specular.get(i), diffuse: self.diffuse.get(i) }
    }
}

/// `θ / sin θ` for `cos θ = 1 − x`, `x ∈ [0, 1]` (θ ≤ 90°), lane-wise: the polynomial
/// [`crate::edge::THETA_OVER_SIN`] in the operation order of the scalar
/// [`crate::edge::theta_over_sin`].
#[inline(always)]
#[must_use]
pub fn theta_over_sin(x: F32x8) -> F32x8 {
    crate::edge::estrin9(x, crate::edge::THETA_OVER_SIN.map(F32x8::splat))
}

/// Lane-wise `z` of the edge vector of segment `(s, e)` (any length; zero tolerated): the
/// contribution of the segment to `Σ θ n̂` (`edge_vector(a, b).z` / `edge_vector_fast(a, b).z`).
#[inline(always)]
fn edge_z<const FAST: bool>(s: Vec3x8, e: Vec3x8) -> F32x8 {
    edge_z_unit::<FAST>(s.normalize_or_zero(), e.normalize_or_zero())
}

/// [`edge_z`] for unit (or zero) `a`, `b`.
#[inline(always)]
fn edge_z_unit<const FAST: bool>(a: Vec3x8, b: Vec3x8) -> F32x8 {
    let d = b - a;
    let dot = a.dot(b);
    let zero = F32x8::splat(0.0);
    if FAST {
        // Twin of `edge_vector_fast` (Heitz & Hill 2017): the cubic rational fit, with
        // sin θ = |a × (b − a)| for the obtuse lanes (see `edge_vector_fast` for why not
        // √(1 − x²)).
        let c = a.cross(d);
        let y = dot.abs();
        let p = (y * 0.014_520_6 + 0.496_515_5) * y + 0.854_398_5;
        let q = (y + 4.161_672_4) * y + 3.417_594;
        let v = p * TAU / q;
        let sin = c.length_squared().sqrt().max(F32x8::splat(1e-30));
        let k = dot.gt(zero).select(v, F32x8::splat(PI) / sin - v);
        c.z * k
    } else {
        // a × (b − a): accurate for short edges (see `edge_vector`).
        let c = a.cross(d);
        let pos = dot.gt(zero);
        // Only the obtuse lanes need sin θ; max() keeps 0/0 out of exactly coincident points,
        // whose c is 0 anyway.
        let sin = c.length_squared().sqrt().max(F32x8::splat(1e-30));
        let x = pos.select(F32x8::splat(1.0) - dot, F32x8::splat(1.0) + dot);
        let g = theta_over_sin(x);
        let k = pos.select(g, F32x8::splat(PI) / sin - g);
        c.z * k
    }
}

/// Clips a closed convex loop of `N` segments against `z > 0` (see the module docs): writes `N`
/// clipped segments and the closing one into `out_s`/`out_e` (`N + 1` entries).
#[inline(always)]
fn clip_segments<const N: usize>(s: &[Vec3x8; N], e: &[Vec3x8; N], out_s: &mut [Vec3x8], out_e: &mut [Vec3x8]) {
    let zero = F32x8::splat(0.0);
    // With no crossing at all, exit = entry = s[0]: a zero-length closing edge.
    let mut exit = s[0];
    let mut entry = s[0];
    for i in 0..N {
        let (a, b) = (s[i], e[i]);
        let a_in = a.z.gt(zero);
        let b_in = b.z.gt(zero);
        let crossing = a_in.xor(b_in);
        // As `clip_to_horizon`: the convex combination of a and b with weights −b.z/d and a.z/d;
        // d ≠ 0 wherever the lane crosses (one z > 0, the other ≤ 0). Elsewhere p = a, finite.
        let r = F32x8::splat(1.0) / (a.z - b.z);
        let mut p = a.scale(-b.z * r) + b.scale(a.z * r);
        p.z = zero;
        let p = crossing.select3(p, a);
        // Wholly below: start = end = p = a, a point, contributing nothing.
        out_s[i] = a_in.select3(a, p);
        out_e[i] = b_in.select3(b, p);
        exit = a_in.and_not(b_in).select3(p, exit);
        entry = b_in.and_not(a_in).select3(p, entry);
    }
    out_s[N] = exit;
    out_e[N] = entry;
}

/// `z` of the vector form factor of a loop of segments, without the `−1/(2π)` factor.
#[inline(always)]
fn sum_edges<const FAST: bool, const N: usize>(s: &[Vec3x8; N], e: &[Vec3x8; N]) -> F32x8 {
    let mut sum = F32x8::splat(0.0);
    for i in 0..N {
        sum = sum + edge_z::<FAST>(s[i], e[i]);
    }
    sum
}

/// `z` of the vector form factor of the closed polygon `v` (no clipping), without the `−1/(2π)`
/// factor: each vertex normalized once, as `form_factor_vector` does.
#[inline(always)]
fn sum_loop<const FAST: bool, const N: usize>(v: &[Vec3x8; N]) -> F32x8 {
    let mut u = [Vec3x8::default(); N];
    for i in 0..N {
        u[i] = v[i].normalize_or_zero();
    }
    let mut sum = F32x8::splat(0.0);
    for i in 0..N {
        sum = sum + edge_z_unit::<FAST>(u[i], u[(i + 1) % N]);
    }
    sum
}

/// Whether any lane of `m` is set (a uniform branch: one `vmovmskps`).
#[inline(always)]
fn any(m: Mask8) -> bool {
    m.0.iter().fold(0, |a, &b| a | b) != 0
}

/// Lanes where some vertex of the loop has `z ≤ 0`.
#[inline(always)]
fn any_below<const N: usize>(v: &[Vec3x8; N]) -> Mask8 {
    let zero = F32x8::splat(0.0);
    let mut m = Mask8([0; LANES]);
    for p in v {
        m = m.or(p.z.le(zero));
    }
    m
}

/// The bilinear table lookup of [`LtcTable::sample`] for every lane: `(inv[4], norm, fresnel)`.
#[inline(always)]
fn sample_table(table: &LtcTable, roughness: F32x8, cos_theta: F32x8) -> ([F32x8; 4], F32x8, F32x8) {
    let n = table.size();
    let nf = n as f32;
    let scale = (nf - 1.0) / nf;
    let bias = 0.5 / nf;
    // `LtcTable::coords`, then the sampler's texel-centre convention.
    let u = roughness.clamp(0.0, 1.0);
    let v = (F32x8::splat(1.0) - cos_theta.clamp(0.0, 1.0)).sqrt();
    let tx = (u * scale + bias) * nf - 0.5;
    let ty = (v * scale + bias) * nf - 0.5;
    let fx = tx.map(f32::floor);
    let fy = ty.map(f32::floor);
    let wx = tx - fx;
    let wy = ty - fy;
    let last = (n - 1) as f32;
    // Texel indices, clamped to the edge, lane-wise (`as i32` of a value in [0, N−1] is exact).
    let x0 = fx.clamp(0.0, last);
    let y0 = fy.clamp(0.0, last);
    let x1 = (x0 + 1.0).min(F32x8::splat(last));
    let y1 = (y0 + 1.0).min(F32x8::splat(last));
    let mut idx = [[0_i32; LANES]; 4];
    let ni = n as i32;
    for l in 0..LANES {
        let (x0, x1, y0, y1) = (x0.0[l] as i32, x1.0[l] as i32, y0.0[l] as i32, y1.0[l] as i32);
        idx[0][l] = y0 * ni + x0;
        idx[1][l] = y0 * ni + x1;
        idx[2][l] = y1 * ni + x0;
        idx[3][l] = y1 * ni + x1;
    }
    let (inv, mag) = (table.inv_plane(), table.mag_plane());
    // The gather: corners 00, 10, 01, 11 of 6 channels (inv ×4, norm, fresnel).
    let mut c = [[[0.0_f32; LANES]; 6]; 4];
    for l in 0..LANES {
        for k in 0..4 {
            let idx = idx[k][l] as usize;
            let (i, m) = (inv[idx], mag[idx]);
            c[k][0][l] = i[0];
            c[k][1][l] = i[1];
            c[k][2][l] = i[2];
            c[k][3][l] = i[3];
            c[k][4][l] = m[0];
            c[k][5][l] = m[1];
        }
    }
    let mut out = [F32x8::default(); 6];
    for (ch, o) in out.iter_mut().enumerate() {
        let (c00, c10, c01, c11) = (F32x8(c[0][ch]), F32x8(c[1][ch]), F32x8(c[2][ch]), F32x8(c[3][ch]));
        let top = c00 + wx * (c10 - c00);
        let bottom = c01 + wx * (c11 - c01);
        *o = top + wy * (bottom - top);
    }
    ([out[0], out[1], out[2], out[3]], out[4], out[5])
}

/// The kernel, compiled once per instruction set by the wrappers below.
#[inline(always)]
fn kernel<const FAST: bool>(p: &PointBatch, m: &MaterialBatch, light: &QuadLight, table: &LtcTable) -> ShadedBatch {
    let zero = F32x8::splat(0.0);
    let one = F32x8::splat(1.0);
    // --- Shading frame (twin of `shading_frame`, Gram–Schmidt twice). ---
    let n = p.normal;
    let cos_raw = n.dot(p.view);
    let t = p.view - n.scale(cos_raw);
    let t = t - n.scale(n.dot(t));
    let len2 = t.length_squared();
    let len = len2.sqrt();
    let t_unit = Vec3x8 { x: t.x / len, y: t.y / len, z: t.z / len };
    // `orthonormal_basis(n).0` (Duff et al. 2017) for views along the normal.
    // copysign(1, n.z), as the scalar `orthonormal_basis`: −1 for n.z = −0.0 too (a `< 0` test
    // flipped the tangent there, and with it the anisotropic grazing lobe).
    let sign = F32x8(n.z.0.map(|z| 1.0_f32.copysign(z)));
    let a = F32x8::splat(-1.0) / (sign + n.z);
    let b = n.x * n.y * a;
    let onb = Vec3x8 { x: sign * n.x * n.x * a + 1.0, y: sign * b, z: -(sign * n.x) };
    let t1 = len2.gt(F32x8::splat(1e-12)).select3(t_unit, onb);
    let t2 = n.cross(t1);
    let cos_theta = cos_raw.clamp(0.0, 1.0);

    // --- The light in the local frame, and which side of it the point is on. ---
    let mut local = [Vec3x8::default(); 4];
    let mut nearest = Vec3x8::default();
    let mut best = F32x8::splat(f32::INFINITY);
    for (i, v) in light.vertices.iter().enumerate() {
        let rel = Vec3x8::splat(*v) - p.position;
        let d = rel.length_squared();
        let closer = d.lt(best);
        best = closer.select(d, best);
        nearest = closer.select3(rel, nearest);
        local[i] = Vec3x8 { x: t1.dot(rel), y: t2.dot(rel), z: n.dot(rel) };
    }
    // Twin of `shade::facing_from_nearest`: unresolvable within 3ε·Σ|n_i·nearest_i|.
    let side = -Vec3x8::splat(light.normal).dot(nearest);
    let n_abs = light.normal.abs();
    let terms = Vec3x8 { x: nearest.x.abs(), y: nearest.y.abs(), z: nearest.z.abs() }.dot(Vec3x8::splat(n_abs));
    let on_plane = side.abs().le(terms * (3.0 * f32::EPSILON));
    let facing = on_plane.select(zero, side.gt(zero).select(one, F32x8::splat(-1.0)));
    // Lit: not on the plane, and in front unless two-sided.
    let lit = facing.ne(zero).and(if light.two_sided { facing.ne(zero) } else { facing.gt(zero) });

    if !any(lit) {
        // Every lane is behind the light or on its plane: nothing to integrate.
        return ShadedBatch::default();
    }
    let roughness = m.roughness.clamp(0.0, 1.0);
    let (q, norm, fresnel) = sample_table(table, roughness, cos_theta);
    // `Ltc::try_from_inverse`'s singularity test; the identity where it fails (as `specular_ltc`).
    let det = q[0] * q[3] - q[1] * q[2];
    let regular = det.abs().gt(F32x8::splat(1e-20));
    let q =
        [regular.select(q[0], one), regular.select(q[1], zero), regular.select(q[2], zero), regular.select(q[3], one)];
    // M⁻¹ rows [[q0, 0, q2], [0, 1, 0], [q1, 0, q3]] (`Ltc::inverse_from_packed`).
    let tr = |v: Vec3x8| Vec3x8 { x: q[0] * v.x + q[2] * v.z, y: v.y, z: q[1] * v.x + q[3] * v.z };

    // Uniform branches skip a clip no lit lane needs (the common case of a light well above the
    // horizon): a polygon wholly above a plane is its own clip, and its integral is the same.
    let (sum_diff, sum_spec) = if !any(lit.and(any_below(&local))) {
        let mut t = [Vec3x8::default(); 4];
        for i in 0..4 {
            t[i] = tr(local[i]);
        }
        let spec = if any(lit.and(any_below(&t))) {
            let s0 = [t[0], t[1], t[2], t[3]];
            let e0 = [t[1], t[2], t[3], t[0]];
            let mut s1 = [Vec3x8::default(); 5];
            let mut e1 = [Vec3x8::default(); 5];
            clip_segments(&s0, &e0, &mut s1, &mut e1);
            sum_edges::<FAST, 5>(&s1, &e1)
        } else {
            sum_loop::<FAST, 4>(&t)
        };
        (sum_loop::<FAST, 4>(&local), spec)
    } else {
        // Clip at the surface's horizon: 4 segments → 5; diffuse (Lambert, the identity LTC) is
        // the form factor of the result.
        let s0 = [local[0], local[1], local[2], local[3]];
        let e0 = [local[1], local[2], local[3], local[0]];
        let mut s1 = [Vec3x8::default(); 5];
        let mut e1 = [Vec3x8::default(); 5];
        clip_segments(&s0, &e0, &mut s1, &mut e1);
        let diff = sum_edges::<FAST, 5>(&s1, &e1);
        // Specular: M⁻¹, clip at the cosine's horizon (5 → 6), integrate. Plain loops:
        // `array::map` is not always inlined, and a call boundary spills every lane.
        let mut s2 = [Vec3x8::default(); 5];
        let mut e2 = [Vec3x8::default(); 5];
        for i in 0..5 {
            s2[i] = tr(s1[i]);
            e2[i] = tr(e1[i]);
        }
        let mut s3 = [Vec3x8::default(); 6];
        let mut e3 = [Vec3x8::default(); 6];
        clip_segments(&s2, &e2, &mut s3, &mut e3);
        (diff, sum_edges::<FAST, 6>(&s3, &e3))
    };
    let i_diff = (facing * (sum_diff * -INV_TWO_PI)).max(zero);
    let i_spec = (facing * (sum_spec * -INV_TWO_PI)).max(zero);
    let i_spec = lit.select(i_spec, zero);
    let i_diff = lit.select(i_diff, zero);

    // --- Weights: Schlick through the table, Lambert diffuse. ---
    let met = m.metallic;
    let keep = one - met;
    let f0 = [
        m.dielectric_f0 * keep + m.base_color.x * met,
        m.dielectric_f0 * keep + m.base_color.y * met,
        m.dielectric_f0 * keep + m.base_color.z * met,
    ];
    let w = [
        f0[0] * norm + (one - f0[0]) * fresnel,
        f0[1] * norm + (one - f0[1]) * fresnel,
        f0[2] * norm + (one - f0[2]) * fresnel,
    ];
    let r = light.radiance;
    ShadedBatch {
        specular: Vec3x8 { x: w[0] * r.x * i_spec, y: w[1] * r.y * i_spec, z: w[2] * r.z * i_spec },
        diffuse: Vec3x8 {
            x: m.base_color.x * keep * r.x * i_diff,
            y: m.base_color.y * keep * r.y * i_diff,
            z: m.base_color.z * keep * r.z * i_diff,
        },
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn kernel_avx2<const FAST: bool>(
    p: &PointBatch,
    m: &MaterialBatch,
    light: &QuadLight,
    table: &LtcTable,
) -> ShadedBatch {
    kernel::<FAST>(p, m, light, table)
}

#[inline(never)]
fn kernel_baseline<const FAST: bool>(
    p: &PointBatch,
    m: &MaterialBatch,
    light: &QuadLight,
    table: &LtcTable,
) -> ShadedBatch {
    kernel::<FAST>(p, m, light, table)
}

/// Whether [`shade_batch`] runs the AVX2 build of the kernel on this CPU.
#[must_use]
pub fn uses_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Shades [`LANES`] points (each with its material) lit by one convex quad light, through the GGX
/// `table` (Fresnel included) with Lambert diffuse and exact horizon clipping: lane `i` equals
/// `shade(point_i, light, material_i, Tables { ggx: table, diffuse: None }, ShadeOptions { horizon:
/// Clip, edge })` to the tolerance in the module docs. Runs the AVX2 kernel where the CPU has it.
#[must_use]
pub fn shade_batch(
    points: &PointBatch,
    materials: &MaterialBatch,
    light: &QuadLight,
    table: &LtcTable,
    edge: EdgeMode,
) -> ShadedBatch {
    #[cfg(target_arch = "x86_64")]
    if uses_avx2() {
        // SAFETY: the CPU supports AVX2 (checked just above), the only requirement of the kernel.
        return unsafe {
            match edge {
                EdgeMode::Polynomial | EdgeMode::Exact => kernel_avx2::<false>(points, materials, light, table),
                EdgeMode::Fast => kernel_avx2::<true>(points, materials, light, table),
            }
        };
    }
    shade_batch_baseline(points, materials, light, table, edge)
}

/// [`shade_batch`] compiled for the baseline target only (SSE2 on x86-64), for comparison.
#[must_use]
pub fn shade_batch_baseline(
    points: &PointBatch,
    materials: &MaterialBatch,
    light: &QuadLight,
    table: &LtcTable,
    edge: EdgeMode,
) -> ShadedBatch {
    match edge {
        EdgeMode::Polynomial | EdgeMode::Exact => kernel_baseline::<false>(points, materials, light, table),
        EdgeMode::Fast => kernel_baseline::<true>(points, materials, light, table),
    }
}

/// Shades any number of points with one material and one quad light, [`LANES`] at a time
/// (the tail is padded), writing `out[i]` for `points[i]`.
///
/// # Panics
/// If `out` is shorter than `points`.
pub fn shade_many(
    points: &[ShadingPoint],
    material: &Material,
    light: &QuadLight,
    table: &LtcTable,
    edge: EdgeMode,
    out: &mut [Shaded],
) {
    assert!(out.len() >= points.len(), "out holds {} results, {} points given", out.len(), points.len());
    let m = MaterialBatch::splat(material);
    for (chunk, dst) in points.chunks(LANES).zip(out.chunks_mut(LANES)) {
        let r = shade_batch(&PointBatch::new(chunk), &m, light, table, edge);
        for (i, d) in dst.iter_mut().take(chunk.len()).enumerate() {
            *d = r.get(i);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Pcg32;
    use crate::{HorizonMode, ShadeOptions, Tables, shade};

    /// A seeded battery: points on random surfaces around random convex quads (rectangles and
    /// trapezoids), lights above, straddling and below the horizon, behind the point, two-sided.
    fn battery(seed: u64, count: usize) -> Vec<(Vec<ShadingPoint>, Vec<Material>, PolygonLight)> {
        let mut r = Pcg32::new(seed, 7);
        let mut u = move || r.next_f64() as f32;
        let unit = |u: &mut dyn FnMut() -> f32| {
            let z = 2.0 * u() - 1.0;
            let phi = TAU * u();
            let s = (1.0 - z * z).max(0.0).sqrt();
            Vec3::new(s * phi.cos(), s * phi.sin(), z)
        };
        (0..count)
            .map(|_| {
                let c = Vec3::new(u() - 0.5, 1.0 + u(), u() - 0.5) * 2.0;
                let nrm = unit(&mut u);
                let (tx, ty) = crate::numerics::orthonormal_basis(nrm);
                let (hx, hy) = (0.05 + u(), 0.05 + u());
                let taper = u() * 0.8;
                let verts = [
                    c - tx * hx - ty * hy,
                    c + tx * hx - ty * hy,
                    c + tx * hx * (1.0 - taper) + ty * hy,
                    c - tx * hx * (1.0 - taper) + ty * hy,
                ];
                let light = PolygonLight {
                    polygon: Polygon::new(&verts),
                    radiance: Vec3::new(1.0 + 9.0 * u(), 1.0 + 9.0 * u(), 1.0 + 9.0 * u()),
                    two_sided: u() < 0.3,
                };
                let mut pts = Vec::new();
                let mut mats = Vec::new();
                // A quarter of the batches coherent (normals towards a light that faces them: the
                // clip-free branches), the rest random (the general branch).
                let coherent = u() < 0.25;
                let light = if coherent && light.polygon.normal().dot(c) > 0.0 {
                    PolygonLight { polygon: light.polygon.reversed(), ..light }
                } else {
                    light
                };
                for _ in 0..LANES {
                    let position = Vec3::new(u() - 0.5, u() - 0.5, u() - 0.5) * 2.0;
                    let n = if coherent {
                        ((c - position).normalize() + unit(&mut u) * 0.2).normalize()
                    } else {
                        unit(&mut u)
                    };
                    // Views over the whole hemisphere of n, some exactly along it.
                    let mut v = unit(&mut u);
                    if v.dot(n) < 0.0 {
                        v = -v;
                    }
                    if u() < 0.1 {
                        v = n;
                    }
                    pts.push(ShadingPoint { position, normal: n, view: v });
                    mats.push(Material {
                        base_color: Vec3::new(u(), u(), u()),
                        metallic: if u() < 0.5 { 0.0 } else { u() },
                        roughness: if u() < 0.1 { 0.0 } else { u() },
                        dielectric_f0: 0.04,
                    });
                }
                (pts, mats, light)
            })
            .collect()
    }

    fn worst_difference(edge: EdgeMode, baseline: bool) -> (f32, usize) {
        let table = crate::defaults::ggx();
        let mut worst = 0.0_f32;
        let mut nonzero = 0;
        for (pts, mats, light) in battery(11, 400) {
            let quad = QuadLight::try_new(&light).unwrap();
            let (pb, mb) = (PointBatch::new(&pts), MaterialBatch::new(&mats));
            let out = if baseline {
                shade_batch_baseline(&pb, &mb, &quad, table, edge)
            } else {
                shade_batch(&pb, &mb, &quad, table, edge)
            };
            for i in 0..LANES {
                let opts = ShadeOptions { horizon: HorizonMode::Clip, edge };
                let s = shade(&pts[i], &light, &mats[i], Tables { ggx: table, diffuse: None }, opts);
                let b = out.get(i);
                let scale = light.radiance.max_element();
                for (x, y) in [(s.specular, b.specular), (s.diffuse, b.diffuse)] {
                    let d = (x - y).abs().max_element();
                    let tol = 1e-6 * scale + 1e-5 * x.abs().max_element();
                    assert!(d <= tol, "lane {i}: scalar {x} batch {y} (light {light:?}, point {:?})", pts[i]);
                    worst = worst.max(d / scale);
                    if x.max_element() > 0.0 {
                        nonzero += 1;
                    }
                }
            }
        }
        (worst, nonzero)
    }

    #[test]
    fn batch_matches_scalar_shade() {
        for edge in [EdgeMode::Polynomial, EdgeMode::Exact, EdgeMode::Fast] {
            for baseline in [false, true] {
                let (worst, nonzero) = worst_difference(edge, baseline);
                eprintln!("{edge:?} baseline={baseline}: worst |batch − scalar| / radiance = {worst:e}");
                // The battery must exercise lit lanes, not only culled ones.
                assert!(nonzero > 2000, "{nonzero}");
            }
        }
    }

    /// Degenerate lanes must give the scalar path's answer: views along ±normal (including a
    /// normal whose z is −0.0, where the fallback tangent's sign flips), lights touching the
    /// tangent plane from above (vertices 1e-7 … 1e-5 above it), lights through the point's
    /// plane and points on the light's plane.
    #[test]
    fn degenerate_lanes_match_scalar() {
        let table = crate::defaults::ggx();
        let mut r = Pcg32::new(23, 1);
        let mut u = move || r.next_f64() as f32;
        let mut worst = 0.0_f32;
        for case in 0..400 {
            let mut pts = Vec::new();
            let mut mats = Vec::new();
            // Normals with signed-zero components, views along them or against them.
            let normals = [
                Vec3::new(0.0, 1.0, -0.0),
                Vec3::new(0.0, -0.0, -1.0),
                Vec3::new(-0.0, 0.0, 1.0),
                Vec3::new(1.0, 0.0, -0.0),
                Vec3::new(0.6, 0.8, -0.0),
                Vec3::new(0.0, 0.0, -1.0),
                Vec3::Y,
                Vec3::new(-0.0, -1.0, -0.0),
            ];
            let h = [1e-7_f32, 1e-6, 1e-5, 0.0, -1e-7][case % 5];
            for (i, n) in normals.iter().enumerate() {
                let view = if i % 3 == 0 { -*n } else { *n };
                pts.push(ShadingPoint { position: Vec3::ZERO, normal: *n, view });
                mats.push(Material { roughness: u(), metallic: u(), ..Material::default() });
            }
            // A quad standing on the first normal's tangent plane (y = h), or lying in a plane
            // through the point.
            let (a, b) = (u() - 0.5, 0.2 + u());
            let verts = if case % 2 == 0 {
                [Vec3::new(a, h, 1.0), Vec3::new(a + b, h, 1.0), Vec3::new(a + b, h + b, 1.0), Vec3::new(a, h + b, 1.0)]
            } else {
                [Vec3::new(a, h, -b), Vec3::new(a + b, h, -b), Vec3::new(a + b, h, b), Vec3::new(a, h, b)]
            };
            for two_sided in [false, true] {
                for reverse in [false, true] {
                    let polygon = Polygon::new(&verts);
                    let polygon = if reverse { polygon.reversed() } else { polygon };
                    let light = PolygonLight { polygon, radiance: Vec3::splat(5.0), two_sided };
                    let quad = QuadLight::try_new(&light).unwrap();
                    let out = shade_batch(
                        &PointBatch::new(&pts),
                        &MaterialBatch::new(&mats),
                        &quad,
                        table,
                        EdgeMode::Polynomial,
                    );
                    for i in 0..LANES {
                        let opts = ShadeOptions { horizon: HorizonMode::Clip, edge: EdgeMode::Polynomial };
                        let sc = shade(&pts[i], &light, &mats[i], Tables { ggx: table, diffuse: None }, opts);
                        let b = out.get(i);
                        for (x, y) in [(sc.specular, b.specular), (sc.diffuse, b.diffuse)] {
                            let d = (x - y).abs().max_element();
                            // The battery's tolerance (see `batch_matches_scalar_shade`).
                            let tol = 1e-6 * 5.0 + 1e-5 * x.abs().max_element();
                            assert!(d <= tol, "case {case} lane {i}: scalar {x} batch {y} ({:?}, {light:?})", pts[i]);
                            worst = worst.max(d);
                        }
                    }
                }
            }
        }
        eprintln!("degenerate lanes: worst |batch − scalar| = {worst:e}");
    }

    #[test]
    fn polynomial_matches_atan2() {
        let mut worst = 0.0_f32;
        for i in 0..=10_000 {
            let x = i as f32 / 10_000.0;
            let c = 1.0 - x;
            let s = (1.0 - c * c).max(0.0).sqrt();
            let exact = if s > 0.0 { s.atan2(c) / s } else { 1.0 };
            let got = theta_over_sin(F32x8::splat(x)).0[0];
            worst = worst.max((got - exact).abs() / exact);
        }
        // 9.5e-8 measured against f64; atan2 in f32 adds its own half ulp.
        assert!(worst < 3e-7, "{worst}");
    }

    #[test]
    fn rejects_non_quads_and_concave_quads() {
        let tri = PolygonLight {
            polygon: Polygon::new(&[Vec3::ZERO, Vec3::X, Vec3::Y]),
            radiance: Vec3::ONE,
            two_sided: false,
        };
        assert_eq!(QuadLight::try_new(&tri), Err(BatchError::NotQuad { got: 3 }));
        let dart = PolygonLight {
            polygon: Polygon::new(&[
                Vec3::ZERO,
                Vec3::new(2.0, 0.0, 0.0),
                Vec3::new(0.5, 0.5, 0.0),
                Vec3::new(0.0, 2.0, 0.0),
            ]),
            radiance: Vec3::ONE,
            two_sided: false,
        };
        assert_eq!(QuadLight::try_new(&dart), Err(BatchError::NotConvex));
    }

    #[test]
    fn shade_many_pads_the_tail() {
        let (pts, _, light) = battery(3, 1).remove(0);
        let quad = QuadLight::try_new(&light).unwrap();
        let m = Material::default();
        let table = crate::defaults::ggx();
        let mut out = vec![Shaded::default(); 5];
        shade_many(&pts[..5], &m, &quad, table, EdgeMode::Exact, &mut out);
        let full = shade_batch(&PointBatch::new(&pts), &MaterialBatch::splat(&m), &quad, table, EdgeMode::Exact);
        for (i, o) in out.iter().enumerate() {
            assert_eq!(*o, full.get(i));
        }
    }
}
