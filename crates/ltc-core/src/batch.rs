//! Batched shading: [`LANES`] shading points × one convex quad light, structure of arrays, f32 lanes.
//!
//! The same computation as [`crate::shade()`] with [`HorizonMode::Clip`](crate::HorizonMode::Clip)
//! and Lambert diffuse (`Tables { diffuse: None, .. }`), rewritten so that every step acts on
//! [`LANES`] lanes at once. Each operation of [`F32x8`] is a fixed-length loop over the lanes that
//! LLVM turns into one AVX2 instruction (the kernel is compiled twice and picked at run time:
//! AVX2 + FMA where the CPU has them, the baseline target's SSE2 otherwise); there is no per-lane
//! branch, only uniform ones (taken when all 8 lanes agree).
//!
//! Three operations have no portable form and are issued by hand in the AVX2 build (a const
//! parameter of the kernel says which build it is): `1/√x` from the hardware estimate and one
//! Newton step (≤ 4e-7 relative, instead of a square root and a divide per normalization), fused
//! multiply-adds in the edge integral, the polynomial and `M⁻¹` (not in the clip, whose crossing
//! points must round as the scalar twin's do), and the table lookup as 256-bit loads and a
//! transpose. Measured on the bench scene (`cargo bench -p ltc-core --bench shade`, its ratio rounds,
//! 2-core AMD EPYC Zen 3, 2026-12-17): 0.37× the paper's scalar algorithm before these, 0.18× after.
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
//! * **Table lookups** are the one gather: per lane, the two texel pairs of rows `y0` and `y1` of
//!   both planes (4 runs of 8 floats), blended per lane and transposed into channels.
//!
//! Agreement with [`crate::shade()`]: every output channel within `1e-6 × radiance + 1e-5 × |scalar|`
//! (tested on a seeded battery of 3200 points; measured max 1.2e-7 × radiance with exact edges,
//! 1.1e-7 with the fast fit, both builds; differences come from `1/√x`, the fused operations, the
//! polynomial, the summation order and one reciprocal in the clip).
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
use std::f32::consts::PI;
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
    /// Lane `j` as a vector.
    #[inline(always)]
    #[must_use]
    pub fn lane(&self, j: usize) -> Vec3 {
        Vec3::new(self.x.0[j], self.y.0[j], self.z.0[j])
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
    /// `Vec3::normalize_or_zero` lane-wise, bit for bit: times the reciprocal of the length, zero
    /// where that reciprocal is not finite and positive. The test is `|v|² > 0 && 1/|v| > 0`: the
    /// first fails where the reciprocal is ∞ (`|v|² = 0`; a subnormal `|v|²` has `|v| ≥ 3.7e-23`,
    /// whose reciprocal is finite), the second where it is 0 (`|v|² = ∞`), both for NaN. (Written
    /// as `0 < 1/|v| < ∞`, LLVM folds the two compares into a scalar float-class test per lane.)
    /// The exact path of [`crate::edge::form_factor_z_pair`]; the kernel's own `normalize` trades
    /// exactness for a reciprocal square root.
    #[inline(always)]
    #[must_use]
    pub fn normalize_or_zero(self) -> Self {
        let zero = F32x8::splat(0.0);
        let l2 = self.length_squared();
        let rcp = F32x8::splat(1.0) / l2.sqrt();
        l2.gt(zero).and(rcp.gt(zero)).select3(self.scale(rcp), Self::default())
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

/// The hardware estimate of `1/√x` (relative error ≤ 1.5·2⁻¹², `rsqrtps`), for normal positive
/// `x`; `AVX` says the caller is the AVX2 kernel (see [`kernel`]).
#[inline(always)]
fn rsqrt_estimate<const AVX: bool>(x: F32x8) -> F32x8 {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{
            _mm_load_ps, _mm_rsqrt_ps, _mm_store_ps, _mm256_load_ps, _mm256_rsqrt_ps, _mm256_store_ps,
        };
        let mut o = F32x8::default();
        // SAFETY: `F32x8` is 32-byte aligned and 8 floats long, so both aligned loads and stores
        // are in bounds. SSE is part of the x86-64 baseline; `AVX` is true only in the kernel
        // built by `kernel_avx2`, which runs after the CPU was checked for AVX2 (a superset).
        unsafe {
            if AVX {
                _mm256_store_ps(o.0.as_mut_ptr(), _mm256_rsqrt_ps(_mm256_load_ps(x.0.as_ptr())));
            } else {
                _mm_store_ps(o.0.as_mut_ptr(), _mm_rsqrt_ps(_mm_load_ps(x.0.as_ptr())));
                _mm_store_ps(o.0[4..].as_mut_ptr(), _mm_rsqrt_ps(_mm_load_ps(x.0[4..].as_ptr())));
            }
        }
        o
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        F32x8::splat(1.0) / x.sqrt()
    }
}

/// `1/√x` for `x ≥ f32::MIN_POSITIVE` (the callers raise smaller values to it: the estimate
/// flushes subnormals to 0 and would return ∞): the estimate refined by one Newton step
/// `y (3 − x y²) / 2`, which turns its relative error `e` into `−(3/2) e² − e³/2`, at most
/// 2.1e-7, plus the rounding of the step's 5 operations: ≤ 4e-7 in all (measured 1.95e-7 on
/// Zen 3, both builds: `rsqrt_within_its_bound`). Two multiplies and a subtract cost less than the square root and the divide
/// they replace (latency 14 + 11 cycles on Zen 3, 12 + 11 on Skylake, and not pipelined).
#[inline(always)]
fn rsqrt<const AVX: bool>(x: F32x8) -> F32x8 {
    let y = rsqrt_estimate::<AVX>(x);
    y * madd::<AVX>(-(x * 0.5) * y, y, F32x8::splat(1.5))
}

/// `a b + c`: one fused multiply-add in the AVX2 kernel (which also has FMA; one rounding
/// instead of two), a multiply and an add in the baseline build.
#[inline(always)]
fn madd<const AVX: bool>(a: F32x8, b: F32x8, c: F32x8) -> F32x8 {
    if AVX {
        let mut o = [0.0; LANES];
        for i in 0..LANES {
            o[i] = a.0[i].mul_add(b.0[i], c.0[i]);
        }
        F32x8(o)
    } else {
        a * b + c
    }
}

/// `a · b` with [`madd`].
#[inline(always)]
fn dot<const AVX: bool>(a: Vec3x8, b: Vec3x8) -> F32x8 {
    madd::<AVX>(a.z, b.z, madd::<AVX>(a.y, b.y, a.x * b.x))
}

/// `a × b` with [`madd`].
#[inline(always)]
fn cross<const AVX: bool>(a: Vec3x8, b: Vec3x8) -> Vec3x8 {
    Vec3x8 {
        x: madd::<AVX>(a.y, b.z, -(b.y * a.z)),
        y: madd::<AVX>(a.z, b.x, -(b.z * a.x)),
        z: madd::<AVX>(a.x, b.y, -(b.x * a.y)),
    }
}

/// `v / |v|`, and 0 for a zero vector (whose squared length is raised to the smallest normal
/// f32 first: a zero vector is scaled by a finite 9.2e18 instead of ∞); differs from glam's
/// `normalize_or_zero` only for vectors shorter than 1.1e-19, and by [`rsqrt`]'s error.
#[inline(always)]
fn normalize<const AVX: bool>(v: Vec3x8) -> Vec3x8 {
    v.scale(inv_length::<AVX>(v))
}

/// `1/|v|`, raised as in [`normalize`].
#[inline(always)]
fn inv_length<const AVX: bool>(v: Vec3x8) -> F32x8 {
    rsqrt::<AVX>(dot::<AVX>(v, v).max(F32x8::splat(f32::MIN_POSITIVE)))
}

/// Lane-wise `z` of the edge vector of segment `(s, e)` (any length; zero tolerated): the
/// contribution of the segment to `Σ θ n̂` (`edge_vector(a, b).z` / `edge_vector_fast(a, b).z`).
#[inline(always)]
fn edge_z<const FAST: bool, const AVX: bool>(s: Vec3x8, e: Vec3x8) -> F32x8 {
    edge_z_unit::<FAST, AVX>(normalize::<AVX>(s), normalize::<AVX>(e))
}

/// [`edge_z`] for unit (or zero) `a`, `b`.
#[inline(always)]
fn edge_z_unit<const FAST: bool, const AVX: bool>(a: Vec3x8, b: Vec3x8) -> F32x8 {
    let d = b - a;
    let dot = dot::<AVX>(a, b);
    let zero = F32x8::splat(0.0);
    if FAST {
        // Twin of `edge_vector_fast` (Heitz & Hill 2017): the cubic rational fit, with
        // sin θ = |a × (b − a)| for the obtuse lanes (see `edge_vector_fast` for why not
        // √(1 − x²)).
        let c = cross::<AVX>(a, d);
        let v = crate::edge::fast_fit(dot.abs());
        c.z * obtuse_branch::<AVX>(dot.gt(zero), v, c)
    } else {
        // a × (b − a): accurate for short edges (see `edge_vector`).
        let c = cross::<AVX>(a, d);
        let pos = dot.gt(zero);
        let x = pos.select(F32x8::splat(1.0) - dot, F32x8::splat(1.0) + dot);
        let g = crate::edge::estrin9_by(x, crate::edge::THETA_OVER_SIN.map(F32x8::splat), madd::<AVX>);
        c.z * obtuse_branch::<AVX>(pos, g, c)
    }
}

/// `θ/sin θ` from `g`, its value (acute lanes, `pos`) or the supplement's (obtuse lanes:
/// `π/sin θ − g` with `sin θ = |c|`). Only obtuse lanes need `1/sin θ`, and most edges of a light
/// of moderate size are acute in all 8 lanes: a uniform branch skips the reciprocal square root
/// there. [`inv_length`] keeps ∞ out of exactly coincident points, whose `c` is 0 anyway.
#[inline(always)]
fn obtuse_branch<const AVX: bool>(pos: Mask8, g: F32x8, c: Vec3x8) -> F32x8 {
    if all(pos) { g } else { pos.select(g, F32x8::splat(PI) * inv_length::<AVX>(c) - g) }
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
        // Not fused: the crossing point of an edge that grazes the plane moves with the rounding,
        // and the scalar twin rounds twice (`degenerate_lanes_match_scalar` caught a fused one).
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
fn sum_edges<const FAST: bool, const AVX: bool, const N: usize>(s: &[Vec3x8; N], e: &[Vec3x8; N]) -> F32x8 {
    let mut sum = F32x8::splat(0.0);
    for i in 0..N {
        sum = sum + edge_z::<FAST, AVX>(s[i], e[i]);
    }
    sum
}

/// `z` of the vector form factor of the closed polygon `v` (no clipping), without the `−1/(2π)`
/// factor: each vertex normalized once, as `form_factor_vector` does.
#[inline(always)]
fn sum_loop<const FAST: bool, const AVX: bool, const N: usize>(v: &[Vec3x8; N]) -> F32x8 {
    let mut u = [Vec3x8::default(); N];
    for i in 0..N {
        u[i] = normalize::<AVX>(v[i]);
    }
    let mut sum = F32x8::splat(0.0);
    for i in 0..N {
        sum = sum + edge_z_unit::<FAST, AVX>(u[i], u[(i + 1) % N]);
    }
    sum
}

/// Whether any lane of `m` is set (a uniform branch: one `vmovmskps`).
#[inline(always)]
fn any(m: Mask8) -> bool {
    m.0.iter().fold(0, |a, &b| a | b) != 0
}

/// Whether every lane of `m` is set.
#[inline(always)]
pub(crate) fn all(m: Mask8) -> bool {
    m.0.iter().fold(u32::MAX, |a, &b| a & b) == u32::MAX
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
///
/// Texels are read in pairs: the two corners of a row, `x0` and `x0 + 1`, are 8 contiguous
/// floats of a plane, so each lane reads 4 runs of 8 floats (2 rows × 2 planes) and blends them
/// as 8-float vectors, one vector per lane holding all channels; the AVX2 build then transposes
/// the 8 lane vectors into 8 channel vectors. (24 `vgatherdps`, one per channel and corner, took
/// a quarter of the kernel on Zen 3.) At the table's last column the pair is `(N − 2, N − 1)`
/// with weight 1 instead of `(N − 1, N − 1)` with weight 0: the same texel, to one rounding.
#[inline(always)]
fn sample_table<const AVX: bool>(table: &LtcTable, roughness: F32x8, cos_theta: F32x8) -> ([F32x8; 4], F32x8, F32x8) {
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
    let last = (n - 1) as f32;
    // Texel indices, clamped to the edge, lane-wise (the clamp also maps NaN to 0); the pair's
    // first column at most N − 2 (tables are at least 2 wide), its weight raised by as much.
    let x0 = fx.clamp(0.0, last);
    let pair = x0.min(F32x8::splat(last - 1.0));
    let wx = (tx - fx) + (x0 - pair);
    let wy = ty - fy;
    let y0 = fy.clamp(0.0, last);
    let y1 = (y0 + 1.0).min(F32x8::splat(last));
    // Float offsets of texels (pair, y0) and (pair, y1) in a plane of 4 floats per texel.
    let ni = n as i32;
    // SAFETY (`to_int_unchecked`): every value is finite and in [0, N − 1] by the clamps.
    let int = |v: f32| unsafe { v.to_int_unchecked::<i32>() };
    let mut o0 = [0_i32; LANES];
    let mut o1 = [0_i32; LANES];
    for l in 0..LANES {
        o0[l] = (int(y0.0[l]) * ni + int(pair.0[l])) * 4;
        o1[l] = (int(y1.0[l]) * ni + int(pair.0[l])) * 4;
    }
    let (inv, mag) = (table.inv_plane().as_flattened(), table.mag_plane().as_flattened());
    // Each run is 8 floats from an offset ≥ 0; row y1 ≥ y0 has the largest. True by the clamps
    // (pair ≤ N − 2, y1 ≤ N − 1), checked once for all 32 reads.
    let max = o1.iter().fold(0, |m, &i| m.max(i)) as usize;
    assert!(max + 8 <= inv.len() && max + 8 <= mag.len(), "table offset {max} out of its planes");
    #[cfg(target_arch = "x86_64")]
    if AVX {
        // SAFETY: offsets in bounds (checked above); `AVX` is true only in the kernel built by
        // `kernel_avx2`, which runs after the CPU was checked for AVX2 and FMA.
        let c = unsafe { blend_avx2(inv, mag, &o0, &o1, wx, wy) };
        return ([c[0], c[1], c[2], c[3]], c[4], c[5]);
    }
    let mut c = [F32x8::default(); 6];
    for l in 0..LANES {
        let run = |plane: &[f32], o: i32| -> [f32; 8] { plane[o as usize..o as usize + 8].try_into().unwrap() };
        let (r0, r1, s0, s1) = (run(inv, o0[l]), run(inv, o1[l]), run(mag, o0[l]), run(mag, o1[l]));
        let (wx, wy) = (wx.0[l], wy.0[l]);
        for ch in 0..6 {
            let (row0, row1, k) = if ch < 4 { (&r0, &r1, ch) } else { (&s0, &s1, ch - 4) };
            let top = row0[k] + wx * (row0[k + 4] - row0[k]);
            let bottom = row1[k] + wx * (row1[k + 4] - row1[k]);
            c[ch].0[l] = top + wy * (bottom - top);
        }
    }
    ([c[0], c[1], c[2], c[3]], c[4], c[5])
}

/// The AVX2 blend of [`sample_table`]: per lane, the 4 runs as 256-bit loads, the corners
/// regrouped as `[inv | mag]` vectors, the blend (unfused, as the scalar `LtcTable::bilinear`
/// rounds), then an 8 × 8 transpose of the lane vectors into channel vectors.
///
/// # Safety
/// The CPU has AVX2 and FMA; `o + 8 ≤ len` for every offset in `o0`, `o1` and both planes.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn blend_avx2(
    inv: &[f32],
    mag: &[f32],
    o0: &[i32; LANES],
    o1: &[i32; LANES],
    wx: F32x8,
    wy: F32x8,
) -> [F32x8; 6] {
    use std::arch::x86_64::{
        __m256, _mm256_add_ps, _mm256_loadu_ps, _mm256_mul_ps, _mm256_permute2f128_ps, _mm256_set1_ps,
        _mm256_shuffle_ps, _mm256_store_ps, _mm256_sub_ps, _mm256_unpackhi_ps, _mm256_unpacklo_ps,
    };
    let lerp = |a: __m256, b: __m256, w: __m256| _mm256_add_ps(a, _mm256_mul_ps(w, _mm256_sub_ps(b, a)));
    let mut r = [_mm256_set1_ps(0.0); LANES];
    for l in 0..LANES {
        // SAFETY: in bounds by the caller's contract.
        let load = |plane: &[f32], o: i32| unsafe { _mm256_loadu_ps(plane.as_ptr().add(o as usize)) };
        let (r0, r1, s0, s1) = (load(inv, o0[l]), load(inv, o1[l]), load(mag, o0[l]), load(mag, o1[l]));
        // [inv | mag] of corners 00, 10, 01, 11.
        let c00 = _mm256_permute2f128_ps::<0x20>(r0, s0);
        let c10 = _mm256_permute2f128_ps::<0x31>(r0, s0);
        let c01 = _mm256_permute2f128_ps::<0x20>(r1, s1);
        let c11 = _mm256_permute2f128_ps::<0x31>(r1, s1);
        let (wx, wy) = (_mm256_set1_ps(wx.0[l]), _mm256_set1_ps(wy.0[l]));
        r[l] = lerp(lerp(c00, c10, wx), lerp(c01, c11, wx), wy);
    }
    // Transpose: t = pairs of lanes interleaved, u = quads, then the 128-bit halves regrouped.
    let t = [
        _mm256_unpacklo_ps(r[0], r[1]),
        _mm256_unpackhi_ps(r[0], r[1]),
        _mm256_unpacklo_ps(r[2], r[3]),
        _mm256_unpackhi_ps(r[2], r[3]),
        _mm256_unpacklo_ps(r[4], r[5]),
        _mm256_unpackhi_ps(r[4], r[5]),
        _mm256_unpacklo_ps(r[6], r[7]),
        _mm256_unpackhi_ps(r[6], r[7]),
    ];
    // u[k]: channels k | k + 4 (k = 0..3) of lanes 0–3, then u[4 + k] the same of lanes 4–7.
    let u = [
        _mm256_shuffle_ps::<0x44>(t[0], t[2]),
        _mm256_shuffle_ps::<0xEE>(t[0], t[2]),
        _mm256_shuffle_ps::<0x44>(t[1], t[3]),
        _mm256_shuffle_ps::<0xEE>(t[1], t[3]),
        _mm256_shuffle_ps::<0x44>(t[4], t[6]),
        _mm256_shuffle_ps::<0xEE>(t[4], t[6]),
        _mm256_shuffle_ps::<0x44>(t[5], t[7]),
        _mm256_shuffle_ps::<0xEE>(t[5], t[7]),
    ];
    let ch = [
        _mm256_permute2f128_ps::<0x20>(u[0], u[4]),
        _mm256_permute2f128_ps::<0x20>(u[1], u[5]),
        _mm256_permute2f128_ps::<0x20>(u[2], u[6]),
        _mm256_permute2f128_ps::<0x20>(u[3], u[7]),
        _mm256_permute2f128_ps::<0x31>(u[0], u[4]),
        _mm256_permute2f128_ps::<0x31>(u[1], u[5]),
    ];
    let mut out = [F32x8::default(); 6];
    for (o, c) in out.iter_mut().zip(ch) {
        // SAFETY: `F32x8` is 32-byte aligned and 8 floats long.
        unsafe { _mm256_store_ps(o.0.as_mut_ptr(), c) };
    }
    out
}

/// The kernel, compiled once per instruction set by the wrappers below.
#[inline(always)]
fn kernel<const FAST: bool, const AVX: bool>(
    p: &PointBatch,
    m: &MaterialBatch,
    light: &QuadLight,
    table: &LtcTable,
) -> ShadedBatch {
    let zero = F32x8::splat(0.0);
    let one = F32x8::splat(1.0);
    // --- Shading frame (twin of `shading_frame`, Gram–Schmidt twice). ---
    let n = p.normal;
    let cos_raw = n.dot(p.view);
    let t = p.view - n.scale(cos_raw);
    let t = t - n.scale(n.dot(t));
    let len2 = t.length_squared();
    let t_unit = t.scale(rsqrt::<AVX>(len2.max(F32x8::splat(f32::MIN_POSITIVE))));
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
    let (q, norm, fresnel) = sample_table::<AVX>(table, roughness, cos_theta);
    // `Ltc::try_from_inverse`'s singularity test; the identity where it fails (as `specular_ltc`).
    let det = q[0] * q[3] - q[1] * q[2];
    let regular = det.abs().gt(F32x8::splat(1e-20));
    let q =
        [regular.select(q[0], one), regular.select(q[1], zero), regular.select(q[2], zero), regular.select(q[3], one)];
    // M⁻¹ rows [[q0, 0, q2], [0, 1, 0], [q1, 0, q3]] (`Ltc::inverse_from_packed`).
    let tr =
        |v: Vec3x8| Vec3x8 { x: madd::<AVX>(q[0], v.x, q[2] * v.z), y: v.y, z: madd::<AVX>(q[1], v.x, q[3] * v.z) };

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
            sum_edges::<FAST, AVX, 5>(&s1, &e1)
        } else {
            sum_loop::<FAST, AVX, 4>(&t)
        };
        (sum_loop::<FAST, AVX, 4>(&local), spec)
    } else {
        // Clip at the surface's horizon: 4 segments → 5; diffuse (Lambert, the identity LTC) is
        // the form factor of the result.
        let s0 = [local[0], local[1], local[2], local[3]];
        let e0 = [local[1], local[2], local[3], local[0]];
        let mut s1 = [Vec3x8::default(); 5];
        let mut e1 = [Vec3x8::default(); 5];
        clip_segments(&s0, &e0, &mut s1, &mut e1);
        let diff = sum_edges::<FAST, AVX, 5>(&s1, &e1);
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
        (diff, sum_edges::<FAST, AVX, 6>(&s3, &e3))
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
#[target_feature(enable = "avx2,fma")]
unsafe fn kernel_avx2<const FAST: bool>(
    p: &PointBatch,
    m: &MaterialBatch,
    light: &QuadLight,
    table: &LtcTable,
) -> ShadedBatch {
    kernel::<FAST, true>(p, m, light, table)
}

#[inline(never)]
fn kernel_baseline<const FAST: bool>(
    p: &PointBatch,
    m: &MaterialBatch,
    light: &QuadLight,
    table: &LtcTable,
) -> ShadedBatch {
    kernel::<FAST, false>(p, m, light, table)
}

/// Whether [`shade_batch`] runs the AVX2 (+ FMA) build of the kernel on this CPU.
#[must_use]
pub fn uses_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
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
            let phi = std::f32::consts::TAU * u();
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

    /// `rsqrt` against f64 over every binade of the normal f32 range (random mantissas), in
    /// both builds of the kernel: within the bound derived in its docs.
    #[test]
    fn rsqrt_within_its_bound() {
        let mut rng = crate::rng::Pcg32::new(5, 0);
        for avx in [false, true] {
            if avx && !uses_avx2() {
                continue;
            }
            let mut worst = 0.0_f64;
            for e in -126..128 {
                for _ in 0..64 {
                    let x = F32x8(std::array::from_fn(|_| (1.0 + rng.next_f32()) * 2f32.powi(e)));
                    let y = if avx { rsqrt::<true>(x) } else { rsqrt::<false>(x) };
                    for l in 0..LANES {
                        let r = 1.0 / f64::from(x.0[l]).sqrt();
                        worst = worst.max((f64::from(y.0[l]) - r).abs() / r);
                    }
                }
            }
            eprintln!("rsqrt (avx {avx}): max relative error {worst:e}");
            assert!(worst <= 4e-7, "{worst:e}");
        }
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
