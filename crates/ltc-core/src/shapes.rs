//! Disk (ellipse), sphere, line and tube lights with LTCs (Heitz & Hill 2017, "Real-Time Line-
//! and Disk-Light Shading with Linearly Transformed Cosines", SIGGRAPH 2017 course).
//!
//! Frame, units and sides are the crate's (see the crate docs); every shape here has constant
//! radiance, like a [`crate::PolygonLight`].
//!
//! ## Method, and where it approximates
//! * **Disk / ellipse** `c + u cos t + v sin t`: a linear map keeps an ellipse an ellipse, so
//!   `M⁻¹` gives the ellipse `(M⁻¹c, M⁻¹u, M⁻¹v)` in the cosine's space. The directions it covers
//!   form an elliptic cone; its quadric's dual is `S = u'u'ᵀ + v'v'ᵀ − c'c'ᵀ` (a plane `k` is
//!   tangent iff `(k·c')² = (k·u')² + (k·v')²`), whose one negative eigenvalue `μ` has the cone's
//!   axis as eigenvector. The cone's form factor about its own axis is exact:
//!   `F = |det(u', v', c')| / √(|μ|·p′(μ))` (`p` the characteristic polynomial of `S`; on the axis
//!   of a circular disk it is `r²/(r² + h²)`). The cone is then replaced by the **sphere cap**
//!   with the same axis and the same form factor, integrated with the horizon-clipped sphere
//!   ([`crate::sphere_form_factor`]): exact while the cone is wholly above the cosine's horizon,
//!   an approximation (the cap is round, the cone elliptic) where it straddles it. Unlike the
//!   polygon path the *surface's* horizon is not clipped: where a disk straddles it, the LTC's
//!   mass below the horizon is collected. Both limits are measured in `docs/ACCURACY.md`.
//! * **Sphere**: the disk that subtends the same cone (the circle where the tangent rays touch the
//!   sphere: centre `c·cos²σ`, radius `R cos σ`), so the sphere's integral is the disk's. For the
//!   cosine itself (Lambert) the cone is the sphere's and the result is exact, horizon included.
//! * **Line** (thin cylinder of radius `R`): a cylinder element `dl` subtends
//!   `dω = 2R·|P × T|/|P|³ dl` (its silhouette is `2R` wide whatever the view); with the LTC's
//!   Jacobian the integral becomes the closed-form integral of the clamped cosine along the
//!   transformed segment, `2R·det(M⁻¹)·d/(π|B|h²) · ∫ cos φ · ẑ·Q̂(φ) dφ`, `B = M⁻¹T` and `h` the
//!   transformed line's distance to the origin (Heitz & Hill 2017, the line integral; our form in
//!   the line's own angle `φ`). The segment is clipped exactly at both the surface's and the
//!   cosine's horizon (both are linear in the line's parameter). Approximation: thin, `R ≪ d`.
//! * **Tube** (capsule = cylinder + two half-spheres): the cylinder's body as the quad between its
//!   two silhouette generators (the tangent lines parallel to the axis: the outline of the body
//!   exactly, up to its round ends), integrated by the polygon path with its exact horizon
//!   clipping, plus half of the sphere integral at each end, the caps' outlines being two
//!   half-disks. Approximations: the body's round ends against the quad's straight ones, and
//!   halving a cap (exact only where the lobe is constant across the cap).
//!
//! Twins: the f64 reference [`integrate_shape_f64`] (an independent Jacobi eigen-solver for the
//! ellipse) and the Monte Carlo ground truth [`crate::ground_truth::shapes`]. The WGSL twins are
//! not written yet.

use crate::edge::sphere_form_factor_f64;
use crate::error::{LtcError, ShapeError};
use crate::ltc::{Ltc, LtcF64};
use crate::numerics::{angle_between, angle_between_f64, orthonormal_basis, orthonormal_basis_f64};
use crate::shade::{
    InvM, LobeMat, Material, PointLobes, ShadeOptions, Shaded, ShadingPoint, Tables, combine_lobes,
    facing_from_nearest, point_lobes, quad_integral, shading_frame, sphere_integral, validate_inputs,
};
use crate::table::LtcTable;
use glam::{DMat3, DVec3, Mat3, Vec3};
use std::f32::consts::FRAC_1_PI;

/// A disk or ellipse light `center + axis_u·cos t + axis_v·sin t`: emits from its front, the side
/// `axis_u × axis_v` points to (counter-clockwise seen from the front, as for polygons). The axes
/// need not be orthogonal (any affine image of a circle is an ellipse), only independent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disk {
    center: Vec3,
    axis_u: Vec3,
    axis_v: Vec3,
    // Unit front normal, computed in f64 and rounded once (as `Polygon::normal`): the facing
    // test's error bound relies on it.
    normal: Vec3,
}

impl Disk {
    /// An ellipse from its centre and two half-axes.
    ///
    /// # Errors
    /// [`ShapeError::NonFinite`], or [`ShapeError::DegenerateAxes`] for zero or parallel axes
    /// (`|u × v| ≤ 1e-6·|u|·|v|`).
    pub fn try_new(center: Vec3, axis_u: Vec3, axis_v: Vec3) -> Result<Self, LtcError> {
        if !(center.is_finite() && axis_u.is_finite() && axis_v.is_finite()) {
            return Err(ShapeError::NonFinite { what: "disk centre or axis" }.into());
        }
        let area = axis_u.cross(axis_v).length();
        // Relative: below ~f32 rounding of |u|·|v| the cross product is no area at all.
        if !(area > 1e-6 * axis_u.length() * axis_v.length()) || !area.is_finite() {
            return Err(ShapeError::DegenerateAxes { area }.into());
        }
        let normal = axis_u.as_dvec3().cross(axis_v.as_dvec3()).normalize().as_vec3();
        Ok(Self { center, axis_u, axis_v, normal })
    }

    /// [`Disk::try_new`] for input known to be valid.
    ///
    /// # Panics
    /// If the input is invalid.
    #[must_use]
    pub fn new(center: Vec3, axis_u: Vec3, axis_v: Vec3) -> Self {
        Self::try_new(center, axis_u, axis_v).unwrap_or_else(|e| panic!("invalid disk: {e}"))
    }

    /// A circular disk of `radius` emitting towards `normal` (any non-zero length).
    ///
    /// # Errors
    /// [`ShapeError::NonFinite`], [`ShapeError::Radius`] for a radius ≤ 0, or
    /// [`ShapeError::DegenerateAxes`] for a zero normal.
    pub fn try_circle(center: Vec3, normal: Vec3, radius: f32) -> Result<Self, LtcError> {
        if !(center.is_finite() && normal.is_finite() && radius.is_finite()) {
            return Err(ShapeError::NonFinite { what: "disk centre, normal or radius" }.into());
        }
        if !(radius > 0.0) {
            return Err(ShapeError::Radius { radius }.into());
        }
        let n = crate::shade::unit_for_shading(normal).ok_or(ShapeError::DegenerateAxes { area: 0.0 })?;
        // Duff et al.'s basis is right-handed: t × b = n, so the disk faces `normal`.
        let (t, b) = orthonormal_basis(n);
        Self::try_new(center, radius * t, radius * b)
    }

    /// [`Disk::try_circle`] for input known to be valid.
    ///
    /// # Panics
    /// If the input is invalid.
    #[must_use]
    pub fn circle(center: Vec3, normal: Vec3, radius: f32) -> Self {
        Self::try_circle(center, normal, radius).unwrap_or_else(|e| panic!("invalid disk: {e}"))
    }

    /// Centre.
    #[must_use]
    pub fn center(&self) -> Vec3 {
        self.center
    }
    /// First half-axis.
    #[must_use]
    pub fn axis_u(&self) -> Vec3 {
        self.axis_u
    }
    /// Second half-axis.
    #[must_use]
    pub fn axis_v(&self) -> Vec3 {
        self.axis_v
    }
    /// Unit front normal, `axis_u × axis_v` normalized.
    #[must_use]
    pub fn normal(&self) -> Vec3 {
        self.normal
    }
    /// Area `π·|u × v|`.
    #[must_use]
    pub fn area(&self) -> f32 {
        std::f32::consts::PI * self.axis_u.cross(self.axis_v).length()
    }
}

/// A spherical light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    center: Vec3,
    radius: f32,
}

impl Sphere {
    /// # Errors
    /// [`ShapeError::NonFinite`] or [`ShapeError::Radius`] (≤ 0).
    pub fn try_new(center: Vec3, radius: f32) -> Result<Self, LtcError> {
        if !(center.is_finite() && radius.is_finite()) {
            return Err(ShapeError::NonFinite { what: "sphere centre or radius" }.into());
        }
        if !(radius > 0.0) {
            return Err(ShapeError::Radius { radius }.into());
        }
        Ok(Self { center, radius })
    }
    /// # Panics
    /// If the input is invalid (see [`Sphere::try_new`]).
    #[must_use]
    pub fn new(center: Vec3, radius: f32) -> Self {
        Self::try_new(center, radius).unwrap_or_else(|e| panic!("invalid sphere: {e}"))
    }
    /// Centre.
    #[must_use]
    pub fn center(&self) -> Vec3 {
        self.center
    }
    /// Radius.
    #[must_use]
    pub fn radius(&self) -> f32 {
        self.radius
    }
}

/// A segment `a — b` with a radius: a thin cylinder (no caps) for [`Line`], a capsule for
/// [`Tube`].
#[derive(Clone, Copy, Debug, PartialEq)]
struct Segment {
    a: Vec3,
    b: Vec3,
    radius: f32,
}

impl Segment {
    fn try_new(a: Vec3, b: Vec3, radius: f32, what: &'static str) -> Result<Self, LtcError> {
        if !(a.is_finite() && b.is_finite() && radius.is_finite()) {
            return Err(ShapeError::NonFinite { what }.into());
        }
        if !(radius > 0.0) {
            return Err(ShapeError::Radius { radius }.into());
        }
        let length = (b - a).length();
        // Relative to the end points' magnitude: a shorter difference is rounding, not a segment.
        if !(length > 4.0 * f32::EPSILON * a.abs().max(b.abs()).max_element()) || !length.is_finite() {
            return Err(ShapeError::ZeroLength { length }.into());
        }
        Ok(Self { a, b, radius })
    }
}

/// A line light: the segment `a — b` as a thin cylinder of `radius` (no end caps). The radius
/// only scales the light (a cylinder's silhouette is `2·radius` wide from any side, Heitz & Hill
/// 2017); the shading assumes it is small against the distance to the point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Line(Segment);

impl Line {
    /// # Errors
    /// [`ShapeError::NonFinite`], [`ShapeError::Radius`] (≤ 0) or [`ShapeError::ZeroLength`].
    pub fn try_new(a: Vec3, b: Vec3, radius: f32) -> Result<Self, LtcError> {
        Segment::try_new(a, b, radius, "line end point or radius").map(Self)
    }
    /// # Panics
    /// If the input is invalid (see [`Line::try_new`]).
    #[must_use]
    pub fn new(a: Vec3, b: Vec3, radius: f32) -> Self {
        Self::try_new(a, b, radius).unwrap_or_else(|e| panic!("invalid line: {e}"))
    }
    /// End points.
    #[must_use]
    pub fn ends(&self) -> (Vec3, Vec3) {
        (self.0.a, self.0.b)
    }
    /// Radius.
    #[must_use]
    pub fn radius(&self) -> f32 {
        self.0.radius
    }
}

/// A tube (capsule) light: the cylinder of `radius` around `a — b` closed by two half-spheres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tube(Segment);

impl Tube {
    /// # Errors
    /// [`ShapeError::NonFinite`], [`ShapeError::Radius`] (≤ 0) or [`ShapeError::ZeroLength`]
    /// (a capsule of zero length is a [`Sphere`]).
    pub fn try_new(a: Vec3, b: Vec3, radius: f32) -> Result<Self, LtcError> {
        Segment::try_new(a, b, radius, "tube end point or radius").map(Self)
    }
    /// # Panics
    /// If the input is invalid (see [`Tube::try_new`]).
    #[must_use]
    pub fn new(a: Vec3, b: Vec3, radius: f32) -> Self {
        Self::try_new(a, b, radius).unwrap_or_else(|e| panic!("invalid tube: {e}"))
    }
    /// End points (centres of the caps).
    #[must_use]
    pub fn ends(&self) -> (Vec3, Vec3) {
        (self.0.a, self.0.b)
    }
    /// Radius.
    #[must_use]
    pub fn radius(&self) -> f32 {
        self.0.radius
    }
}

/// The shape of a [`ShapeLight`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// Disk or ellipse.
    Disk(Disk),
    /// Sphere.
    Sphere(Sphere),
    /// Thin line (cylinder without caps).
    Line(Line),
    /// Capsule.
    Tube(Tube),
}

/// A light of one of the [`Shape`]s with constant radiance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapeLight {
    /// The shape, world space.
    pub shape: Shape,
    /// Emitted radiance, linear RGB.
    pub radiance: Vec3,
    /// A disk emits from both faces; ignored by the other shapes, which emit all around.
    pub two_sided: bool,
}

/// A shape relative to a shading point, in its local frame `(T1, T2, N)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LocalShape {
    /// Disk: centre, half-axes, and the point's side (+1 front, −1 behind, 0 on its plane).
    Disk {
        /// Centre.
        center: Vec3,
        /// First half-axis.
        u: Vec3,
        /// Second half-axis.
        v: Vec3,
        /// +1 in front, −1 behind, 0 on the plane.
        facing: f32,
    },
    /// Sphere.
    Sphere {
        /// Centre.
        center: Vec3,
        /// Radius.
        radius: f32,
    },
    /// Thin line.
    Line {
        /// First end.
        a: Vec3,
        /// Second end.
        b: Vec3,
        /// Radius.
        radius: f32,
    },
    /// Capsule.
    Tube {
        /// First end.
        a: Vec3,
        /// Second end.
        b: Vec3,
        /// Radius.
        radius: f32,
    },
}

impl LocalShape {
    /// `shape` relative to `position` in the frame `to_local` (rows `T1, T2, N`).
    #[must_use]
    pub fn new(shape: &Shape, position: Vec3, to_local: Mat3) -> Self {
        match shape {
            Shape::Disk(d) => {
                let rel = d.center - position;
                Self::Disk {
                    center: to_local * rel,
                    u: to_local * d.axis_u,
                    v: to_local * d.axis_v,
                    facing: facing_from_nearest(d.normal, rel),
                }
            }
            Shape::Sphere(s) => Self::Sphere { center: to_local * (s.center - position), radius: s.radius },
            Shape::Line(Line(s)) => {
                Self::Line { a: to_local * (s.a - position), b: to_local * (s.b - position), radius: s.radius }
            }
            Shape::Tube(Tube(s)) => {
                Self::Tube { a: to_local * (s.a - position), b: to_local * (s.b - position), radius: s.radius }
            }
        }
    }

    /// Whether the point is inside the emitter (sphere, tube) or within a line's radius: then
    /// the emitter covers the whole hemisphere.
    #[must_use]
    pub fn contains_origin(&self) -> bool {
        match *self {
            Self::Disk { .. } => false,
            Self::Sphere { center, radius } => center.length() <= radius,
            Self::Line { a, b, radius } | Self::Tube { a, b, radius } => segment_distance(a, b) <= radius,
        }
    }

    /// The name of the shape, for errors.
    fn what(&self) -> &'static str {
        match self {
            Self::Disk { .. } => "disk",
            Self::Sphere { .. } => "sphere",
            Self::Line { .. } => "line",
            Self::Tube { .. } => "tube",
        }
    }

    /// The f64 twin (exact widening).
    #[must_use]
    pub fn to_f64(&self) -> LocalShapeF64 {
        match *self {
            Self::Disk { center, u, v, facing } => LocalShapeF64::Disk {
                center: center.as_dvec3(),
                u: u.as_dvec3(),
                v: v.as_dvec3(),
                facing: f64::from(facing),
            },
            Self::Sphere { center, radius } => {
                LocalShapeF64::Sphere { center: center.as_dvec3(), radius: f64::from(radius) }
            }
            Self::Line { a, b, radius } => {
                LocalShapeF64::Line { a: a.as_dvec3(), b: b.as_dvec3(), radius: f64::from(radius) }
            }
            Self::Tube { a, b, radius } => {
                LocalShapeF64::Tube { a: a.as_dvec3(), b: b.as_dvec3(), radius: f64::from(radius) }
            }
        }
    }
}

/// The f64 twin of [`LocalShape`], input of [`integrate_shape_f64`] and of the ground truth.
#[derive(Clone, Copy, Debug, PartialEq)]
#[allow(missing_docs)] // the fields are those of `LocalShape`
pub enum LocalShapeF64 {
    Disk { center: DVec3, u: DVec3, v: DVec3, facing: f64 },
    Sphere { center: DVec3, radius: f64 },
    Line { a: DVec3, b: DVec3, radius: f64 },
    Tube { a: DVec3, b: DVec3, radius: f64 },
}

/// Distance from the origin to the segment `a — b`.
#[inline]
fn segment_distance(a: Vec3, b: Vec3) -> f32 {
    let d = b - a;
    let t = (-a.dot(d) / d.length_squared()).clamp(0.0, 1.0);
    (a + t * d).length()
}

/// The equivalent-sphere vector form factor of the ellipse `c + u cos t + v sin t` seen from the
/// origin: direction = the axis of its cone of directions, length = the cone's exact form factor
/// about that axis (in [0, 1]). Zero for an ellipse seen edge-on or centred on the origin. Input
/// of [`crate::sphere_form_factor`] (Heitz & Hill 2017, the disk's "equivalent sphere"; here from
/// the dual cone `S = uuᵀ + vvᵀ − ccᵀ`, see the module docs).
#[must_use]
pub fn ellipse_form_factor(c: Vec3, u: Vec3, v: Vec3) -> Vec3 {
    let lc = c.length();
    if !(lc > 0.0) {
        return Vec3::ZERO;
    }
    // Scaled so that |c| = 1: S's eigenvalues are then O(1) for lights not much larger than their
    // distance, and lengths whose cubes overflow f32 stay representable.
    let k = 1.0 / lc;
    let (c, u, v) = (c * k, u * k, v * k);
    let n = u.cross(v);
    let nn = n.length_squared();
    let det = c.dot(n);
    let e = det * det;
    if !(e > 0.0) || !(nn > 0.0) {
        return Vec3::ZERO; // edge-on: no solid angle
    }
    let cc = c.length_squared();
    // S's characteristic polynomial in x = −μ: K(x) = x³ + t x² + m x − e, from frame-invariant
    // products (trace, Lagrange's identity for the principal minors, det S = −det(u, v, c)²).
    let t = u.length_squared() + v.length_squared() - cc;
    let m = nn - u.cross(c).length_squared() - v.cross(c).length_squared();
    let x = cone_root(t, m, e, e / nn, cc);
    let dk = (3.0 * x * x + 2.0 * t * x + m).max(x * x); // K′(x) = (μ1 − μ)(μ2 − μ) ≥ μ²
    let ff = (e / (x * dk)).sqrt().min(1.0);
    // The axis: the null vector of S + xI, the largest cross product of two of its rows.
    let row = |i: usize| u[i] * u + v[i] * v - c[i] * c + x * Vec3::AXES[i];
    let (r0, r1, r2) = (row(0), row(1), row(2));
    let (a, b, d) = (r0.cross(r1), r0.cross(r2), r1.cross(r2));
    let (la, lb, ld) = (a.length_squared(), b.length_squared(), d.length_squared());
    let mut axis = if la >= lb && la >= ld {
        a
    } else if lb >= ld {
        b
    } else {
        d
    };
    if axis.dot(c) < 0.0 {
        axis = -axis;
    }
    match axis.try_normalize() {
        Some(a) => ff * a,
        // A doubly degenerate S (cannot happen for a non-edge-on ellipse): fall back to the centre.
        None => ff * c,
    }
}

/// The root `x = −μ > 0` of `K(x) = x³ + t x² + m x − e` in `[lo, hi] = [L², |c|²]` (the one
/// negative eigenvalue of `S`, bounded by the Rayleigh quotients of `S` at the ellipse's normal
/// and at `ĉ`; the other two roots of `K` are `−μ1, −μ2 ≤ 0`).
///
/// The trigonometric solution is accurate only for the root of largest magnitude (a root near
/// another one loses √ε, a small one `ε·|largest|`). So: if `x` is the largest root, take it
/// directly; otherwise take the most negative root `z = −μ_max`, deflate `K = (x − z)(x² + βx + γ)`
/// with `γ = e/z`, `β = (γ − m)/z` (no cancellation: `t + z` would cancel), and solve the
/// quadratic stably. Two Newton steps inside a shrinking bracket then polish (a point close to a
/// large disk puts `x` next to `−μ_min`, both tiny against `μ_max`).
#[inline]
fn cone_root(t: f32, m: f32, e: f32, lo: f32, hi: f32) -> f32 {
    let (mut lo, mut hi) = (lo.min(hi), hi);
    // Depressed cubic y³ + p y + q with x = y − t/3; three real roots, so p ≤ 0 up to rounding.
    let t3 = t * (1.0 / 3.0);
    let p = m - t * t3;
    let q = t3 * (2.0 * t3 * t3 - m) - e;
    let r = (-p * (1.0 / 3.0)).max(0.0).sqrt();
    let arg = if r > 0.0 { (-0.5 * q / (r * r * r)).clamp(-1.0, 1.0) } else { 1.0 };
    let (s3, c3) = (arg.acos() * (1.0 / 3.0)).sin_cos();
    let largest = 2.0 * r * c3 - t3;
    // cos(φ/3 + 2π/3) = −cos(φ/3)/2 − (√3/2)·sin(φ/3).
    let z = 2.0 * r * (-0.5 * c3 - 0.866_025_4 * s3) - t3;
    let mut x = if -z > largest && z < 0.0 {
        let gamma = e / z;
        let beta = (gamma - m) / z;
        let root = (beta * beta - 4.0 * gamma).max(0.0).sqrt();
        if beta <= 0.0 { 0.5 * (root - beta) } else { -2.0 * gamma / (beta + root) }
    } else {
        largest
    };
    if !(x > lo && x < hi) {
        x = if x >= hi { hi } else { lo };
    }
    for _ in 0..2 {
        let kx = ((x + t) * x + m) * x - e;
        let dk = (3.0 * x + 2.0 * t) * x + m;
        if kx > 0.0 {
            hi = x;
        } else {
            lo = x;
        }
        let next = x - kx / dk;
        x = if next >= lo && next <= hi { next } else { 0.5 * (lo + hi) };
    }
    x
}

/// The LTC integral of the disk `(c, u, v)` (local frame) for the lobe `inv`: the equivalent
/// sphere of the transformed ellipse through the horizon-clipped sphere.
#[inline(always)]
fn disk_integral<I: InvM>(inv: I, c: Vec3, u: Vec3, v: Vec3, options: ShadeOptions, table: Option<&LtcTable>) -> f32 {
    let f = ellipse_form_factor(inv.apply(c), inv.apply(u), inv.apply(v));
    sphere_integral(f, options.horizon, table)
}

/// The LTC integral of the whole upper hemisphere (a point inside its emitter): `M⁻¹` maps it to
/// the half-space with normal `M⁻¹T1 × M⁻¹T2`, whose clamped-cosine integral the sphere formula
/// gives exactly for `sin σ = 1`.
#[inline(always)]
fn hemisphere_integral<I: InvM>(inv: I, options: ShadeOptions, table: Option<&LtcTable>) -> f32 {
    if inv.is_identity() {
        return 1.0;
    }
    let n = inv.apply(Vec3::X).cross(inv.apply(Vec3::Y)).normalize_or_zero();
    sphere_integral(n, options.horizon, table)
}

/// The LTC integral of the sphere `(c, r)` (the origin outside it).
#[inline(always)]
fn sphere_light_integral<I: InvM>(inv: I, c: Vec3, r: f32, options: ShadeOptions, table: Option<&LtcTable>) -> f32 {
    let d2 = c.length_squared();
    let d = d2.sqrt();
    if inv.is_identity() {
        // The cone is the sphere's own: exact, sin²σ = r²/d².
        return sphere_integral(c * (r * r / (d2 * d)), options.horizon, table);
    }
    // cos²σ = (d − r)(d + r)/d², accurate when the point nearly touches the sphere.
    let cos2 = ((d - r) * (d + r) / d2).max(0.0);
    let (e1, e2) = orthonormal_basis(c / d);
    let rd = r * cos2.sqrt();
    disk_integral(inv, c * cos2, rd * e1, rd * e2, options, table)
}

/// Clips the parameter interval `[lo, hi]` of a segment `z(l) = z0 + l·dz` to `z > 0`.
#[inline(always)]
fn clip_interval(lo: &mut f32, hi: &mut f32, z0: f32, dz: f32) {
    if dz > 0.0 {
        *lo = lo.max(-z0 / dz);
    } else if dz < 0.0 {
        *hi = hi.min(-z0 / dz);
    } else if !(z0 > 0.0) {
        *hi = f32::NEG_INFINITY;
    }
}

/// The LTC integral of the thin cylinder of radius `r` around `a — b` (local frame, origin off
/// the line): both horizons clipped exactly, then the closed form (module docs).
#[inline(always)]
fn line_integral<I: InvM>(inv: I, a: Vec3, b: Vec3, r: f32) -> f32 {
    let dir = b - a;
    let len = dir.length();
    let t = dir / len;
    // Distance of the point to the (infinite) line: |P × T| along the whole line.
    let d = a.cross(t).length();
    let qa = inv.apply(a);
    let bq = inv.apply(t);
    let (mut lo, mut hi) = (0.0_f32, len);
    clip_interval(&mut lo, &mut hi, a.z, t.z); // the surface's horizon
    clip_interval(&mut lo, &mut hi, qa.z, bq.z); // the cosine's horizon
    if !(hi > lo) || !(d > 0.0) {
        return 0.0;
    }
    let (q0, q1) = (qa + lo * bq, qa + hi * bq);
    let blen = bq.length();
    let bh = bq / blen;
    let h = q0.cross(bh).length();
    if !(h > 0.0) {
        return 0.0;
    }
    let (s0, s1) = (q0.dot(bh), q1.dot(bh));
    let (ir0, ir1) = (1.0 / q0.length_squared(), 1.0 / q1.length_squared());
    // ẑ of the foot of the perpendicular from the origin, normalized (cos of its elevation).
    let foot_z = (q0.z - s0 * bh.z) / h;
    let dphi = angle_between(q0, q1);
    // ∫ cos φ (ẑ·Q̂0 cos φ + B̂z sin φ) dφ, with sin φ cos φ = s h/|Q|², cos² φ = h²/|Q|².
    let bracket = 0.5 * foot_z * (dphi + h * (s1 * ir1 - s0 * ir0)) - 0.5 * bh.z * h * h * (ir1 - ir0);
    let k = 2.0 * r * inv.det() * d / (blen * h * h) * FRAC_1_PI;
    (k * bracket).max(0.0)
}

/// The tube's cylinder as the quad between its two silhouette generators: seen from a point at
/// distance `D` from the axis, a cylinder's outline is the two lines parallel to the axis where
/// the tangent planes through the point touch it, `R²/D` from the axis towards the point and
/// `R·√(1 − R²/D²)` to either side. That quad subtends what the cylinder's body does (up to its
/// round ends, which the caps overlap), and being a polygon it is integrated exactly, with the
/// polygon path's horizon clipping. The line light's integral along the axis would not do: a
/// lobe narrower than the tube, inside its outline, misses the axis (0.03 for a true 0.998).
#[inline(always)]
fn tube_body_integral<I: InvM>(
    inv: I,
    a: Vec3,
    b: Vec3,
    r: f32,
    options: ShadeOptions,
    table: Option<&LtcTable>,
) -> f32 {
    let q = tube_silhouette(a, b, r);
    quad_integral(inv, &q, options, table)
}

/// The silhouette quad of [`tube_body_integral`], front towards the origin (outside the tube).
#[inline(always)]
fn tube_silhouette(a: Vec3, b: Vec3, r: f32) -> [Vec3; 4] {
    let t = (b - a).normalize();
    let foot = a - a.dot(t) * t;
    let d = foot.length();
    let Some(w) = t.cross(foot).try_normalize() else {
        // Seen end-on: the body subtends nothing.
        return [a; 4];
    };
    let shift = -(r * r / (d * d)) * foot;
    let half = r * ((d - r) * (d + r)).max(0.0).sqrt() / d;
    let (a, b, w) = (a + shift, b + shift, half * w);
    let mut q = [a - w, b - w, b + w, a + w];
    // Front (counter-clockwise) towards the point: the normal t × w must point to the origin.
    if t.cross(w).dot(a + b) > 0.0 {
        q.reverse();
    }
    q
}

/// The LTC integral of one shape for one lobe.
#[inline(always)]
fn shape_integral<I: InvM>(
    inv: I,
    local: &LocalShape,
    two_sided: bool,
    options: ShadeOptions,
    table: Option<&LtcTable>,
) -> f32 {
    if local.contains_origin() {
        return hemisphere_integral(inv, options, table);
    }
    let v = match *local {
        LocalShape::Disk { center, u, v, facing } => {
            if facing == 0.0 || (!two_sided && facing < 0.0) {
                return 0.0;
            }
            disk_integral(inv, center, u, v, options, table)
        }
        LocalShape::Sphere { center, radius } => sphere_light_integral(inv, center, radius, options, table),
        LocalShape::Line { a, b, radius } => line_integral(inv, a, b, radius),
        LocalShape::Tube { a, b, radius } => {
            tube_body_integral(inv, a, b, radius, options, table)
                + 0.5
                    * (sphere_light_integral(inv, a, radius, options, table)
                        + sphere_light_integral(inv, b, radius, options, table))
        }
    };
    v.clamp(0.0, 1.0)
}

/// The LTC integral `∫ D dω` of a shape for the LTC `ltc`, with the side and horizon rules
/// applied (0 behind a one-sided disk or on its plane; the whole hemisphere for a point inside a
/// sphere or tube). [`ShadeOptions::horizon`]: `SphereTable` takes the sphere formula from
/// `sphere_table`, the others compute it. [`ShadeOptions::edge`] is not used.
#[must_use]
pub fn integrate_shape(
    ltc: &Ltc,
    local: &LocalShape,
    two_sided: bool,
    options: ShadeOptions,
    sphere_table: Option<&LtcTable>,
) -> f32 {
    shape_integral(LobeMat(ltc.inv_m), local, two_sided, options, sphere_table)
}

/// Shades one shape light at one point, as [`crate::shade()`] shades a polygon: GGX through the
/// table with Schlick's Fresnel, diffuse through the diffuse table or Lambert. Inputs are
/// assumed valid (see [`try_shade_shape`]); a point on a disk's plane or behind a one-sided disk
/// gets 0, a point inside a sphere or tube (or within a line's radius) the whole hemisphere's
/// worth of its radiance — never NaN.
#[must_use]
pub fn shade_shape(
    point: &ShadingPoint,
    light: &ShapeLight,
    material: &Material,
    tables: Tables<'_>,
    options: ShadeOptions,
) -> Shaded {
    let (to_local, cos_theta) = shading_frame(point.normal, point.view);
    let local = LocalShape::new(&light.shape, point.position, to_local);
    if let LocalShape::Disk { facing, .. } = local
        && (facing == 0.0 || (!light.two_sided && facing < 0.0))
    {
        return Shaded::default();
    }
    let PointLobes { spec, s, diff, diff_norm } = point_lobes(material, tables, cos_theta);
    let table = Some(tables.ggx);
    let i_spec = shape_integral(spec, &local, light.two_sided, options, table);
    let i_diff = shape_integral(diff, &local, light.two_sided, options, table);
    combine_lobes(light.radiance, material, &s, diff_norm, i_spec, i_diff)
}

/// [`shade_shape`] with validation (the checks of [`crate::try_shade`]).
///
/// # Errors
/// Those of [`crate::try_shade`], and [`ShapeError::PointInside`] for a point inside a sphere
/// or tube light or within a line light's radius.
pub fn try_shade_shape(
    point: &ShadingPoint,
    light: &ShapeLight,
    material: &Material,
    tables: Tables<'_>,
    options: ShadeOptions,
) -> Result<Shaded, LtcError> {
    let p = validate_inputs(point, light.radiance, material)?;
    let (to_local, _) = shading_frame(p.normal, p.view);
    let local = LocalShape::new(&light.shape, p.position, to_local);
    if local.contains_origin() {
        return Err(ShapeError::PointInside { what: local.what() }.into());
    }
    Ok(shade_shape(&p, light, material, tables, options))
}

// ---------------------------------------------------------------------------------------------
// f64 reference.

/// f64 reference of [`ellipse_form_factor`], computed independently: the negative eigenvalue
/// and its eigenvector of `S = uuᵀ + vvᵀ − ccᵀ` by cyclic Jacobi rotations instead of the cubic.
#[must_use]
pub fn ellipse_form_factor_f64(c: DVec3, u: DVec3, v: DVec3) -> DVec3 {
    let lc = c.length();
    if !(lc > 0.0) {
        return DVec3::ZERO;
    }
    let (c, u, v) = (c / lc, u / lc, v / lc);
    let e = c.dot(u.cross(v)).powi(2);
    if !(e > 0.0) {
        return DVec3::ZERO;
    }
    let s = outer(u, u) + outer(v, v) - outer(c, c);
    let (vals, vecs) = jacobi_eigen(s);
    let i = (0..3).min_by(|&a, &b| vals[a].total_cmp(&vals[b])).unwrap_or(0);
    let mu = vals[i];
    let others: f64 = (0..3).filter(|&j| j != i).map(|j| vals[j] - mu).product();
    let ff = (e / (-mu * others)).sqrt().min(1.0);
    let mut axis = vecs.col(i);
    if axis.dot(c) < 0.0 {
        axis = -axis;
    }
    ff * axis.normalize()
}

fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

/// Eigenvalues and eigenvectors (columns) of a symmetric 3×3 matrix, cyclic Jacobi.
fn jacobi_eigen(m: DMat3) -> ([f64; 3], DMat3) {
    let mut a = [[0.0; 3]; 3];
    for (i, row) in a.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = m.col(j)[i];
        }
    }
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _ in 0..50 {
        let off = a[0][1].abs() + a[0][2].abs() + a[1][2].abs();
        let scale = a[0][0].abs() + a[1][1].abs() + a[2][2].abs();
        if off <= 1e-300 || off <= 1e-18 * scale {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q] == 0.0 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let cs = 1.0 / (t * t + 1.0).sqrt();
            let sn = t * cs;
            for row in &mut a {
                let (akp, akq) = (row[p], row[q]);
                row[p] = cs * akp - sn * akq;
                row[q] = sn * akp + cs * akq;
            }
            let (rp, rq) = (a[p], a[q]);
            for k in 0..3 {
                a[p][k] = cs * rp[k] - sn * rq[k];
                a[q][k] = sn * rp[k] + cs * rq[k];
            }
            for row in &mut v {
                let (vkp, vkq) = (row[p], row[q]);
                row[p] = cs * vkp - sn * vkq;
                row[q] = sn * vkp + cs * vkq;
            }
        }
    }
    let col = |j: usize| DVec3::new(v[0][j], v[1][j], v[2][j]);
    ([a[0][0], a[1][1], a[2][2]], DMat3::from_cols(col(0), col(1), col(2)))
}

/// f64 twin of the line kernel: the same closed form in f64 (clipping included).
fn line_integral_f64(inv: DMat3, det: f64, a: DVec3, b: DVec3, r: f64) -> f64 {
    let dir = b - a;
    let len = dir.length();
    let t = dir / len;
    let d = a.cross(t).length();
    let qa = inv * a;
    let bq = inv * t;
    let (mut lo, mut hi) = (0.0_f64, len);
    for (z0, dz) in [(a.z, t.z), (qa.z, bq.z)] {
        if dz > 0.0 {
            lo = lo.max(-z0 / dz);
        } else if dz < 0.0 {
            hi = hi.min(-z0 / dz);
        } else if !(z0 > 0.0) {
            hi = f64::NEG_INFINITY;
        }
    }
    if !(hi > lo) || !(d > 0.0) {
        return 0.0;
    }
    let (q0, q1) = (qa + lo * bq, qa + hi * bq);
    let blen = bq.length();
    let bh = bq / blen;
    let h = q0.cross(bh).length();
    if !(h > 0.0) {
        return 0.0;
    }
    let (s0, s1) = (q0.dot(bh), q1.dot(bh));
    let (ir0, ir1) = (1.0 / q0.length_squared(), 1.0 / q1.length_squared());
    let foot_z = (q0.z - s0 * bh.z) / h;
    let dphi = angle_between_f64(q0, q1);
    let bracket = 0.5 * foot_z * (dphi + h * (s1 * ir1 - s0 * ir0)) - 0.5 * bh.z * h * h * (ir1 - ir0);
    (2.0 * r * det * d / (blen * h * h) * std::f64::consts::FRAC_1_PI * bracket).max(0.0)
}

fn sphere_light_integral_f64(inv: DMat3, c: DVec3, r: f64) -> f64 {
    let d2 = c.length_squared();
    let d = d2.sqrt();
    let cos2 = ((d - r) * (d + r) / d2).max(0.0);
    let (e1, e2) = orthonormal_basis_f64(c / d);
    let rd = r * cos2.sqrt();
    sphere_form_factor_f64(ellipse_form_factor_f64(inv * (c * cos2), inv * (rd * e1), inv * (rd * e2)))
}

/// f64 reference of [`integrate_shape`] with [`crate::HorizonMode::Sphere`] (the analytic sphere
/// formula, also for the tube's quad): the same method, the ellipse's cone solved independently
/// ([`ellipse_form_factor_f64`]).
#[must_use]
pub fn integrate_shape_f64(ltc: &LtcF64, local: &LocalShapeF64, two_sided: bool) -> f64 {
    let inv = ltc.inv_m;
    let det = inv.determinant();
    let inside = match *local {
        LocalShapeF64::Disk { .. } => false,
        LocalShapeF64::Sphere { center, radius } => center.length() <= radius,
        LocalShapeF64::Line { a, b, radius } | LocalShapeF64::Tube { a, b, radius } => {
            let d = b - a;
            let t = (-a.dot(d) / d.length_squared()).clamp(0.0, 1.0);
            (a + t * d).length() <= radius
        }
    };
    if inside {
        return sphere_form_factor_f64((inv * DVec3::X).cross(inv * DVec3::Y).normalize());
    }
    let v = match *local {
        LocalShapeF64::Disk { center, u, v, facing } => {
            if facing == 0.0 || (!two_sided && facing < 0.0) {
                return 0.0;
            }
            sphere_form_factor_f64(ellipse_form_factor_f64(inv * center, inv * u, inv * v))
        }
        LocalShapeF64::Sphere { center, radius } => sphere_light_integral_f64(inv, center, radius),
        LocalShapeF64::Line { a, b, radius } => line_integral_f64(inv, det, a, b, radius),
        LocalShapeF64::Tube { a, b, radius } => {
            let t = (b - a).normalize();
            let foot = a - a.dot(t) * t;
            let d = foot.length();
            let q = match t.cross(foot).try_normalize() {
                None => [a; 4],
                Some(w) => {
                    let shift = -(radius * radius / (d * d)) * foot;
                    let w = radius * ((d - radius) * (d + radius)).max(0.0).sqrt() / d * w;
                    let (a, b) = (a + shift, b + shift);
                    let mut q = [a - w, b - w, b + w, a + w];
                    if t.cross(w).dot(a + b) > 0.0 {
                        q.reverse();
                    }
                    q
                }
            };
            let tq: Vec<DVec3> = q.iter().map(|x| inv * *x).collect();
            sphere_form_factor_f64(crate::edge::form_factor_vector_f64(&tq))
                + 0.5 * (sphere_light_integral_f64(inv, a, radius) + sphere_light_integral_f64(inv, b, radius))
        }
    };
    v.clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn on_axis_disk_is_r2_over_r2_plus_h2() {
        for (r, h) in [(1.0_f32, 1.0_f32), (0.01, 2.0), (100.0, 1.0), (0.3, 0.001)] {
            let f = ellipse_form_factor(Vec3::new(0.0, 0.0, h), Vec3::new(r, 0.0, 0.0), Vec3::new(0.0, r, 0.0));
            let exact = r * r / (r * r + h * h);
            assert!((f.z - exact).abs() < 2e-6 * exact.max(1e-3), "r {r} h {h}: {f} vs {exact}");
        }
    }

    #[test]
    fn f32_cone_matches_the_jacobi_reference() {
        let mut rng = crate::rng::Pcg32::new(4, 4);
        let mut g = || 2.0 * rng.next_f32() - 1.0;
        let mut worst = 0.0_f64;
        for _ in 0..20_000 {
            let c = Vec3::new(g(), g(), g() + 1.2);
            let s = 10f32.powf(2.0 * g());
            let u = s * Vec3::new(g(), g(), g());
            let v = s * Vec3::new(g(), g(), g());
            if u.cross(v).length() < 1e-3 * u.length() * v.length() {
                continue;
            }
            let a = ellipse_form_factor(c, u, v).as_dvec3();
            let b = ellipse_form_factor_f64(c.as_dvec3(), u.as_dvec3(), v.as_dvec3());
            worst = worst.max((a - b).length());
        }
        eprintln!("ellipse cone f32 vs f64 Jacobi: max |ΔF| = {worst:e}");
        // Measured 1.3e-4, at an ellipse 100× larger than its distance with nearly parallel axes
        // (|u × v| ≈ 0.05·|u||v|), where S's eigenvalues span 5 decades and the f32 inputs' own
        // rounding moves the cone's axis by that much; typical cases agree to ~1e-6.
        assert!(worst < 3e-4, "{worst}");
    }
}
