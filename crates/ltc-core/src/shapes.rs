//! Disk (ellipse), sphere, line and tube lights with LTCs (Heitz & Hill 2017, "Real-Time Line-
//! and Disk-Light Shading with Linearly Transformed Cosines", SIGGRAPH 2017 course).
//!
//! Frame, units and sides are the crate's (see the crate docs); every shape here has constant
//! radiance, like a [`crate::PolygonLight`].
//!
//! ## Method, and where it approximates
//! With [`crate::HorizonMode::Clip`] (the default) every shape is integrated above both horizons
//! — the surface's, where the BRDF ends, and the cosine's after `M⁻¹` — exactly or as a polygon
//! outline through the polygon path's exact clipping:
//! * **Disk / ellipse** `c + u cos t + v sin t`: a linear map keeps an ellipse an ellipse, so
//!   `M⁻¹` gives the ellipse `(M⁻¹c, M⁻¹u, M⁻¹v)` in the cosine's space. The directions it covers
//!   form an elliptic cone; its quadric's dual is `S = u'u'ᵀ + v'v'ᵀ − c'c'ᵀ` (a plane `k` is
//!   tangent iff `(k·c')² = (k·u')² + (k·v')²`), whose one negative eigenvalue `μ` has the cone's
//!   axis as eigenvector. The cone's form factor about its own axis is exact:
//!   `F = |det(u', v', c')| / √(|μ|·p′(μ))` (`p` the characteristic polynomial of `S`; on the axis
//!   of a circular disk it is `r²/(r² + h²)`), and by the cone's symmetry its vector form factor
//!   is `F·â`. Where the ellipse lies wholly above both horizons (`c_z > √(u_z² + v_z²)` before
//!   and after `M⁻¹`) the integral is its `z`, **exact** ([`ellipse_form_factor_z`]); for the
//!   identity lobe (Lambert) of a circular disk, which the identity keeps a circle, the same
//!   number comes in closed form without the cubic ([`circle_form_factor_z`]: the disk's
//!   classical view factors, written without cancellation). Where it
//!   straddles one, its visible part — the arc between the two horizon crossings, closed by the
//!   horizon — becomes a polygon of [`ELLIPSE_POLYGON_VERTICES`] vertices with area-keeping
//!   chords, built for each lobe in its own cosine space (after `M⁻¹`, about the straddled
//!   horizon: the cosine's, or the surface's mapped by `M⁻¹`, a plane through the origin), then
//!   clipped at the cosine's horizon as a polygon; its vertices are spread evenly along the
//!   section of the ellipse's cone square to the cone's axis (`cone_section`: the same
//!   directions, so the same integral, seen square on). Against a 1024-vertex one over random
//!   straddling disks: p90 ≤ 9e-5 and max ≤ 1.2e-3 for Lambert and GGX lobes; next to the rim
//!   ≤ 1.1e-3 (`straddling_polygon_convergence`, `straddling_disk_next_to_its_rim`). For the
//!   identity lobe (Lambert) of a circle the visible part is **exact** instead, in closed form
//!   (`straddling_circle_lambert`): the circle's cone has a closed-form section (its axis
//!   bisects the two rim generators in the plane of the point and the circle's axis,
//!   `circle_section`), and on it the boundary integral of the visible segment is elementary
//!   (5.3e-5 at worst next to the rim, against 1.3e-3 for its 16-gon). One polygon
//!   along the disk's own rim, built before `M⁻¹`, was 0.43 off for Lambert and 0.97 for a GGX
//!   lobe next to the rim: the rim's part nearest the point gets the fewest vertices per unit of
//!   solid angle, and a sharp lobe sees the chords. Heitz & Hill 2017's equivalent sphere (a
//!   round cap of the same form factor through the horizon-clipped sphere) is what the sphere
//!   modes use; it approximates wherever the cone straddles a horizon and does not clip the
//!   surface's.
//! * **Sphere**: the disk that subtends the same cone (the circle where the tangent rays touch the
//!   sphere: centre `c·cos²σ`, radius `R cos σ`), so the sphere's integral is the disk's. For the
//!   cosine itself (Lambert) the cone is the sphere's and the horizon-clipped sphere formula is
//!   exact, horizon included.
//! * **Line** (thin cylinder of radius `R`, no caps): its outline, the quad between the two
//!   silhouette generators (the tangent lines parallel to the axis, `R²/d` from it towards the
//!   point and `R√(1 − R²/d²)` to either side), through the polygon path. Exact up to the
//!   cylinder's round ends. (Heitz & Hill's closed-form line integral weights the axis by the
//!   silhouette's width `2R`; it is unbounded for a lobe narrower than the line — 1.79 for a true
//!   0.66 — which is why it was replaced.)
//! * **Tube** (capsule = cylinder + two half-spheres): one polygon, the capsule's silhouette —
//!   the two generators of the line's quad, whose ends lie exactly on the caps' tangent circles,
//!   joined by the outer arc of each cap's circle with [`TUBE_ARC_POINTS`] area-keeping vertices
//!   (10 in all) — through the polygon path. Seen from within the axis's extension the near cap
//!   hides the rest: the sphere. Approximation: the arcs' chords (measured: the tube's error is
//!   the table's fit error).
//!
//! Twins: the f64 reference [`integrate_shape_f64`] (an independent Jacobi eigen-solver for the
//! ellipse) and the Monte Carlo ground truth [`crate::ground_truth::shapes`]. The WGSL twin is
//! ltc-wgsl's `shapes.wgsl` (`ltc_shade_shape`, the same steps in the same order), checked pixel
//! by pixel on the GPU against [`shade_shape`] by ltc-tests' `render.rs`.

use crate::edge::{form_factor_vector_f64, form_factor_z, sphere_form_factor_f64};
use crate::error::{LtcError, ShapeError};
use crate::ltc::{Ltc, LtcF64};
use crate::numerics::{orthonormal_basis, orthonormal_basis_f64};
use crate::polygon::{MAX_VERTICES, clip_to_horizon_f64};
use crate::shade::{
    HorizonMode, InvM, LobeMat, Material, PointLobes, ShadeOptions, Shaded, ShadingPoint, Tables, clip_surface,
    combine_lobes, facing_from_nearest, lobes_above, outline_integral, point_lobes, shading_frame, sphere_integral,
    validate_inputs,
};
use crate::table::LtcTable;
use glam::{DMat3, DVec3, Mat3, Vec3};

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
        // Duff et al.'s basis is right-handed: t × b = n, so the disk faces `normal`. Built in
        // f64 from the renormalized normal and rounded once, the axes are a circle's to f32
        // rounding (in f32, and from a normal `unit_for_shading` accepts as it is, 3e-6 off).
        let (t, b) = orthonormal_basis_f64(n.as_dvec3().normalize());
        let r = f64::from(radius);
        Self::try_new(center, (r * t).as_vec3(), (r * b).as_vec3())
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

    /// Whether the disk is a circle in every shading frame: its axes are a circle's to
    /// [`DISK_CIRCLE_TOLERANCE`], so that rotated into any shading frame they pass [`is_circle`]
    /// and the identity lobe takes the circle's closed forms ([`lambert_ellipse`], and the
    /// straddling circle's exact integral). Every [`Disk::circle`] is one. What a renderer keys on to leave the
    /// identity lobe's cone out of a scene with circles only (ltc-render's
    /// `PipelineKey::ELLIPSES`).
    #[must_use]
    pub fn is_circle(&self) -> bool {
        circle_within(self.axis_u, self.axis_v, DISK_CIRCLE_TOLERANCE)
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

/// A line light: the segment `a — b` as a thin cylinder of `radius` (no end caps), shaded through
/// its outline — the quad between the cylinder's two silhouette lines (see the module docs; the
/// round ends are the approximation).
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

/// The cone of directions of an ellipse, what [`ellipse_form_factor`] and
/// [`ellipse_form_factor_z`] share: the ellipse scaled to `|c| = 1`, `e = det(u, v, c)²`, the root
/// `x = −μ` of the dual cone's characteristic polynomial and `K′(x)`.
struct Cone {
    c: Vec3,
    u: Vec3,
    v: Vec3,
    e: f32,
    x: f32,
    dk: f32,
}

/// The power of two `k` that brings a squared length `cc` into `[1, 4)` (`k²·cc`, for a normal
/// `cc`): an exact scaling, so that the cone's products are taken on numbers of order 1 (`S`'s
/// eigenvalues are then O(1) for lights not much larger than their distance, and lengths whose
/// cubes overflow f32 stay representable) without the rounding, the square root and the division
/// of a scaling to `|c| = 1`. `None` for `cc` zero, infinite or NaN.
#[inline(always)]
fn unit_scale(cc: f32) -> Option<f32> {
    if !(cc > 0.0 && cc <= f32::MAX) {
        return None;
    }
    // cc ∈ [2^e, 2^(e+1)) for the unbiased exponent e of its bits (a subnormal's, −127, gives
    // k = 2^64: k²·cc ≥ 2^128·2^−149, far from underflow); k = 2^−⌊e/2⌋ (`>>` floors).
    let e = (cc.to_bits() >> 23) as i32 - 127;
    Some(f32::from_bits(((127 - (e >> 1)) as u32) << 23))
}

/// The [`Cone`] of the ellipse `(c, u, v)`; `None` for one centred on the origin or seen edge-on
/// (no solid angle).
#[inline(always)]
fn cone(c: Vec3, u: Vec3, v: Vec3) -> Option<Cone> {
    let k = unit_scale(c.length_squared())?;
    let (c, u, v) = (c * k, u * k, v * k);
    let n = u.cross(v);
    let nn = n.length_squared();
    let det = c.dot(n);
    let e = det * det;
    if !(e > 0.0) || !(nn > 0.0) {
        return None; // edge-on: no solid angle
    }
    let cc = c.length_squared();
    // S's characteristic polynomial in x = −μ: K(x) = x³ + t x² + m x − e, from frame-invariant
    // products (trace, Lagrange's identity for the principal minors, det S = −det(u, v, c)²).
    let t = u.length_squared() + v.length_squared() - cc;
    let m = nn - u.cross(c).length_squared() - v.cross(c).length_squared();
    let x = cone_root(t, m, e, e / nn, cc);
    let dk = (3.0 * x * x + 2.0 * t * x + m).max(x * x); // K′(x) = (μ1 − μ)(μ2 − μ) ≥ μ²
    Some(Cone { c, u, v, e, x, dk })
}

/// The equivalent-sphere vector form factor of the ellipse `c + u cos t + v sin t` seen from the
/// origin: direction = the axis of its cone of directions, length = the cone's exact form factor
/// about that axis (in [0, 1]). Zero for an ellipse seen edge-on or centred on the origin. Input
/// of [`crate::sphere_form_factor`] (Heitz & Hill 2017, the disk's "equivalent sphere"; here from
/// the dual cone `S = uuᵀ + vvᵀ − ccᵀ`, see the module docs).
#[must_use]
pub fn ellipse_form_factor(c: Vec3, u: Vec3, v: Vec3) -> Vec3 {
    let Some(k) = cone(c, u, v) else { return Vec3::ZERO };
    let ff = (k.e / (k.x * k.dk)).sqrt().min(1.0);
    match k.axis() {
        Some(a) => ff * a,
        // A doubly degenerate S (cannot happen for a non-edge-on ellipse): fall back to the centre.
        None => ff * k.c,
    }
}

impl Cone {
    /// The cone's unit axis, on the side of the ellipse: the null vector of `S + xI`, the largest
    /// cross product of two of its rows; `None` for a doubly degenerate `S` (not for an ellipse
    /// that is not seen edge-on).
    #[inline(always)]
    fn axis(&self) -> Option<Vec3> {
        let Cone { c, u, v, x, .. } = *self;
        let row = |i: usize| u[i] * u + v[i] * v - c[i] * c + x * Vec3::AXES[i];
        let (r0, r1, r2) = (row(0), row(1), row(2));
        let (a, b, d) = (r0.cross(r1), r0.cross(r2), r1.cross(r2));
        let (la, lb, ld) = (a.length_squared(), b.length_squared(), d.length_squared());
        let axis = if la >= lb && la >= ld {
            a
        } else if lb >= ld {
            b
        } else {
            d
        };
        let axis = if axis.dot(c) < 0.0 { -axis } else { axis };
        axis.try_normalize()
    }
}

/// The ellipse `(c′, u′, v′)` where the plane ⊥ the axis `â` of the cone of directions of
/// `(c, u, v)` cuts that cone: the same directions (so the same integral), seen square on. With
/// `S`'s eigenvalues `−x, μ1, μ2` on `â, ê1, ê2`, the cone is `y1²/μ1 + y2²/μ2 = y_a²/x`; at
/// `y_a = √x` its section is centred on the axis, `c′ = √x·â`, and `S` restricted to the plane
/// ⊥ `â`, `S₂`, is its matrix: any `L` with `LLᵀ = S₂` gives conjugate half-axes (its
/// columns). `L` is `S₂`'s Cholesky factor in an orthonormal basis `(b1, b2)` of that plane,
/// the larger diagonal entry first (pivoted, so `l00² ≥ (μ1 + μ2)/2`), and its last entry from
/// `det S₂ = μ1μ2 = e/x` (the product of `K`'s roots) instead of `s11 − l10²`, which cancels for
/// a flat cone. `None` where the cone is degenerate (edge-on) or its section not finite.
///
/// Why: the visible part's vertices (see [`section_visible_polygon`]) are evenly spaced in the
/// ellipse's own parameter, and chords of the section are chords of the disk (a plane through
/// the origin cuts both in the same great circle); in the disk's own plane, seen from a point
/// close to its rim, even spacing leaves that part of the rim — the part nearest the point, the
/// largest in the point's view — with the fewest vertices per unit of solid angle, and the
/// chords show (0.43 off at worst for Lambert, `straddling_disk_next_to_its_rim`). In the section, which
/// the axis crosses at its centre, even spacing is close to even in solid angle.
#[inline(always)]
fn cone_section(c: Vec3, u: Vec3, v: Vec3) -> Option<(Vec3, Vec3, Vec3)> {
    let k = cone(c, u, v)?;
    let a = k.axis()?;
    let (b1, b2) = orthonormal_basis(a);
    let (c, u, v) = (k.c, k.u, k.v);
    let (u1, u2, v1, v2, c1, c2) = (u.dot(b1), u.dot(b2), v.dot(b1), v.dot(b2), c.dot(b1), c.dot(b2));
    let s00 = u1 * u1 + v1 * v1 - c1 * c1;
    let s11 = u2 * u2 + v2 * v2 - c2 * c2;
    let s01 = u1 * u2 + v1 * v2 - c1 * c2;
    let (b1, b2, s00) = if s11 > s00 { (b2, b1, s11) } else { (b1, b2, s00) };
    let rx = k.x.sqrt();
    let l00 = s00.sqrt();
    let l11 = k.e.sqrt() / (rx * l00);
    let w1 = l00 * b1 + (s01 / l00) * b2;
    let w2 = l11 * b2;
    (l00 > 0.0 && l11.is_finite() && w1.is_finite()).then_some((rx * a, w1, w2))
}

/// [`cone_section`] for a circle (`u ⊥ v`, `|u| = |v| = R`, to [`CIRCLE_TOLERANCE`]) in closed
/// form, up to a scale (the same directions): no cubic, no eigenvector, no Cholesky factor. The
/// plane through the origin and the circle's axis is a plane of symmetry of its cone, so the
/// cone's axis `â` lies in it and bisects the two rim generators there, `g± = c ± Rê` (`ê` the
/// direction of the centre's component in the circle's plane, `c∥ = c − h n̂ = ρ ê`, `h = c·n̂`);
/// the section ⊥ `â` at unit distance is centred on `â`, with half-axes `(ĝ+ − ĝ−)/|ĝ+ + ĝ−|`
/// in that plane and `R/√((g+·â)(g−·â))` along `ŵ = n̂ × ê` (the extreme of the rim's
/// `ŵ`-coordinate over its distance along `â`). Scaled by `P·L+·L−·|ĝ+ + ĝ−|` with
/// `L± = |g±|` and `P = L+ + L−`, then divided by `P²`:
/// `c′ = h P² n̂ + (P² − 4R²) c∥`, `u′ = R((P² − 4ρ²) ê − 4ρh n̂)` and `v′ = 2RP√(L+L−) ŵ`.
/// `P − 2ρ` and `P − 2R` cancel next to the circle's plane (outside the circle and over it):
/// they are taken as sums of `L± − |ρ ± R| = h²/(L± + |ρ ± R|)` (and positive terms). On the
/// axis (`ρ = 0`, any `ê`) this is the circle itself. Inputs scaled by [`unit_scale`] (the
/// products are cubes of lengths). `None` where the circle is seen edge-on or passes through the
/// origin (as [`cone_section`]).
#[inline(always)]
fn circle_section(c: Vec3, u: Vec3, v: Vec3) -> Option<(Vec3, Vec3, Vec3)> {
    let k = unit_scale(c.length_squared())?;
    let (c, u, v) = (c * k, u * k, v * k);
    let (uu, vv) = (u.length_squared(), v.length_squared());
    let nh = u.cross(v).try_normalize()?;
    let r2 = 0.5 * (uu + vv);
    let r = r2.sqrt();
    let h = c.dot(nh);
    let par = c - h * nh;
    let rho = par.length();
    let e = par.try_normalize().unwrap_or(u * (1.0 / uu.sqrt()));
    let w = nh.cross(e);
    let (h2, m) = (h * h, (rho - r).abs());
    let (l1, l2) = ((h2 + (rho + r) * (rho + r)).sqrt(), (h2 + m * m).sqrt());
    let a1 = h2 / (l1 + rho + r); // L+ − (ρ + R)
    let b2 = h2 / (l2 + m); // L− − |ρ − R|
    let (p_rho, p_r) = if rho >= r { (a1 + b2, a1 + l2 + m) } else { (a1 + l2 + m, a1 + b2) };
    let p = l1 + l2;
    // Divided by P² (≥ |c|², ~R² for a large circle), so that the lengths stay of order |c| and
    // R: their squares in the integral would overflow for a circle 1e6 times its distance.
    let inv = 1.0 / (p * p);
    let (k_rho, k_r) = (p_rho * (p + 2.0 * rho) * inv, p_r * (p + 2.0 * r) * inv);
    let c2 = h * nh + k_r * par;
    let u2 = r * (k_rho * e - (4.0 * rho * h * inv) * nh);
    let v2 = (2.0 * r * (l1 * l2).sqrt() / p) * w;
    let ok = |x: Vec3| x.is_finite() && x.length_squared() > 0.0;
    (ok(c2) && ok(u2) && ok(v2)).then_some((c2, u2, v2))
}

/// `∫_{y0}^{y1} dy / (a0 − m y²)` where `a0 − m y²` stays positive on the interval: `y = sin s`
/// or `cos s`, `w` the other (`w² = 1 − y²`), and `q = a0 − m > 0` given without cancellation
/// (the section's `C + b²` or `C + a²`), so that `a0 − m y² = q + m w²` is exact to rounding
/// even where it nearly vanishes (a point next to the rim: a sharp peak). With `μ = m/a0`,
/// `d = 1 − μ y0 y1` and `Δ = (y1 − y0)/d`, by the subtraction formula of `atanh` (`μ > 0`) or
/// `atan` (`μ < 0`) it is `(Δ/a0)·g(μΔ²)`, `g(z) = atanh(√z)/√z` (`atan(√−z)/√−z` below 0),
/// by its series `1 + z/3 + z²/5 + …` near `z = 0` (a section close to a circle, without a
/// division by `√|μ|`). Otherwise: for `μ < 0`, `atan`'s difference by `atan2` (which also
/// covers `d ≤ 0`, only for `μ < −1`, where it exceeds π/2); for `μ > 0`, the logarithms
/// `ln((√a0 + √m y)/(√a0 − √m y)) = ±ln(P²/(q + m w²))`, `P = √a0 + √m|y|`, whose argument does
/// not round to the pole.
#[inline(always)]
fn inverse_quadratic_integral(a0: f32, m: f32, q: f32, (y0, w0): (f32, f32), (y1, w1): (f32, f32)) -> f32 {
    let mu = m / a0;
    let d = 1.0 - mu * y0 * y1;
    let dy = y1 - y0;
    let delta = dy / d;
    let z = mu * delta * delta;
    if d > 0.0 && z.abs() < 0.0625 {
        // |z| < 1/16: the series' remainder z⁵/11 < 1e-7.
        return delta / a0 * (1.0 + z * (1.0 / 3.0 + z * (0.2 + z * (1.0 / 7.0 + z * (1.0 / 9.0)))));
    }
    if mu < 0.0 {
        let k = (-mu).sqrt();
        return (k * dy).atan2(d) / (k * a0);
    }
    let (ra, rm) = (a0.sqrt(), m.sqrt());
    let log_ratio = |y: f32, w: f32| {
        let p = ra + rm * y.abs();
        (p * p / (q + m * w * w)).ln().copysign(y)
    };
    (log_ratio(y1, w1) - log_ratio(y0, w0)) / (2.0 * ra * rm)
}

/// The identity lobe's (Lambert's) integral of the part above `z = 0` of a circle
/// `c + u cos t + v sin t` (to [`CIRCLE_TOLERANCE`]) that straddles it, exact: the `z` of the
/// vector form factor of that circular segment, in closed form. On the cone's section square to
/// its axis (`circle_section`: `c′ ⊥ u′ ⊥ v′`, so that
/// `|q(s)|² = C + a² cos² s + b² sin² s` with `C = |c′|²`, `a = |u′|`, `b = |v′|`), Stokes gives
/// `2π F_z = ∮ (q × dq)_z / |q|²`: over the visible arc `s ∈ [s0, s1]` (as in
/// `section_visible_polygon`) the numerator is `n0 + n1 cos s + n2 sin s`
/// (`n0 = (u′ × v′)_z`, `n1 = (c′ × v′)_z`, `n2 = −(c′ × u′)_z`), and the three integrals are
/// elementary: `∫ ds/|q|² = Δψ/√(AB)` (`A = C + a²`, `B = C + b²`; `ψ` the polar angle of
/// `(√A cos s, √B sin s)`, its span more than π exactly where the arc's is, which decides its
/// branch), `∫ cos s ds/|q|² = ∫ dy/(A − (a² − b²)y²)` over `y = sin s` and
/// `∫ sin s ds/|q|² = ∫ dy/(B + (a² − b²)y²)` over `y = cos s` back
/// (`inverse_quadratic_integral`); the horizon closes it, the signed azimuth from its end to
/// its start, `atan τ0 − atan τ1` with `τ = (c′ × q)_z/C` — the ends' offsets along the line
/// where the horizon cuts the section, over its distance from the origin (no difference of two
/// nearly antipodal directions where the point is next to the disk's plane over it). 0 where the
/// section is degenerate (a circle seen edge-on: no solid angle) or the result not finite.
///
/// Limit (of the f32 inputs, not of the method): within ~1e-7 radii of the disk's plane, `c·n̂`
/// is below its rounding, and the side of the plane the point is on — which decides whether the
/// disk fills one half-space or the other from there — is noise (as for the polygon).
/// Accuracy: docs/ACCURACY.md, *a straddling circle's Lambert lobe*. Twin:
/// `ltc_straddling_circle_lambert` (WGSL).
#[inline(always)]
#[must_use]
pub fn straddling_circle_lambert(c: Vec3, u: Vec3, v: Vec3) -> f32 {
    use std::f32::consts::{FRAC_PI_2, TAU};
    let Some((c, u, v)) = circle_section(c, u, v) else { return 0.0 };
    let v = if u.cross(v).dot(c) > 0.0 { -v } else { v };
    let Some(VisibleArc { cos_a, sin_a, start: (c0, s0), end: (c1, s1) }) = VisibleArc::new(c.z, u.z, v.z) else {
        return 0.0;
    };
    let cc = c.length_squared();
    let (a2, b2) = (u.length_squared(), v.length_squared());
    let (a, b, m) = (cc + a2, cc + b2, a2 - b2);
    let (n0, n1, n2) = (u.cross(v).z, c.cross(v).z, -c.cross(u).z);
    let rab = (a * b).sqrt();
    // ψ's span: the principal angle from ψ(s0) to ψ(s1), on the branch the arc's span picks.
    let raw = (rab * 2.0 * sin_a * cos_a).atan2(a * c0 * c1 + b * s0 * s1);
    let span = if cos_a < 0.0 {
        if raw <= FRAC_PI_2 { raw + TAU } else { raw }
    } else if raw >= -FRAC_PI_2 {
        raw.max(0.0)
    } else {
        raw + TAU
    };
    let j0 = span / rab;
    let jc = inverse_quadratic_integral(a, m, b, (s0, c0), (s1, c1));
    let js = inverse_quadratic_integral(b, -m, a, (c1, s1), (c0, s0));
    let (t0, t1) = ((n1 * s0 - n2 * c0) / cc, (n1 * s1 - n2 * c1) / cc);
    let chord = (t0 - t1).atan2(1.0 + t0 * t1);
    // (With v′ turned so that (u′ × v′)·c′ < 0, the arc runs clockwise seen from the origin.)
    let f = -(n0 * j0 + n1 * jc + n2 * js + chord) / TAU;
    if f.is_finite() { f } else { 0.0 }
}

/// `ẑ·` [`ellipse_form_factor`] for an ellipse wholly above `z = 0` (its cone's axis has
/// `z > 0`), without the axis: at the root `x`, `adj(S + xI) = K′(x)·â âᵀ` (S + xI has rank 2 and
/// its other eigenvalues multiply to `K′(x)`), so `â_z² = adj_zz/K′(x)` with `adj_zz` the
/// leading 2×2 minor of `S + xI`, and `F_z = √(e·adj_zz/x)/K′(x)` — one square root and one
/// division instead of the eigenvector's three cross products and a normalization.
#[inline]
#[must_use]
pub fn ellipse_form_factor_z(c: Vec3, u: Vec3, v: Vec3) -> f32 {
    let Some(Cone { c, u, v, e, x, dk }) = cone(c, u, v) else { return 0.0 };
    let s00 = u.x * u.x + v.x * v.x - c.x * c.x + x;
    let s11 = u.y * u.y + v.y * v.y - c.y * c.y + x;
    let s01 = u.x * u.y + v.x * v.y - c.x * c.y;
    let adj = (s00 * s11 - s01 * s01).max(0.0);
    ((e * adj / x).sqrt() / dk).min(1.0)
}

/// How far from a circle half-axes `u`, `v` may be for the identity lobe to take the circle's
/// closed forms ([`circle_form_factor_z`], and [`straddling_circle_lambert`] where the circle
/// straddles the horizon) instead of the cone and the polygon: `|u·u − v·v|` and `|u·v|` at most this times `u·u`. Measured
/// in this module's tests: a `Disk::circle` is a circle to 3.6e-7 and a shading frame's rotation
/// adds at most 6.5e-7 (`disk_circles_stay_circles_in_every_frame`), which this admits with a
/// margin (so does [`DISK_CIRCLE_TOLERANCE`], what a renderer keys on). The closed form's error grows with
/// the deviation (it ignores the second harmonic of `|p(t)|²`): 1.2e-5 relative at worst over
/// those circles and ellipses at 0.8× this tolerance, against 1.2e-5 for the f32 cone itself,
/// but 7e-5 at a deviation of 8e-6. The straddling circle's section, which takes a near-circle
/// for a circle, is the more sensitive: seen from a distance `d` from the rim its directions
/// turn by ~`δR/d` for a deviation `δ` — its 16-gon 5.3e-4 off (absolute, against 7.7e-5 on
/// the cone's section) at 0.8× this tolerance from ~1e-4 radii
/// (`circle_section_matches_the_f64_cone_section`). An ellipse
/// that fails the test takes the cone: the tolerance trades speed, not correctness.
pub const CIRCLE_TOLERANCE: f32 = 4e-6;

/// Whether `c + u cos t + v sin t` is a circle to [`CIRCLE_TOLERANCE`] (conjugate half-axes of a
/// circle are perpendicular radii).
#[inline(always)]
#[must_use]
pub fn is_circle(u: Vec3, v: Vec3) -> bool {
    circle_within(u, v, CIRCLE_TOLERANCE)
}

/// [`Disk::is_circle`]'s tolerance, on the light's own axes: half [`CIRCLE_TOLERANCE`]. A
/// [`Disk::circle`]'s axes (built in f64, rounded once) are a circle's to 3.6e-7, and rotating
/// axes into a shading frame adds at most 6.5e-7 (measured in this module's tests,
/// `disk_circles_stay_circles_in_every_frame`): a disk admitted here passes [`is_circle`] in
/// every frame with a margin.
pub const DISK_CIRCLE_TOLERANCE: f32 = 0.5 * CIRCLE_TOLERANCE;

#[inline(always)]
fn circle_within(u: Vec3, v: Vec3, tolerance: f32) -> bool {
    let (uu, vv, uv) = (u.length_squared(), v.length_squared(), u.dot(v));
    (uu - vv).abs() <= tolerance * uu && uv.abs() <= tolerance * uu
}

/// `ẑ·` the vector form factor of the circle `c + u cos t + v sin t` (`u ⊥ v`, `|u| = |v| = R`)
/// wholly above `z = 0`, in closed form — three square roots and two divisions where the
/// ellipse's cone needs a cubic. By the circle's symmetry the vector lies in the plane of its unit normal
/// `n̂` and of `ê`, the direction of the centre's component in the circle's plane,
/// `c∥ = c − (c·n̂)n̂ = ρ ê`; with `h = |c·n̂|`, `A = h² + ρ² + R²` and
/// `S = √(A² − 4R²ρ²) = √((h² + (ρ − R)²)(h² + (ρ + R)²))` (the product of the squared
/// distances to the circle's nearest and farthest points, accurate next to the rim), the
/// classical view factors of a disk to an element parallel and perpendicular to it are
/// `F∥ = ½(1 − (A − 2R²)/S)` and `F⊥ = (h/2ρ)((A/S) − 1)`. Rewritten without cancellation
/// (`S − A = −4R²ρ²/(S + A)`, and `(S + h² + R² − ρ²)(S − h² − R² + ρ²) = 4h²ρ²`):
/// `F∥ = R²X/(S(S + A))` with `X = S + h² + R² − ρ²`, `F⊥ = 2hR²ρ/(S(S + A))`, so
/// `F_z = R²(X·sgn(c·n̂)·n̂_z + 2h·c∥_z)/(S(S + A))` — every term vanishes with `h` for a circle
/// seen edge-on, instead of cancelling. On the axis it is `R²/(R² + h²)`. Zero for a circle
/// through the origin.
#[inline]
#[must_use]
pub fn circle_form_factor_z(c: Vec3, u: Vec3, v: Vec3) -> f32 {
    // With the unnormalized n = u × v (|n| = R²): h² = (c·n)²/|n|², c∥ = c − (c·n/|n|²)n, and
    // R²·sgn(c·n̂)·n̂_z = sgn(c·n)·n_z, R²·h = |c·n| — no square root for |n|.
    let n = u.cross(v);
    let nn = n.length_squared();
    if !(nn > 0.0) {
        return 0.0;
    }
    let r2 = 0.5 * (u.length_squared() + v.length_squared());
    let dn = c.dot(n);
    let t = dn / nn;
    let h2 = dn * t;
    let par = c - t * n;
    let rho2 = par.length_squared();
    let (rho, r) = (rho2.sqrt(), r2.sqrt());
    let s = ((h2 + (rho - r) * (rho - r)) * (h2 + (rho + r) * (rho + r))).sqrt();
    if !(s > 0.0) {
        return 0.0;
    }
    let k = h2 + r2 - rho2;
    let x = if k >= 0.0 { s + k } else { 4.0 * h2 * rho2 / (s - k) };
    let sign = if dn < 0.0 { -1.0 } else { 1.0 };
    let f = (x * sign * n.z + 2.0 * dn.abs() * par.z) / (s * (s + h2 + rho2 + r2));
    f.clamp(0.0, 1.0)
}

/// The identity lobe's (Lambert's) integral of an ellipse wholly above `z = 0`: a circle's
/// (to [`CIRCLE_TOLERANCE`]) in closed form ([`circle_form_factor_z`]), any other through its
/// cone ([`ellipse_form_factor_z`]). Only the identity keeps a circular disk a circle: after a
/// lobe's `M⁻¹` the ellipse takes the cone without the test.
#[inline(always)]
#[must_use]
pub fn lambert_ellipse(c: Vec3, u: Vec3, v: Vec3) -> f32 {
    if is_circle(u, v) { circle_form_factor_z(c, u, v) } else { ellipse_form_factor_z(c, u, v) }
}

/// `(sin, cos)` of `acos(a)/3` for `a ∈ [−1, 1]` to ~1e-4: Abramowitz & Stegun 4.4.45 for the
/// arc cosine (|ε| ≤ 6.8e-5), short Taylor series on `[0, π/3]`. Only [`cone_root`]'s starting
/// point: its Newton step polishes the root (an error δ becomes ~δ²).
#[inline(always)]
fn third_angle_sin_cos(a: f32) -> (f32, f32) {
    let x = a.abs();
    let p = 1.570_728_8 + x * (-0.212_114_4 + x * (0.074_261 + x * -0.018_729_3));
    let acos_x = (1.0 - x).max(0.0).sqrt() * p;
    let phi = if a < 0.0 { std::f32::consts::PI - acos_x } else { acos_x };
    let y = phi * (1.0 / 3.0);
    let y2 = y * y;
    let sin = y * (1.0 - y2 * (1.0 / 6.0 - y2 * (1.0 / 120.0 - y2 * (1.0 / 5040.0))));
    let cos = 1.0 - y2 * (0.5 - y2 * (1.0 / 24.0 - y2 * (1.0 / 720.0)));
    (sin, cos)
}

/// The root `x = −μ > 0` of `K(x) = x³ + t x² + m x − e` in `[lo, hi] = [L², |c|²]` (the one
/// negative eigenvalue of `S`, bounded by the Rayleigh quotients of `S` at the ellipse's normal
/// and at `ĉ`; the other two roots of `K` are `−μ1, −μ2 ≤ 0`).
///
/// The trigonometric solution is accurate only for the root of largest magnitude (a root near
/// another one loses √ε, a small one `ε·|largest|`). So: if `x` is the largest root, take it
/// directly; otherwise take the most negative root `z = −μ_max`, deflate `K = (x − z)(x² + βx + γ)`
/// with `γ = e/z`, `β = (γ − m)/z` (no cancellation: `t + z` would cancel), and solve the
/// quadratic stably. One Newton step inside the bracket then polishes (a point close to a large
/// disk puts `x` next to `−μ_min`, both tiny against `μ_max`): the start is within ~1e-4
/// (relative) of the root, the step squares that to below f32's rounding. A second step changed
/// no measured error (`f32_cone_matches_the_jacobi_reference`: 3.8e-5 with either count) and cost
/// 4% of a disk light's shading (`cargo bench -p ltc-core --bench shade`, its last table).
#[inline]
fn cone_root(t: f32, m: f32, e: f32, lo: f32, hi: f32) -> f32 {
    let (mut lo, mut hi) = (lo.min(hi), hi);
    // Depressed cubic y³ + p y + q with x = y − t/3; three real roots, so p ≤ 0 up to rounding.
    let t3 = t * (1.0 / 3.0);
    let p = m - t * t3;
    let q = t3 * (2.0 * t3 * t3 - m) - e;
    let r = (-p * (1.0 / 3.0)).max(0.0).sqrt();
    let arg = if r > 0.0 { (-0.5 * q / (r * r * r)).clamp(-1.0, 1.0) } else { 1.0 };
    let (s3, c3) = third_angle_sin_cos(arg);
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
    let kx = ((x + t) * x + m) * x - e;
    let dk = (3.0 * x + 2.0 * t) * x + m;
    if kx > 0.0 {
        hi = x;
    } else {
        lo = x;
    }
    let next = x - kx / dk;
    if next >= lo && next <= hi { next } else { 0.5 * (lo + hi) }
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

/// Vertices per cap arc of the tube's outline polygon (`4 + 2·3 = 10` in all): measured, three
/// keep the tube's lobe error at the table's own (one: tiny, cap-dominated tubes 5.9% max; two:
/// 1.2%; three: 0.76%; six: 0.78%) at 10 instead of 16 edges.
pub const TUBE_ARC_POINTS: usize = 3;

/// Vertices of the polygon that stands for the part of an ellipse above a horizon: its visible
/// arc, both ends on the horizon (see the module docs).
pub const ELLIPSE_POLYGON_VERTICES: usize = 16;

/// The polygon of [`ELLIPSE_POLYGON_VERTICES`] vertices that stands, for the lobe with this
/// `M⁻¹`, for the part above the surface's horizon `z = 0` of the ellipse `c + u cos t + v sin t`
/// when the ellipse straddles that plane: the polygon [`shade_shape`] integrates there, in the
/// lobe's cosine space (the identity: the surface's own) — the visible arc, about the horizon's
/// image under `M⁻¹`, of the section of the mapped ellipse's cone of directions square to its
/// axis (the same directions, with vertices spread more evenly over them than along the ellipse
/// itself), both ends exactly on that plane, area-keeping vertices between, facing the origin;
/// `shade_shape` then clips it at the cosine's horizon. `None` where the ellipse is wholly
/// below. Meaningful only for an ellipse that straddles `z = 0` (one wholly above needs no
/// polygon). Twin: `ltc_ellipse_visible_polygon` (WGSL), which generates the same vertices one
/// by one.
#[must_use]
pub fn visible_ellipse_polygon(inv_m: Mat3, c: Vec3, u: Vec3, v: Vec3) -> Option<[Vec3; ELLIPSE_POLYGON_VERTICES]> {
    let mut out = [Vec3::ZERO; MAX_VERTICES];
    let n = lobe_visible_part(LobeMat(inv_m), inv_m * c, inv_m * u, inv_m * v, false, &mut out);
    (n == ELLIPSE_POLYGON_VERTICES).then(|| std::array::from_fn(|i| out[i]))
}

/// The unit normal of the image under `M⁻¹` of the surface's horizon plane `z = 0` (a plane
/// through the origin: `M⁻¹x × M⁻¹y`), on the side of `M⁻¹z` — what is above the surface's
/// horizon is on its positive side in the lobe's cosine space.
#[inline(always)]
fn horizon_normal<I: InvM>(inv: I) -> Vec3 {
    let h = inv.apply(Vec3::X).cross(inv.apply(Vec3::Y));
    let h = if h.dot(inv.apply(Vec3::Z)) < 0.0 { -h } else { h };
    h.normalize_or(Vec3::Z)
}

/// Whether the ellipse `c + u cos t + v sin t` lies wholly above `z = 0`:
/// `min_t z(t) = c_z − √(u_z² + v_z²) > 0`.
#[inline(always)]
fn ellipse_above(c: Vec3, u: Vec3, v: Vec3) -> bool {
    c.z > 0.0 && c.z * c.z > u.z * u.z + v.z * v.z
}

/// The part on the positive side of the unit normal `h` (a plane through the origin) of an
/// ellipse that straddles that plane, given as `(c, u, v)`, the section of its cone of directions
/// (the same directions: [`cone_section`]; the ellipse itself where the cone is degenerate), as a polygon of `N` =
/// [`ELLIPSE_POLYGON_VERTICES`] vertices facing the origin. Written below for `h = ẑ`: the visible arc
/// `t ∈ [φ − α, φ + α]` (`z(t) = c_z + A cos(t − φ)`, `A = √(u_z² + v_z²)`, `cos α = −c_z/A`)
/// with its two ends exactly on the horizon, closed by the horizon itself. All the vertices go
/// to the visible arc (`m = N − 2` inside it, `Δ = 2α/(m + 1)` apart), pushed out to the radius
/// `s` that keeps the arc's area with the chords between them (as for the tube's caps,
/// `(m − 1)s² sin Δ + 2s sin Δ = (m + 1)Δ`; an affine map keeps area ratios). Returns 0
/// vertices where the ellipse is wholly below. The polygon is already clipped: the horizon clip
/// passes it through unchanged.
#[inline(always)]
fn section_visible_polygon(c: Vec3, u: Vec3, v: Vec3, h: Vec3, out: &mut [Vec3; MAX_VERTICES]) -> usize {
    const N: usize = ELLIPSE_POLYGON_VERTICES;
    let v = if u.cross(v).dot(c) > 0.0 { -v } else { v };
    let Some(arc) = VisibleArc::new(h.dot(c), h.dot(u), h.dot(v)) else { return 0 };
    // Start at t = φ − α.
    let (mut ct, mut st) = arc.start;
    let m = (N - 2) as f32;
    let step = 2.0 * arc.cos_a.acos() / (m + 1.0);
    let (sin_d, cos_d) = step.sin_cos();
    let ratio = if sin_d > 1e-4 { step / sin_d } else { 1.0 }; // Δ / sin Δ
    let s = ((1.0 + (m - 1.0) * (m + 1.0) * ratio).sqrt() - 1.0) / (m - 1.0);
    let first = c + ct * u + st * v;
    out[0] = first - h.dot(first) * h;
    for o in &mut out[1..N - 1] {
        (ct, st) = (ct * cos_d - st * sin_d, st * cos_d + ct * sin_d);
        *o = c + s * (ct * u + st * v);
    }
    // The far end, t = φ + α, exactly (not by the recurrence).
    let last = c + arc.end.0 * u + arc.end.1 * v;
    out[N - 1] = last - h.dot(last) * h;
    N
}

/// The arc `t ∈ [φ − α, φ + α]` of an ellipse `c + u cos t + v sin t` on the positive side of a
/// plane through the origin, from `h·c`, `h·u`, `h·v` (`h` its unit normal):
/// `h·p(t) = h·c + A cos(t − φ)`, `A = √((h·u)² + (h·v)²)`, `cos α = −h·c/A`. What the visible
/// 16-gon ([`section_visible_polygon`]) and the exact integral (`straddling_circle_lambert`) both
/// run along. Twin: `ltc_visible_arc` (WGSL).
struct VisibleArc {
    cos_a: f32,
    sin_a: f32,
    /// `(cos, sin)` of `φ − α` and of `φ + α`.
    start: (f32, f32),
    end: (f32, f32),
}

impl VisibleArc {
    /// `None` where the ellipse is wholly on the negative side.
    #[inline(always)]
    fn new(hc: f32, hu: f32, hv: f32) -> Option<Self> {
        let a = hu.hypot(hv);
        if !(hc > -a) {
            return None;
        }
        let cos_a = (-hc / a).clamp(-1.0, 1.0);
        let sin_a = (1.0 - cos_a * cos_a).max(0.0).sqrt();
        let (cos_p, sin_p) = (hu / a, hv / a);
        Some(Self {
            cos_a,
            sin_a,
            start: (cos_p * cos_a + sin_p * sin_a, sin_p * cos_a - cos_p * sin_a),
            end: (cos_p * cos_a - sin_p * sin_a, sin_p * cos_a + cos_p * sin_a),
        })
    }
}

/// The outline of the capsule `(a, b, r)` seen from the origin (outside it, `d > r` from its
/// axis) as one polygon facing the origin: the two silhouette generators of the cylinder (where
/// the tangent planes through the origin touch it, `R²/d` from the axis towards the origin and
/// `R√(1 − R²/d²)` to either side) and, between their ends, the outer arc of each cap's tangent
/// circle (centre `a(1 − R²/|a|²)`, radius `R√(1 − R²/|a|²)`, in the plane ⊥ `a`), each with
/// [`TUBE_ARC_POINTS`] vertices pushed out to keep the arc's area. The generators' ends are
/// exactly on the tangent circles: the polygon is the capsule's silhouette up to the chords of
/// the arcs. Returns the vertex count (`4 + 2·TUBE_ARC_POINTS`).
///
/// A line light's outline is the same without the arcs ([`line_outline`]).
#[inline(always)]
fn capsule_outline(a: Vec3, b: Vec3, r: f32, out: &mut [Vec3; MAX_VERTICES]) -> usize {
    let t = (b - a).normalize();
    let foot = a - a.dot(t) * t;
    let d2 = foot.length_squared();
    let w_dir = t.cross(foot).normalize();
    let shift = -(r * r / d2) * foot;
    let half = r * ((d2 - r * r).max(0.0) / d2).sqrt();
    let w = half * w_dir;
    let (sa, sb) = (a + shift, b + shift);
    let mut n = 0;
    out[n] = sa - w;
    out[n + 1] = sb - w;
    n += 2;
    n = cap_arc(b, r, t, w_dir, half, sb + w, -1.0, out, n);
    out[n] = sb + w;
    out[n + 1] = sa + w;
    n += 2;
    n = cap_arc(a, r, -t, w_dir, half, sa + w, 1.0, out, n);
    // Front (counter-clockwise) towards the origin: the quad's normal t × w must point to it.
    if t.cross(w).dot(a + b) > 0.0 {
        out[..n].reverse();
    }
    n
}

/// Appends the [`TUBE_ARC_POINTS`] (three) inner vertices of the outer arc of the cap centred at
/// `e` (`away`: the axis direction pointing out of the capsule at this end) between its two
/// tangent points `e + shift ± half·w_dir`; `dir` = +1 from the `+w` point to the `−w` one, −1
/// back. The arc spans `2β` about the outer direction (`cos β`, `sin β` from the tangent point,
/// no trigonometry); its vertices sit at the middle and at `±β/2` (half-angle formulas), at the
/// radius `s·ρ` that keeps the arc's area with the chords through them: for `m` vertices `Δ`
/// apart, `(m − 1)s² sin Δ + 2s sin Δ = (m + 1)Δ`, here `s = (√(1 + 8Δ/sin Δ) − 1)/2`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn cap_arc(
    e: Vec3,
    r: f32,
    away: Vec3,
    w_dir: Vec3,
    half: f32,
    plus: Vec3,
    dir: f32,
    out: &mut [Vec3; MAX_VERTICES],
    n: usize,
) -> usize {
    let e2 = e.length_squared();
    let k = (e2 - r * r).max(0.0) / e2; // cos²σ of this cap
    let centre = e * k;
    let rho = r * k.sqrt();
    // The outer direction in the circle's plane (⊥ e): `away` projected (⊥ w_dir already).
    let out_dir = (away - away.dot(e) / e2 * e).normalize_or_zero();
    // The `+w` tangent point is at β from out_dir: (sin β, cos β)·ρ in (w_dir, out_dir).
    let y = (plus - centre).dot(out_dir);
    // (Lengths of a light and its distance: no overflow to guard against, unlike hypot's.)
    let len = (half * half + y * y).sqrt();
    let cos_b = if len > 0.0 { (y / len).clamp(-1.0, 1.0) } else { 1.0 };
    let (ch, sh) = ((0.5 * (1.0 + cos_b)).sqrt(), (0.5 * (1.0 - cos_b)).sqrt()); // cos, sin β/2
    // Δ / sin Δ for Δ = β/2 ∈ [0, π/2] from cos Δ by the edge integral's polynomial (relative
    // error ≤ 2.6e-7 there), instead of atan2 and a division.
    let ratio = crate::edge::theta_over_sin(1.0 - ch);
    let s = rho * 0.5 * ((1.0 + 8.0 * ratio).sqrt() - 1.0);
    let side = (s * sh * dir) * w_dir;
    let mid = centre + (s * ch) * out_dir;
    out[n] = mid + side;
    out[n + 1] = centre + s * out_dir;
    out[n + 2] = mid - side;
    n + 3
}

/// The line light's outline: the quad between the cylinder's two silhouette generators (see
/// [`capsule_outline`]), front towards the origin. Seen end-on it subtends nothing.
#[inline(always)]
fn line_outline(a: Vec3, b: Vec3, r: f32) -> [Vec3; 4] {
    let t = (b - a).normalize();
    let foot = a - a.dot(t) * t;
    let d2 = foot.length_squared();
    let Some(w) = t.cross(foot).try_normalize() else {
        return [a; 4];
    };
    let shift = -(r * r / d2) * foot;
    let half = r * ((d2 - r * r).max(0.0) / d2).sqrt();
    let (a, b, w) = (a + shift, b + shift, half * w);
    let mut q = [a - w, b - w, b + w, a + w];
    if t.cross(w).dot(a + b) > 0.0 {
        q.reverse();
    }
    q
}

/// What both lobes of a point integrate: the per-point half of a shape's integral (the
/// outline and the surface-horizon clip are shared by the specular and diffuse lobes).
#[derive(Clone, Copy, Debug)]
// A stack temporary of one shading call: boxing the outline would allocate per point.
#[allow(clippy::large_enum_variant)]
enum Prepared {
    /// Nothing visible (behind a one-sided disk, on its plane).
    Zero,
    /// The point inside the emitter.
    Hemisphere,
    /// An ellipse (a disk, a sphere's tangent circle); `exact`: a sphere light's own vector form
    /// factor, exact for the identity lobe. Where it straddles a horizon, each lobe builds its
    /// visible part in its own cosine space ([`integrate_prepared`]).
    Ellipse { c: Vec3, u: Vec3, v: Vec3, exact: Option<Vec3> },
    /// A tube's outline facing the origin (10 vertices), clipped at the surface's horizon with
    /// [`HorizonMode::Clip`] (at most 15); `n` ≤ [`OUTLINE_VERTICES`].
    Outline { v: [Vec3; OUTLINE_VERTICES], n: usize },
    /// A line's quad, clipped at the surface's horizon with [`HorizonMode::Clip`] (`n` ≤ 6).
    Quad { v: [Vec3; 6], n: usize },
}

/// Capacity of [`Prepared::Outline`] and of an ellipse's visible part: a tube's outline clipped
/// once at the surface's horizon (a clip turns `n` vertices into at most `3n/2`). Its second
/// clip, at a lobe's cosine horizon, needs at most `3/2` of it ([`OUTLINE_CLIPPED_VERTICES`]).
/// Sized for the shapes' own outlines instead of the polygons' 24/36: every shading call
/// zero-fills and copies these buffers.
const OUTLINE_VERTICES: usize = ELLIPSE_POLYGON_VERTICES;
const OUTLINE_CLIPPED_VERTICES: usize = OUTLINE_VERTICES * 3 / 2;
const _: () = assert!((4 + 2 * TUBE_ARC_POINTS) * 3 / 2 <= OUTLINE_VERTICES);
const _: () = assert!(ELLIPSE_POLYGON_VERTICES <= MAX_VERTICES);

/// The tube's outline `v` (10 vertices) clipped at the surface's horizon (Clip) or as it is.
#[inline(always)]
fn prepared_outline(v: &[Vec3], options: ShadeOptions) -> Prepared {
    let mut out = [Vec3::ZERO; OUTLINE_VERTICES];
    let n = if options.horizon == HorizonMode::Clip {
        let mut buf = [Vec3::ZERO; OUTLINE_VERTICES];
        let above = clip_surface(v, &mut buf);
        out[..above.len()].copy_from_slice(above);
        above.len()
    } else {
        out[..v.len()].copy_from_slice(v);
        v.len()
    };
    Prepared::Outline { v: out, n }
}

/// The tangent circle of the sphere `(c, r)` seen from the origin (outside it): centre
/// `c·cos²σ`, half-axes `R cos σ` (`e1 × e2 = ĉ`), and the sphere's own vector form factor.
#[inline(always)]
fn sphere_circle(c: Vec3, r: f32) -> (Vec3, Vec3, Vec3, Vec3) {
    let d2 = c.length_squared();
    let d = d2.sqrt();
    // cos²σ = (d − r)(d + r)/d², accurate when the point nearly touches the sphere.
    let cos2 = ((d - r) * (d + r) / d2).max(0.0);
    let (e1, e2) = orthonormal_basis(c / d);
    let rd = r * cos2.sqrt();
    (c * cos2, rd * e1, rd * e2, c * (r * r / (d2 * d)))
}

/// The per-point half of a shape's integral (see [`Prepared`]).
#[inline(always)]
fn prepare(local: &LocalShape, two_sided: bool, options: ShadeOptions) -> Prepared {
    if local.contains_origin() {
        return Prepared::Hemisphere;
    }
    match *local {
        LocalShape::Disk { center, u, v, facing } => {
            if facing == 0.0 || (!two_sided && facing < 0.0) {
                return Prepared::Zero;
            }
            Prepared::Ellipse { c: center, u, v, exact: None }
        }
        LocalShape::Sphere { center, radius } => {
            let (c, u, v, f) = sphere_circle(center, radius);
            Prepared::Ellipse { c, u, v, exact: Some(f) }
        }
        LocalShape::Line { a, b, radius } => {
            let q = line_outline(a, b, radius);
            let mut v = [Vec3::ZERO; 6];
            let n = if options.horizon == HorizonMode::Clip {
                let mut buf = [Vec3::ZERO; 6];
                let above = clip_surface(&q, &mut buf);
                v[..above.len()].copy_from_slice(above);
                above.len()
            } else {
                v[..4].copy_from_slice(&q);
                4
            };
            Prepared::Quad { v, n }
        }
        LocalShape::Tube { a, b, radius } => {
            let t = (b - a).normalize();
            if a.cross(t).length_squared() <= radius * radius {
                // Within the axis's extension, beyond an end: the near cap hides the rest (its
                // cone contains the far cap's and the body's).
                let near = if a.length_squared() <= b.length_squared() { a } else { b };
                let (c, u, v, f) = sphere_circle(near, radius);
                return Prepared::Ellipse { c, u, v, exact: Some(f) };
            }
            let mut v = [Vec3::ZERO; MAX_VERTICES];
            let n = capsule_outline(a, b, radius, &mut v);
            prepared_outline(&v[..n], options)
        }
    }
}

/// The visible part, for the lobe `inv`, of an ellipse that straddles a horizon, given as its
/// image `(tc, tu, tv)` under `M⁻¹`: built in the lobe's cosine space about the straddled
/// horizon — the cosine's where `surface_above`, else the surface's mapped by `M⁻¹` — on the
/// section of its cone ([`cone_section`]) into `out`; its vertex count. (Under the identity a
/// circle's part is exact instead: [`straddling_circle_lambert`].)
#[inline(always)]
fn lobe_visible_part<I: InvM>(
    inv: I,
    tc: Vec3,
    tu: Vec3,
    tv: Vec3,
    surface_above: bool,
    out: &mut [Vec3; MAX_VERTICES],
) -> usize {
    let h = if surface_above || inv.is_identity() { Vec3::Z } else { horizon_normal(inv) };
    let (c, u, v) = cone_section(tc, tu, tv).unwrap_or((tc, tu, tv));
    section_visible_polygon(c, u, v, h, out)
}

/// The LTC integral of a [`Prepared`] shape for one lobe.
#[inline(always)]
fn integrate_prepared<I: InvM>(inv: I, p: &Prepared, options: ShadeOptions, table: Option<&LtcTable>) -> f32 {
    let v = match *p {
        Prepared::Zero => 0.0,
        Prepared::Hemisphere => hemisphere_integral(inv, options, table),
        Prepared::Ellipse { exact: Some(f), .. } if inv.is_identity() => {
            // A sphere's own cone under the identity: the horizon-clipped sphere is exact.
            sphere_integral(f, options.horizon, table)
        }
        Prepared::Ellipse { c, u, v, .. } => {
            let (tc, tu, tv) = (inv.apply(c), inv.apply(u), inv.apply(v));
            let surface_above = ellipse_above(c, u, v);
            if options.horizon != HorizonMode::Clip {
                sphere_integral(ellipse_form_factor(tc, tu, tv), options.horizon, table)
            } else if surface_above && ellipse_above(tc, tu, tv) {
                // The cone above both horizons: its form factor vector's z, exact.
                if inv.is_identity() { lambert_ellipse(tc, tu, tv) } else { ellipse_form_factor_z(tc, tu, tv) }
            } else {
                // It straddles a horizon: its visible part as a polygon, built in this lobe's
                // cosine space (where the ellipse is (tc, tu, tv)) about the straddled horizon —
                // the surface's, mapped by M⁻¹ (its plane through the origin maps to a plane),
                // else the cosine's — then clipped at the cosine's horizon. Built where the lobe
                // integrates it, the polygon's vertices are spread by this lobe's view of it (one
                // polygon built before M⁻¹ on the disk's own rim was 0.97 off next to the rim for
                // a roughness-0.1 lobe: `straddling_disk_next_to_its_rim`). The
                // clip passes it through where it is already above (its ends on the horizon)
                // except where an area-keeping vertex next to an end dips below; the WGSL twin
                // clips it the same way.
                if inv.is_identity() && is_circle(tu, tv) {
                    // Lambert's part of a straddling circle: exact, in closed form.
                    return straddling_circle_lambert(tc, tu, tv).clamp(0.0, 1.0);
                }
                let mut poly = [Vec3::ZERO; OUTLINE_VERTICES];
                let n = lobe_visible_part(inv, tc, tu, tv, surface_above, &mut poly);
                let mut buf = [Vec3::ZERO; OUTLINE_CLIPPED_VERTICES];
                form_factor_z(clip_surface(&poly[..n], &mut buf), options.edge).max(0.0)
            }
        }
        Prepared::Outline { ref v, n } => {
            outline_integral::<I, OUTLINE_VERTICES, OUTLINE_CLIPPED_VERTICES>(inv, &v[..n], options, table)
        }
        Prepared::Quad { ref v, n } => outline_integral::<I, 4, 9>(inv, &v[..n], options, table),
    };
    v.clamp(0.0, 1.0)
}

/// The LTC integral `∫ D dω` of a shape for the LTC `ltc`, with the side and horizon rules
/// applied (0 behind a one-sided disk or on its plane; the whole hemisphere for a point inside a
/// sphere or tube). [`ShadeOptions::horizon`]: `Clip` (the default) integrates an ellipse (disk,
/// a sphere's tangent circle) exactly where it lies above both horizons and as its 16-gon
/// through the exact clip where it does not, the line and tube outlines through the exact clip;
/// `Sphere` and `SphereTable` use the equivalent sphere (ellipses) and the polygon's vector form
/// factor (outlines) with the horizon-clipped sphere, `SphereTable` from `sphere_table`.
#[must_use]
pub fn integrate_shape(
    ltc: &Ltc,
    local: &LocalShape,
    two_sided: bool,
    options: ShadeOptions,
    sphere_table: Option<&LtcTable>,
) -> f32 {
    integrate_prepared(LobeMat(ltc.inv_m), &prepare(local, two_sided, options), options, sphere_table)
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
    let prepared = prepare(&local, light.two_sided, options);
    if let Prepared::Zero = prepared {
        return Shaded::default();
    }
    let PointLobes { spec, s, diff, diff_norm } = point_lobes(material, tables, cos_theta);
    let table = Some(tables.ggx);
    // Polygons with both lobes exact under the clip: their edges in one lane pass, as `shade`'s.
    let unit = |(s, d): (f32, f32)| (s.clamp(0.0, 1.0), d.clamp(0.0, 1.0));
    let (i_spec, i_diff) = match prepared {
        Prepared::Outline { ref v, n } if options.horizon == HorizonMode::Clip => {
            unit(lobes_above::<OUTLINE_VERTICES, OUTLINE_CLIPPED_VERTICES>(spec, diff, &v[..n], options.edge))
        }
        Prepared::Quad { ref v, n } if options.horizon == HorizonMode::Clip => {
            unit(lobes_above::<6, 9>(spec, diff, &v[..n], options.edge))
        }
        _ => (integrate_prepared(spec, &prepared, options, table), integrate_prepared(diff, &prepared, options, table)),
    };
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

/// f64 twin of the outline integral: surface clip, `M⁻¹`, cosine clip, the form factor's z.
fn outline_integral_f64(inv: DMat3, v: &[DVec3]) -> f64 {
    let above = clip_to_horizon_f64(v);
    let t: Vec<DVec3> = above.iter().map(|p| inv * *p).collect();
    let c = clip_to_horizon_f64(&t);
    if c.len() < 3 { 0.0 } else { form_factor_vector_f64(&c).z.max(0.0) }
}

/// f64 twin of [`cone_section`], computed independently: the axis and `S₂` from the Jacobi
/// eigen-solver's eigenvectors and values (`S₂`'s Cholesky factor in the other two eigenvectors'
/// basis is diagonal: `√μ1`, `√μ2`), centre `√x·â`. `None` for an ellipse seen edge-on.
fn cone_section_f64(c: DVec3, u: DVec3, v: DVec3) -> Option<(DVec3, DVec3, DVec3)> {
    let lc = c.length();
    let (c, u, v) = (c / lc, u / lc, v / lc);
    if !(c.dot(u.cross(v)).abs() > 0.0) {
        return None;
    }
    let (vals, vecs) = jacobi_eigen(outer(u, u) + outer(v, v) - outer(c, c));
    let i = (0..3).min_by(|&a, &b| vals[a].total_cmp(&vals[b])).unwrap_or(0);
    let (j, k) = ((i + 1) % 3, (i + 2) % 3);
    let a = vecs.col(i).normalize();
    let a = if a.dot(c) < 0.0 { -a } else { a };
    let w = |j: usize| vals[j].max(0.0).sqrt() * vecs.col(j).normalize();
    Some(((-vals[i]).sqrt() * a, w(j), w(k)))
}

/// f64 twin of [`lobe_visible_part`]'s polygon: the visible arc (on the positive side of the unit
/// normal `h`) of the cone's section ([`cone_section_f64`]), by [`arc_polygon_f64`].
fn ellipse_visible_polygon_f64(c: DVec3, u: DVec3, v: DVec3, h: DVec3, count: usize) -> Vec<DVec3> {
    let (c, u, v) = cone_section_f64(c, u, v).unwrap_or((c, u, v));
    arc_polygon_f64(c, u, v, h, count)
}

/// f64 twin of [`horizon_normal`].
fn horizon_normal_f64(inv: DMat3) -> DVec3 {
    let h = (inv * DVec3::X).cross(inv * DVec3::Y);
    (if h.dot(inv * DVec3::Z) < 0.0 { -h } else { h }).normalize()
}

/// The visible arc (on the positive side of the unit normal `h`) of the ellipse `(c, u, v)`
/// itself as [`section_visible_polygon`] builds it from the section, in f64 by trigonometry
/// (angles, not a recurrence).
fn arc_polygon_f64(c: DVec3, u: DVec3, v: DVec3, h: DVec3, count: usize) -> Vec<DVec3> {
    let v = if u.cross(v).dot(c) > 0.0 { -v } else { v };
    let (hc, hu, hv) = (h.dot(c), h.dot(u), h.dot(v));
    let a = hu.hypot(hv);
    if !(hc > -a) {
        return Vec::new();
    }
    let alpha = (-hc / a).clamp(-1.0, 1.0).acos();
    let phi = hv.atan2(hu);
    let m = (count - 2) as f64;
    let step = 2.0 * alpha / (m + 1.0);
    let ratio = if step > 0.0 { step / step.sin() } else { 1.0 };
    let s = ((1.0 + (m - 1.0) * (m + 1.0) * ratio).sqrt() - 1.0) / (m - 1.0);
    (0..count)
        .map(|j| {
            let t = phi - alpha + j as f64 * step;
            let end = j == 0 || j == count - 1;
            let p = c + if end { 1.0 } else { s } * (t.cos() * u + t.sin() * v);
            if end { p - h.dot(p) * h } else { p }
        })
        .collect()
}

/// f64 twin of the ellipse's integral with [`HorizonMode::Clip`]: the cone's exact form factor
/// where the ellipse is above both horizons, else its visible part's polygon, built in the
/// lobe's cosine space about the straddled horizon and clipped at the cosine's.
fn ellipse_integral_f64(inv: DMat3, c: DVec3, u: DVec3, v: DVec3) -> f64 {
    let above = |c: DVec3, u: DVec3, v: DVec3| c.z > 0.0 && c.z * c.z > u.z * u.z + v.z * v.z;
    let (tc, tu, tv) = (inv * c, inv * u, inv * v);
    let surface_above = above(c, u, v);
    if surface_above && above(tc, tu, tv) {
        return ellipse_form_factor_f64(tc, tu, tv).z;
    }
    let h = if surface_above { DVec3::Z } else { horizon_normal_f64(inv) };
    // The identity lobe's part of a straddling circle is exact (`straddling_circle_lambert`): here
    // its 1024-gon (off by ~3e-7, `straddling_polygon_convergence`), computed independently.
    let (uu, vv, uv) = (u.length_squared(), v.length_squared(), u.dot(v));
    let circle = (uu - vv).abs() <= f64::from(CIRCLE_TOLERANCE) * uu && uv.abs() <= f64::from(CIRCLE_TOLERANCE) * uu;
    let count = if inv == DMat3::IDENTITY && circle { 1024 } else { ELLIPSE_POLYGON_VERTICES };
    outline_integral_f64(DMat3::IDENTITY, &ellipse_visible_polygon_f64(tc, tu, tv, h, count))
}

/// f64 twin of [`sphere_circle`] + the ellipse's integral (the identity exact).
fn sphere_light_integral_f64(inv: DMat3, c: DVec3, r: f64) -> f64 {
    let d2 = c.length_squared();
    let d = d2.sqrt();
    if inv == DMat3::IDENTITY {
        return sphere_form_factor_f64(c * (r * r / (d2 * d)));
    }
    let cos2 = ((d - r) * (d + r) / d2).max(0.0);
    let (e1, e2) = orthonormal_basis_f64(c / d);
    let rd = r * cos2.sqrt();
    ellipse_integral_f64(inv, c * cos2, rd * e1, rd * e2)
}

/// f64 twin of [`capsule_outline`] (arcs by trigonometry instead of a rotation recurrence), or
/// of [`line_outline`] with `arcs = false`.
fn capsule_outline_f64(a: DVec3, b: DVec3, r: f64, arcs: bool) -> Vec<DVec3> {
    let t = (b - a).normalize();
    let foot = a - a.dot(t) * t;
    let d2 = foot.length_squared();
    let Some(w_dir) = t.cross(foot).try_normalize() else { return Vec::new() };
    let shift = -(r * r / d2) * foot;
    let half = r * ((d2 - r * r).max(0.0) / d2).sqrt();
    let w = half * w_dir;
    let (sa, sb) = (a + shift, b + shift);
    let arc = |e: DVec3, away: DVec3, plus: DVec3| -> Vec<DVec3> {
        let e2 = e.length_squared();
        let k = (e2 - r * r).max(0.0) / e2;
        let centre = e * k;
        let rho = r * k.sqrt();
        let out_dir = (away - away.dot(e) / e2 * e).normalize_or_zero();
        let theta0 = (plus - centre).dot(out_dir).atan2(half);
        let m = TUBE_ARC_POINTS as f64;
        let step = (std::f64::consts::PI - 2.0 * theta0) / (m + 1.0);
        // The area-keeping radius, (m − 1)s² sin Δ + 2s sin Δ = (m + 1)Δ solved for s.
        let c = (m + 1.0) * step / step.sin();
        let s = rho * ((1.0 + (m - 1.0) * c).sqrt() - 1.0) / (m - 1.0);
        (1..=TUBE_ARC_POINTS)
            .map(|j| {
                let (sn, cs) = (theta0 + j as f64 * step).sin_cos();
                centre + s * (cs * w_dir + sn * out_dir)
            })
            .collect()
    };
    let mut q = vec![sa - w, sb - w];
    if arcs {
        q.extend(arc(b, t, sb + w).into_iter().rev());
    }
    q.extend([sb + w, sa + w]);
    if arcs {
        q.extend(arc(a, -t, sa + w));
    }
    if t.cross(w).dot(a + b) > 0.0 {
        q.reverse();
    }
    q
}

/// f64 reference of [`integrate_shape`] with [`HorizonMode::Clip`] (the default): the same
/// method, the ellipse's cone solved independently ([`ellipse_form_factor_f64`]), the 16-gon and
/// the cap arcs by trigonometry, the clips and edge integrals in f64.
#[must_use]
pub fn integrate_shape_f64(ltc: &LtcF64, local: &LocalShapeF64, two_sided: bool) -> f64 {
    let inv = ltc.inv_m;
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
            ellipse_integral_f64(inv, center, u, v)
        }
        LocalShapeF64::Sphere { center, radius } => sphere_light_integral_f64(inv, center, radius),
        LocalShapeF64::Line { a, b, radius } => outline_integral_f64(inv, &capsule_outline_f64(a, b, radius, false)),
        LocalShapeF64::Tube { a, b, radius } => {
            let t = (b - a).normalize();
            if a.cross(t).length_squared() <= radius * radius {
                let near = if a.length_squared() <= b.length_squared() { a } else { b };
                sphere_light_integral_f64(inv, near, radius)
            } else {
                outline_integral_f64(inv, &capsule_outline_f64(a, b, radius, true))
            }
        }
    };
    v.clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::EdgeMode;

    /// A lobe's integral (`M⁻¹`, the ellipse, the vertex count) of an ellipse straddling the
    /// surface's horizon by one construction of its visible part, in f64.
    type Build = fn(DMat3, DVec3, DVec3, DVec3, usize) -> f64;

    /// The shipped construction: each lobe's polygon built in its cosine space on the cone's
    /// section, about the surface's mapped horizon, then clipped at the cosine's.
    fn shipped(inv: DMat3, c: DVec3, u: DVec3, v: DVec3, count: usize) -> f64 {
        let p = ellipse_visible_polygon_f64(inv * c, inv * u, inv * v, horizon_normal_f64(inv), count);
        outline_integral_f64(DMat3::IDENTITY, &p)
    }

    /// The construction before 2026-12-17: one polygon on the disk's own arc, in the surface's
    /// space, through each lobe's `M⁻¹`.
    fn before(inv: DMat3, c: DVec3, u: DVec3, v: DVec3, count: usize) -> f64 {
        outline_integral_f64(inv, &arc_polygon_f64(c, u, v, DVec3::Z, count))
    }

    /// How the visible polygon of an ellipse straddling the surface's horizon converges with its
    /// vertex count, in f64 against a 1024-vertex one, over random circular disks (radius
    /// 0.3–1.3, centres within 2 of the point and 0.6 of its horizon, random orientation), for
    /// the identity lobe and a GGX lobe from the shipped table; errors are absolute (lobe
    /// integrals ≤ 1) by the visible arc's half-angle α; for the shipped construction (the arc
    /// of the cone's section, [`cone_section`]) and the one it replaced (the arc of the disk
    /// itself). Then the old construction's worst Lambert case against the Monte Carlo ground
    /// truth, which confirms the reference (asserted within 4σ), and the shipped f32 path on it.
    /// A measurement, not a bound: `cargo test --release -p ltc-core --lib --
    /// --ignored --nocapture straddling_polygon_convergence` (docs/ACCURACY.md, *straddling*).
    #[test]
    #[ignore]
    fn straddling_polygon_convergence() {
        let table = crate::defaults::ggx();
        let mut r = crate::rng::Pcg32::new(11, 5);
        let mut g = || r.next_f64();
        let counts = [8, 12, 16, 24, 32];
        let builds: [(&str, Build); 2] =
            [("cone section, per lobe (shipped)", shipped), ("disk plane (before)", before)];
        // [build][count]: (α, |error|)
        let mut errs = vec![vec![Vec::new(); counts.len()]; builds.len()];
        let mut worst_lambert = vec![(0.0, DVec3::ZERO, DVec3::ZERO, DVec3::ZERO); builds.len()];
        let mut worst_ggx = vec![(0.0, 0.0, 0.0); builds.len()]; // (error, roughness, value)
        let mut reference_gap: f64 = 0.0;
        for _ in 0..4000 {
            let (roughness, cos_theta) = (0.05 + 0.95 * g(), 0.05 + 0.95 * g());
            let p = table.sample(roughness as f32, cos_theta as f32).inv.map(f64::from);
            let ggx = DMat3::from_cols(DVec3::new(p[0], 0.0, p[1]), DVec3::Y, DVec3::new(p[2], 0.0, p[3]));
            let c = 2.0 * DVec3::new(2.0 * g() - 1.0, 2.0 * g() - 1.0, 0.6 * g() - 0.3);
            let n = DVec3::new(2.0 * g() - 1.0, 2.0 * g() - 1.0, 2.0 * g() - 1.0).normalize();
            let (e1, e2) = orthonormal_basis_f64(n);
            let radius = 0.3 + g();
            let (u, v) = (radius * e1, radius * e2);
            let a = u.z.hypot(v.z);
            if !(c.z.abs() < a) {
                continue; // not straddling
            }
            let alpha = (-c.z / a).acos();
            for inv in [DMat3::IDENTITY, ggx] {
                let reference = shipped(inv, c, u, v, 1024);
                reference_gap = reference_gap.max((reference - before(inv, c, u, v, 1024)).abs());
                for (b, (_, build)) in builds.iter().enumerate() {
                    for (k, &count) in counts.iter().enumerate() {
                        let value = build(inv, c, u, v, count);
                        let e = (value - reference).abs();
                        errs[b][k].push((alpha, e));
                        if count == ELLIPSE_POLYGON_VERTICES {
                            if inv == DMat3::IDENTITY && e > worst_lambert[b].0 {
                                worst_lambert[b] = (e, c, u, v);
                            } else if inv != DMat3::IDENTITY && e > worst_ggx[b].0 {
                                worst_ggx[b] = (e, roughness, reference);
                            }
                        }
                    }
                }
            }
        }
        println!("the two 1024-vertex references differ by at most {reference_gap:.1e}");
        println!("| construction | vertices | α < 1: p90 | max | 1 ≤ α < 2: p90 | max | α ≥ 2: p90 | max |");
        println!("|---|---:|---:|---:|---:|---:|---:|---:|");
        for (b, (name, _)) in builds.iter().enumerate() {
            for (k, &count) in counts.iter().enumerate() {
                let mut row = format!("| {name} | {count} |");
                for (lo, hi) in [(0.0, 1.0), (1.0, 2.0), (2.0, 4.0)] {
                    let mut e: Vec<f64> =
                        errs[b][k].iter().filter(|(a, _)| (lo..hi).contains(a)).map(|x| x.1).collect();
                    e.sort_by(f64::total_cmp);
                    row += &format!(" {:.1e} | {:.1e} |", e[e.len() * 9 / 10], e[e.len() - 1]);
                }
                println!("{row}");
            }
            let (e, rough, value) = worst_ggx[b];
            println!(
                "{name}: worst {ELLIPSE_POLYGON_VERTICES}-gon error, Lambert {:.2e}, GGX {e:.2e} (roughness {rough:.3}, \
                 integral {value:.4}: {:.2}%)",
                worst_lambert[b].0,
                100.0 * e / value
            );
        }
        let (_, c, u, v) = worst_lambert[1];
        let n = u.cross(v).normalize();
        let h = c.dot(n).abs();
        let rho = (c - c.dot(n) * n).length();
        let radius = u.length();
        let rim = h.hypot(radius - rho);
        // The shipped f32 path on the same disk (Lambert, white, unit radiance: diffuse = the
        // identity lobe's integral).
        let shaded = shade_shape(
            &ShadingPoint { position: Vec3::ZERO, normal: Vec3::Z, view: Vec3::Z },
            &ShapeLight {
                shape: Shape::Disk(Disk::new(c.as_vec3(), u.as_vec3(), v.as_vec3())),
                radiance: Vec3::ONE,
                two_sided: true,
            },
            &Material { base_color: Vec3::ONE, metallic: 0.0, ..Material::default() },
            Tables { ggx: table, diffuse: None },
            ShadeOptions::default(),
        );
        let shape = LocalShapeF64::Disk { center: c, u, v, facing: 1.0 };
        let mc = crate::ground_truth::shapes::shape_integral(&crate::brdf::Lambert, DVec3::Z, &shape, true, 1 << 20, 1);
        let of = |build: Build, count| build(DMat3::IDENTITY, c, u, v, count);
        println!(
            "the disk-plane construction's worst Lambert case, a disk of radius {radius:.3} whose plane is {h:.3} \
             from the point, the point {rho:.3} from its axis ({rim:.3} from the rim): disk-plane \
             {ELLIPSE_POLYGON_VERTICES}-gon {:.5}, cone-section {ELLIPSE_POLYGON_VERTICES}-gon {:.5} (f32 shade_shape \
             {:.5}), 1024-gon {:.5}, Monte Carlo {:.5} ± {:.5}",
            of(before, ELLIPSE_POLYGON_VERTICES),
            of(shipped, ELLIPSE_POLYGON_VERTICES),
            shaded.diffuse.x,
            of(shipped, 1024),
            mc.value,
            mc.std_error
        );
        assert!((of(shipped, 1024) - mc.value).abs() < 4.0 * mc.std_error, "the reference is off");
    }

    /// A straddling disk seen from next to its rim: the shipped f32 integral (each lobe's
    /// 16-vertex visible part, built in its cosine space on the cone's section) against the f64
    /// 1024-vertex one, for the identity lobe and a sharp GGX lobe (roughness 0.1, a table
    /// sample's M⁻¹), over seeded circular disks with the point 0.005–0.2 radii from a random
    /// rim point; and, so that the sweep is known to reach the hard cases, the construction it
    /// replaced (one polygon on the disk's own arc, through each M⁻¹) in f64 on the same disks,
    /// which must be worse than 1e-2 somewhere (it is 0.43 and 0.97). Bounds: measured 8.2e-4
    /// (Lambert) and 1.1e-3 (GGX) here; over 4000 random straddling disks
    /// (`straddling_polygon_convergence`) the f64 16-gons are at most 2.9e-4 and 1.2e-3 off, and
    /// the f32 cone adds ~1e-5 (`f32_cone_matches_the_jacobi_reference`); 2e-3 and 3e-3 leave
    /// room for f32 rounding of the recurrence next to the rim, far below the 1e-2 that fails
    /// the old construction.
    #[test]
    fn straddling_disk_next_to_its_rim() {
        let table = crate::defaults::ggx();
        let p = table.sample(0.1, 0.6).inv.map(f64::from);
        let ggx = DMat3::from_cols(DVec3::new(p[0], 0.0, p[1]), DVec3::Y, DVec3::new(p[2], 0.0, p[3]));
        let lobes =
            [(Ltc::IDENTITY, DMat3::IDENTITY, 1e-4), (Ltc::try_from_inverse(ggx.as_mat3()).unwrap(), ggx, 3e-3)];
        let mut r = crate::rng::Pcg32::new(23, 9);
        let mut g = || r.next_f64();
        let (mut worst, mut worst_rel, mut worst_before, mut cases) = ([0.0f64; 2], [0.0f64; 2], [0.0f64; 2], 0);
        while cases < 2000 {
            let n = DVec3::new(2.0 * g() - 1.0, 2.0 * g() - 1.0, 2.0 * g() - 1.0).normalize();
            let (e1, e2) = orthonormal_basis_f64(n);
            let radius = 0.3 + g();
            let phi = std::f64::consts::TAU * g();
            let rim = radius * (phi.cos() * e1 + phi.sin() * e2);
            let off = DVec3::new(2.0 * g() - 1.0, 2.0 * g() - 1.0, 2.0 * g() - 1.0).normalize();
            let c = -(rim + (0.005 + 0.195 * g()) * radius * off);
            let (u, v) = (radius * e1, radius * e2);
            if !(c.z.abs() < u.z.hypot(v.z)) {
                continue; // not straddling
            }
            cases += 1;
            let facing = if u.cross(v).dot(c) < 0.0 { 1.0 } else { -1.0 };
            let local = LocalShape::Disk { center: c.as_vec3(), u: u.as_vec3(), v: v.as_vec3(), facing };
            for (k, (ltc, inv, bound)) in lobes.iter().enumerate() {
                let reference = shipped(*inv, c, u, v, 1024);
                let got = f64::from(integrate_shape(ltc, &local, true, ShadeOptions::default(), None));
                let e = (got - reference).abs();
                assert!(e <= *bound, "lobe {k}: {got} against {reference} (c {c}, u {u}, v {v})");
                worst[k] = worst[k].max(e);
                if reference > 0.01 {
                    worst_rel[k] = worst_rel[k].max(e / reference);
                }
                worst_before[k] =
                    worst_before[k].max((before(*inv, c, u, v, ELLIPSE_POLYGON_VERTICES) - reference).abs());
            }
        }
        assert!(worst_before[0] > 1e-2, "the sweep misses the rim's hard cases: {worst_before:?}");
        println!(
            "worst: Lambert {:.1e} ({:.2}%), GGX {:.1e} ({:.2}%); the disk plane's 16-gon: Lambert {:.1e}, GGX {:.1e}",
            worst[0],
            100.0 * worst_rel[0],
            worst[1],
            100.0 * worst_rel[1],
            worst_before[0],
            worst_before[1]
        );
    }

    /// `unit_scale` is a power of two that brings every normal squared length into [1, 4), and
    /// every f32 (subnormals included) scales by it exactly; zero, infinity and NaN have none.
    #[test]
    fn unit_scale_is_an_exact_power_of_two() {
        let mut cc = f32::MIN_POSITIVE;
        while cc < f32::MAX / 1.7 {
            let k = unit_scale(cc).expect("a positive finite length has a scale");
            assert_eq!(k.to_bits() & 0x007f_ffff, 0, "{k} is not a power of two");
            let s = k * k * cc;
            assert!((1.0..4.0).contains(&s), "cc {cc:e}: k²·cc = {s}");
            cc *= 1.7;
        }
        for x in [1e-45_f32, 3e-39, 1e-30, 0.7, 1e30, 1.5e38] {
            let k = unit_scale(x).expect("positive and finite");
            assert_eq!((x * k) / k, x, "{x:e} does not scale exactly by {k:e}");
        }
        assert!(unit_scale(1e-45).is_some_and(|k| k == 2f32.powi(64)), "a subnormal takes 2^64");
        for bad in [0.0, -1.0, f32::INFINITY, f32::NAN] {
            assert_eq!(unit_scale(bad), None, "{bad}");
        }
    }

    /// `shade_shape` integrates the line's quad and the tube's and straddling ellipse's outlines
    /// for both lobes in one lane pass (`lobes_above`); each lobe on its own
    /// (`integrate_prepared`, `integrate_shape`'s path) must give the same bits (zeros up to
    /// sign). Random disks, ellipses, lines and tubes around a floor, one- and two-sided, all
    /// three edge modes.
    #[test]
    fn paired_lobes_are_the_single_ones() {
        use crate::shade::point_lobes;
        let mut r = crate::rng::Pcg32::new(7, 3);
        let mut f = || r.next_f64() as f32 * 2.0 - 1.0;
        let table = crate::defaults::ggx();
        let tables = Tables { ggx: table, diffuse: None };
        let mats = crate::testing::scene::materials(1);
        let mut paired = 0;
        for i in 0..20_000 {
            let c = Vec3::new(f(), 0.5 * f() + 1.0, f());
            let ax = 0.5 * Vec3::new(f(), f(), f());
            let shape = match i % 4 {
                0 => Shape::Disk(Disk::new(c, ax, 0.5 * f().abs() * ax.any_orthonormal_vector() + 0.01 * Vec3::Y)),
                1 => Shape::Line(Line::new(c, c + ax, 0.05)),
                2 => Shape::Tube(Tube::new(c, c + ax, 0.1)),
                _ => Shape::Disk(Disk::circle(c, ax.normalize(), 0.5)),
            };
            let light = ShapeLight { shape, radiance: Vec3::ONE, two_sided: i % 3 == 0 };
            let n = Vec3::new(f(), 1.0 + f().abs(), f()).normalize();
            let v = Vec3::new(f(), f(), f()).normalize();
            let v = if v.dot(n) < 0.0 { -v } else { v };
            let p = ShadingPoint { position: Vec3::new(2.0 * f(), 0.0, 2.0 * f()), normal: n, view: v };
            let m = &mats[i % mats.len()];
            for edge in [EdgeMode::Polynomial, EdgeMode::Fast, EdgeMode::Exact] {
                let options = ShadeOptions { edge, ..ShadeOptions::default() };
                let (to_local, cos_theta) = shading_frame(p.normal, p.view);
                let prepared = prepare(&LocalShape::new(&light.shape, p.position, to_local), light.two_sided, options);
                let single = if let Prepared::Zero = prepared {
                    Shaded::default()
                } else {
                    paired += usize::from(matches!(prepared, Prepared::Outline { .. } | Prepared::Quad { .. }));
                    let PointLobes { spec, s, diff, diff_norm } = point_lobes(m, tables, cos_theta);
                    let i_spec = integrate_prepared(spec, &prepared, options, Some(table));
                    let i_diff = integrate_prepared(diff, &prepared, options, Some(table));
                    combine_lobes(light.radiance, m, &s, diff_norm, i_spec, i_diff)
                };
                let got = shade_shape(&p, &light, m, tables, options);
                let bits = |x: Vec3| (x + Vec3::ZERO).to_array().map(f32::to_bits);
                assert_eq!(bits(got.specular), bits(single.specular), "case {i}, {edge:?}");
                assert_eq!(bits(got.diffuse), bits(single.diffuse), "case {i}, {edge:?}");
            }
        }
        // The paired path must have been taken (lines always, tubes and straddling disks often).
        assert!(paired > 20_000, "{paired}");
    }

    #[test]
    fn on_axis_disk_is_r2_over_r2_plus_h2() {
        for (r, h) in [(1.0_f32, 1.0_f32), (0.01, 2.0), (100.0, 1.0), (0.3, 0.001)] {
            let f = ellipse_form_factor(Vec3::new(0.0, 0.0, h), Vec3::new(r, 0.0, 0.0), Vec3::new(0.0, r, 0.0));
            let exact = r * r / (r * r + h * h);
            assert!((f.z - exact).abs() < 2e-6 * exact.max(1e-3), "r {r} h {h}: {f} vs {exact}");
        }
    }

    #[test]
    fn form_factor_z_matches_the_axis_form() {
        // Two f32 routes to one number for ellipses above the horizon: the axis's z from the
        // adjugate against the eigenvector's. Bound: 3e-5 absolute, the axis form's own error
        // (the f32 cone agrees with the f64 Jacobi one to ~1e-6 typically, see below).
        let mut rng = crate::rng::Pcg32::new(5, 5);
        let mut g = || 2.0 * rng.next_f32() - 1.0;
        let mut worst = 0.0_f32;
        for _ in 0..20_000 {
            let c = Vec3::new(g(), g(), g() + 1.2);
            let s = 10f32.powf(1.5 * g() - 0.5);
            let (u, v) = (s * Vec3::new(g(), g(), g()), s * Vec3::new(g(), g(), g()));
            if !ellipse_above(c, u, v) || u.cross(v).length() < 1e-2 * u.length() * v.length() {
                continue;
            }
            worst = worst.max((ellipse_form_factor_z(c, u, v) - ellipse_form_factor(c, u, v).z).abs());
        }
        eprintln!("ellipse F_z, adjugate vs eigenvector: max {worst:e}");
        assert!(worst < 3e-5, "{worst}");
    }

    #[test]
    fn circle_closed_form_matches_the_f64_cone() {
        // The closed form against the independent f64 Jacobi cone, wholly above z = 0, for
        // circles as shading builds them (Disk::circle's axes rotated into a shading frame) and
        // for ellipses 0.8·CIRCLE_TOLERANCE from one: centres from on-axis to next to the rim,
        // sizes over four decades, views down to edge-on. Measured: 1.2e-5 for the closed form
        // and 1.2e-5 for the f32 cone (worst at circles seen nearly edge-on, F ≈ 0.004: the f32
        // inputs' own rounding). Bound: 3e-5. Every such circle must pass `is_circle` (else
        // shading would take the cone; `disk_circles_stay_circles_in_every_frame` measures it).
        let mut rng = crate::rng::Pcg32::new(6, 6);
        let mut g = || 2.0 * rng.next_f32() - 1.0;
        let (mut worst, mut worst_cone, mut tested, mut near) = (0.0_f64, 0.0_f64, 0, 0);
        for i in 0..40_000 {
            let (n, nf, vf) = (Vec3::new(g(), g(), g()), Vec3::new(g(), g(), g()), Vec3::new(g(), g(), g()));
            let (Some(nf), Some(vf)) = (nf.try_normalize(), vf.try_normalize()) else { continue };
            let Ok(disk) = Disk::try_circle(Vec3::ZERO, n, 10f32.powf(2.0 * g())) else { continue };
            if nf.dot(vf).abs() > 0.99 {
                continue;
            }
            let (to_local, _) = shading_frame(nf, (vf - 0.5 * nf.dot(vf) * nf).normalize());
            let (mut u, mut v) = (to_local * disk.axis_u(), to_local * disk.axis_v());
            assert!(is_circle(u, v), "a rotated Disk::circle fails is_circle: {u} {v}");
            if i % 2 == 1 {
                // Stretched and sheared: |u·u − v·v| ≈ 0.8·CIRCLE_TOLERANCE·u·u, |u·v| ≈ 0.2·.
                let d = 0.2 * CIRCLE_TOLERANCE;
                (u, v) = (u * (1.0 + d), v * (1.0 - d) + d * u);
                assert!(is_circle(u, v), "the near-circle must pass the test it stands next to");
            }
            let c = Vec3::new(g(), g(), g() + 1.05) * 10f32.powf(g());
            if !ellipse_above(c, u, v) {
                continue;
            }
            tested += 1;
            near += i % 2;
            let a = f64::from(circle_form_factor_z(c, u, v));
            let b = ellipse_form_factor_f64(c.as_dvec3(), u.as_dvec3(), v.as_dvec3()).z;
            let cone = f64::from(ellipse_form_factor_z(c, u, v));
            worst = worst.max((a - b).abs() / b.max(1e-3));
            worst_cone = worst_cone.max((cone - b).abs() / b.max(1e-3));
        }
        eprintln!(
            "circle vs f64 cone, {tested} cases ({near} near-circles): closed form {worst:e}, f32 cone {worst_cone:e} (max relative)"
        );
        assert!(tested > 5000 && near > 2000, "{tested} {near}");
        assert!(worst < 3e-5, "{worst}");
        // On the axis: R²/(R² + h²).
        for (r, h) in [(1.0_f32, 1.0_f32), (0.01, 2.0), (100.0, 1.0), (0.3, 0.001)] {
            let f = circle_form_factor_z(Vec3::new(0.0, 0.0, h), Vec3::new(r, 0.0, 0.0), Vec3::new(0.0, r, 0.0));
            let exact = r * r / (r * r + h * h);
            assert!((f - exact).abs() < 2e-6 * exact.max(1e-3), "r {r} h {h}: {f} vs {exact}");
        }
    }

    #[test]
    fn circle_section_matches_the_f64_cone_section() {
        // The visible 16-gon of a straddling circle built on its closed-form section (the
        // section `straddling_circle_lambert` integrates exactly), integrated, against the same
        // polygon built on the independent f64 Jacobi
        // section (and the f32 cone's for comparison): circles as shading builds them
        // (Disk::circle's axes rotated into a shading frame) and ellipses 0.8·CIRCLE_TOLERANCE
        // from one; centres anywhere near the disk, next to its rim (down to ~1e-4 radii), over
        // it next to its plane and ~1e-4 radii from its centre; four decades of sizes. Measured
        // (absolute): circles 2.5e-4 for the closed form, 5.4e-5 for the f32 cone, both at a
        // point 7e-5 radii from the rim (the closed form takes ρ − R from the rounded centre:
        // an error of ~ε·R in a distance of 7e-5·R); near-circles 5.3e-4 against 7.7e-5 — the
        // closed form takes them as circles, and seen from a distance d from the rim a rim off
        // the circle by δ·R (δ ≈ 3e-6 here) turns the directions by ~δR/d; over the centre 1.0e-4
        // against the true integral. Bounds: 1e-3, 3e-3 and 2e-3 (the 16-gon's own error next to
        // the rim is up to 8e-4, `straddling_disk_next_to_its_rim`).
        let mut rng = crate::rng::Pcg32::new(8, 8);
        let mut g = || 2.0 * rng.next_f32() - 1.0;
        let (mut worst, mut worst_cone, mut tested, mut centre) = ([0.0_f64; 2], [0.0_f64; 2], [0; 2], 0.0_f64);
        for i in 0..40_000 {
            let (n, nf, vf) = (Vec3::new(g(), g(), g()), Vec3::new(g(), g(), g()), Vec3::new(g(), g(), g()));
            let (Some(nf), Some(vf)) = (nf.try_normalize(), vf.try_normalize()) else { continue };
            let radius = 10f32.powf(2.0 * g());
            let Ok(disk) = Disk::try_circle(Vec3::ZERO, n, radius) else { continue };
            if nf.dot(vf).abs() > 0.99 {
                continue;
            }
            let (to_local, _) = shading_frame(nf, (vf - 0.5 * nf.dot(vf) * nf).normalize());
            let (mut u, mut v) = (to_local * disk.axis_u(), to_local * disk.axis_v());
            let near = i % 2;
            if near == 1 {
                let d = 0.2 * CIRCLE_TOLERANCE;
                (u, v) = (u * (1.0 + d), v * (1.0 - d) + d * u);
                if !is_circle(u, v) {
                    continue; // the frame's rounding took it past the tolerance: shading takes the cone
                }
            }
            let nn = u.cross(v).normalize();
            let ang = std::f32::consts::TAU * (0.5 + 0.5 * g());
            let rim = ang.cos() * u + ang.sin() * v;
            let c = match (i / 2) % 4 {
                0 => radius * Vec3::new(g(), g(), g()) * 2.0,
                1 => -(rim * (1.0 + 0.01 * g())) + radius * 0.01 * g() * nn,
                // Over the disk next to its plane: 1e-4–1e-3 radii (within ~1e-7 radii the side
                // of the plane the point is on is below c·n's f32 rounding: see
                // `straddling_circle_lambert`).
                2 => -(0.9 * g().abs() * rim) + radius * 1e-3 * (0.1 + 0.9 * g().abs()).copysign(g()) * nn,
                // Over the centre at ~1e-4 radii: a circle 1e4 times its distance.
                _ => -(1e-4 * g() * rim) + radius * 1e-4 * (0.5 + 0.5 * g().abs()).copysign(g()) * nn,
            };
            if ellipse_above(c, u, v) || ellipse_above(-c, -u, -v) || !(c.dot(nn).abs() > 0.0) {
                continue; // not straddling, or on the disk's plane
            }
            let (cd, ud, vd) = (c.as_dvec3(), u.as_dvec3(), v.as_dvec3());
            let mut out = [Vec3::ZERO; MAX_VERTICES];
            let (sc, su, sv) = circle_section(c, u, v).unwrap_or((c, u, v));
            let n32 = section_visible_polygon(sc, su, sv, Vec3::Z, &mut out);
            if (i / 2) % 4 == 3 {
                // Over the centre the f64 cone itself fails (S's eigenvalues span 14 decades):
                // against the true integral, a 1024-vertex polygon on the disk's own rim (even in
                // solid angle from there).
                assert_eq!(n32, ELLIPSE_POLYGON_VERTICES, "c {c} u {u} v {v}");
                let exact = before(DMat3::IDENTITY, cd, ud, vd, 1024);
                centre = centre.max((f64::from(form_factor_z(&out[..n32], EdgeMode::Exact)) - exact).abs());
                continue;
            }
            let reference = ellipse_visible_polygon_f64(cd, ud, vd, DVec3::Z, ELLIPSE_POLYGON_VERTICES);
            assert_eq!(n32, reference.len(), "c {c} u {u} v {v}");
            let (cc, cu, cv) = cone_section(c, u, v).unwrap_or((c, u, v));
            let mut cone_out = [Vec3::ZERO; MAX_VERTICES];
            let n_cone = section_visible_polygon(cc, cu, cv, Vec3::Z, &mut cone_out);
            if n32 == 0 {
                continue;
            }
            let exact = outline_integral_f64(DMat3::IDENTITY, &reference);
            let ff = |p: &[Vec3]| (f64::from(form_factor_z(p, EdgeMode::Exact)) - exact).abs();
            tested[near] += 1;
            worst[near] = worst[near].max(ff(&out[..n32]));
            worst_cone[near] = worst_cone[near].max(ff(&cone_out[..n_cone]));
        }
        eprintln!(
            "straddling circles' visible part against the f64 cone section's, {tested:?} cases (circles, near-circles): closed-form section {:.1e} {:.1e}, f32 cone {:.1e} {:.1e}; over the centre against the integral {centre:.1e}",
            worst[0], worst[1], worst_cone[0], worst_cone[1]
        );
        assert!(centre < 2e-3, "{centre}");
        assert!(tested[0] > 5000 && tested[1] > 5000, "{tested:?}");
        assert!(worst[0] < 1e-3 && worst[1] < 3e-3, "{worst:?}");
    }

    #[test]
    fn straddling_circle_lambert_is_exact() {
        // The closed form against independent f64 references: the 1024-gon on the f64 Jacobi
        // section (off by ~3e-7) for circles anywhere near the point and next to their rim; a
        // 2048-gon on the disk's own rim (even in solid angle from there) over the disk 1e-6–1e-4
        // radii from its plane, where the f64 cone loses its precision. Measured (absolute):
        // 5.1e-5 next to the rim (the section takes ρ − R from the rounded centre, ε·R in a
        // distance of ~1e-3·R), ≤ 7.2e-7 elsewhere, against 1.2e-3 and 3.2e-4 for the 16-gon it
        // replaces (2.4e-7 next to the plane). Bound: 2e-4.
        let mut rng = crate::rng::Pcg32::new(3, 3);
        let mut g = || 2.0 * rng.next_f32() - 1.0;
        let (mut worst, mut worst_polygon, mut tested) = ([0.0_f64; 4], [0.0_f64; 4], [0; 4]);
        for i in 0..40_000 {
            let radius = 10f32.powf(g());
            let Ok(disk) = Disk::try_circle(Vec3::ZERO, Vec3::new(g(), g(), g()), radius) else { continue };
            let (u, v) = (disk.axis_u(), disk.axis_v());
            let nn = disk.normal();
            let ang = std::f32::consts::TAU * (0.5 + 0.5 * g());
            let rim = ang.cos() * u + ang.sin() * v;
            let kind = i % 4;
            let near_plane = |scale: f32, g: f32| radius * scale * (0.1 + 0.9 * g.abs()).copysign(g) * nn;
            let c = match kind {
                0 => radius * Vec3::new(g(), g(), g()) * 2.0,
                1 => -(rim * (1.0 + 0.01 * g())) + radius * 0.01 * g() * nn,
                2 => -(0.9 * g().abs() * rim) + near_plane(1e-4, g()),
                _ => -(0.9 * g().abs() * rim) + near_plane(1e-5, g()),
            };
            if ellipse_above(c, u, v) || ellipse_above(-c, -u, -v) || !(c.dot(nn).abs() > 0.0) {
                continue; // not straddling, or on the disk's plane
            }
            let got = straddling_circle_lambert(c, u, v);
            let (cd, ud, vd) = (c.as_dvec3(), u.as_dvec3(), v.as_dvec3());
            let exact = if kind >= 2 {
                outline_integral_f64(DMat3::IDENTITY, &arc_polygon_f64(cd, ud, vd, DVec3::Z, 2048))
            } else {
                shipped(DMat3::IDENTITY, cd, ud, vd, 1024)
            };
            let mut out = [Vec3::ZERO; MAX_VERTICES];
            let n = lobe_visible_part(crate::shade::Lobe::Identity, c, u, v, false, &mut out);
            let polygon = f64::from(form_factor_z(&out[..n], EdgeMode::Exact));
            tested[kind] += 1;
            worst[kind] = worst[kind].max((f64::from(got) - exact).abs());
            worst_polygon[kind] = worst_polygon[kind].max((polygon - exact).abs());
        }
        eprintln!(
            "straddling circles' Lambert integral, closed form (16-gon) against f64, {tested:?} cases (anywhere, next to \
             the rim, 1e-5–1e-4 and 1e-6–1e-5 radii from the plane over the disk): {:.1e} ({:.1e}), {:.1e} ({:.1e}), \
             {:.1e} ({:.1e}), {:.1e} ({:.1e})",
            worst[0],
            worst_polygon[0],
            worst[1],
            worst_polygon[1],
            worst[2],
            worst_polygon[2],
            worst[3],
            worst_polygon[3]
        );
        assert!(tested.iter().all(|&t| t > 2000), "{tested:?}");
        assert!(worst.iter().all(|&w| w < 2e-4), "{worst:?}");
    }

    #[test]
    fn disk_circles_stay_circles_in_every_frame() {
        // Every Disk::circle is a circle to DISK_CIRCLE_TOLERANCE, and any disk that is one
        // (circles and ellipses at the tolerance itself) passes is_circle rotated into random
        // shading frames: a renderer that keys on Disk::is_circle takes the circle's closed
        // forms exactly where shading does. Measured: Disk::circle's own deviation 3.6e-7, the
        // rotation's addition 6e-7.
        let dev = |u: Vec3, v: Vec3| {
            let (uu, vv, uv) = (u.length_squared(), v.length_squared(), u.dot(v));
            ((uu - vv).abs() / uu).max(uv.abs() / uu)
        };
        let mut rng = crate::rng::Pcg32::new(6, 7);
        let mut g = || 2.0 * rng.next_f32() - 1.0;
        let (mut own, mut added, mut tested) = (0.0_f32, 0.0_f32, 0);
        for i in 0..400_000 {
            let (n, nf, vf) = (Vec3::new(g(), g(), g()), Vec3::new(g(), g(), g()), Vec3::new(g(), g(), g()));
            let (Some(nf), Some(vf)) = (nf.try_normalize(), vf.try_normalize()) else { continue };
            let Ok(mut disk) = Disk::try_circle(100.0 * Vec3::new(g(), g(), g()), n, 10f32.powf(3.0 * g())) else {
                continue;
            };
            if nf.dot(vf).abs() > 0.99 {
                continue;
            }
            assert!(disk.is_circle(), "{disk:?}");
            own = own.max(dev(disk.axis_u(), disk.axis_v()));
            if i % 2 == 1 {
                // Stretched to the tolerance: |u·u − v·v| ≈ DISK_CIRCLE_TOLERANCE·u·u.
                let d = 0.25 * DISK_CIRCLE_TOLERANCE;
                disk = Disk::new(disk.center(), disk.axis_u() * (1.0 + d), disk.axis_v() * (1.0 - d));
                if !disk.is_circle() {
                    continue;
                }
            }
            let (to_local, _) = shading_frame(nf, (vf - 0.5 * nf.dot(vf) * nf).normalize());
            let (u, v) = (to_local * disk.axis_u(), to_local * disk.axis_v());
            assert!(is_circle(u, v), "{disk:?} fails is_circle in a frame: {u} {v}");
            added = added.max(dev(u, v) - dev(disk.axis_u(), disk.axis_v()));
            tested += 1;
        }
        eprintln!("Disk::circle deviation {own:e}, a frame's addition {added:e}");
        assert!(tested > 50_000, "{tested}");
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
        // Measured 3.8e-5 (1.3e-4 while the cone scaled its inputs by a rounded 1/|c| instead of
        // `unit_scale`'s exact power of two), at ellipses much larger than their distance with
        // nearly parallel axes (|u × v| down to 1e-3·|u||v|), where S's eigenvalues span several
        // decades and f32 rounding moves the cone's axis by that much; typical cases agree to
        // ~1e-6.
        assert!(worst < 1e-4, "{worst}");
    }
}
