//! # ltc-core
//!
//! Real-time polygonal-light shading with **Linearly Transformed Cosines** (Heitz, Dupuy, Hill,
//! Neubelt, SIGGRAPH 2016), and everything needed to trust it: an f64 reference and an independent
//! Monte Carlo ground truth.
//!
//! ## Conventions (stated once, used everywhere)
//! * **Handedness**: right-handed. The local shading frame is `(T1, T2, N)`: `N` = unit normal,
//!   `T1` = the view vector projected on the tangent plane, `T2 = N × T1`. The view lies in the
//!   `T1–N` plane with a non-negative `T1` component; every table is indexed in this frame.
//! * **Directions** point away from the surface (`ωo` to the eye, `ωi` to the light); all unit.
//! * **Winding**: a polygon light emits from its *front*, the side from which its vertices run
//!   counter-clockwise (the glTF front-face rule); [`Polygon::normal`] is the front normal.
//!   A one-sided light contributes nothing to points behind it or on its plane.
//! * **Angles** in radians; **roughness** is perceptual, `r = √α` with GGX `α`.
//! * **Units**: a light's radiance is linear RGB radiance; [`shade()`] returns outgoing radiance in
//!   the same unit. Form factors and LTC integrals are dimensionless (the integral of a
//!   normalized distribution, in [0, 1]).
//! * Polygons have 3..=[`MAX_VERTICES`] vertices (16), are planar and simple (convex or concave),
//!   and live inline: the hot path allocates nothing.
//!
//! ## Example
//! A 1 m² light 1 m above a rough dielectric floor, seen at 45°:
//! ```
//! use glam::Vec3;
//! use ltc_core::{LtcTable, Material, Polygon, PolygonLight, ShadeOptions, ShadingPoint, Tables, TableBrdf, shade};
//!
//! // Vertices counter-clockwise seen from below: the light faces down, towards the floor.
//! let light = PolygonLight {
//!     polygon: Polygon::rectangle(Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.5, 0.0, 0.0), Vec3::new(0.0, 0.0, 0.5)),
//!     radiance: Vec3::splat(10.0),
//!     two_sided: false,
//! };
//! let point = ShadingPoint { position: Vec3::ZERO, normal: Vec3::Y, view: Vec3::new(0.0, 1.0, 1.0).normalize() };
//! // A table whose cells are all the identity LTC: the diffuse (Lambert) case, exactly.
//! let table = LtcTable::identity(TableBrdf::Ggx, 8);
//! let out = shade(&point, &light, &Material::default(), Tables { ggx: &table, diffuse: None }, ShadeOptions::default());
//! // Lambert: radiance × albedo × form factor; the form factor of this square is ≈ 0.2395.
//! assert!((out.diffuse.x - 10.0 * 0.8 * 0.2395).abs() < 1e-2);
//! assert!(out.total().is_finite());
//! ```
//!
//! ## Map
//! * [`ltc`]: the distribution (eval, sample, integrate), f32 [`Ltc`] and f64 [`LtcF64`].
//! * [`polygon`]: [`Polygon`], [`clip_to_horizon`].
//! * [`edge`]: edge integrals (polynomial — the default —, libm atan2, fast fit), vector form
//!   factor, horizon-clipped sphere.
//! * `batch`: 8 points × one convex quad in SIMD lanes.
//! * `testing` (feature `testing`): the CPU bench scene and the paper's algorithm as the
//!   benchmarks' baseline.
//! * [`brdf`]: GGX (height-correlated Smith), Lambert, Disney diffuse, Schlick Fresnel.
//! * [`ground_truth`]: MIS Monte Carlo over a polygon, exact Lambert form factor.
//! * [`table`]: [`LtcTable`], bilinear lookup, versioned bytes.
//! * [`shade`](mod@shade): one light at one point.
//! * [`shadow`]: area-light shadows by the ratio estimator (Heitz, Hill & McGuire 2018),
//!   [`shade_shadowed`].
//! * [`shapes`]: disk (ellipse), sphere, line and tube lights (Heitz & Hill 2017), [`shade_shape`].
//! * [`numerics`], [`rng`]: helpers.

#![warn(missing_docs)]
// `!(x > 0.0)` is deliberate throughout: unlike `x <= 0.0` it is also true for NaN, so a NaN is
// rejected (or mapped to 0) instead of flowing on.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod batch;
pub mod brdf;
pub mod defaults;
pub mod edge;
pub mod error;
pub mod ground_truth;
pub mod ltc;
pub mod numerics;
pub mod polygon;
#[cfg(feature = "serde")]
mod polygon_serde;
pub mod rng;
pub mod shade;
pub mod shadow;
pub mod shapes;
pub mod table;
#[cfg(feature = "testing")]
pub mod testing;
pub mod texture;

pub use edge::{EdgeMode, form_factor_vector, sphere_form_factor};
pub use error::{LtcError, ShapeError, TableError};
pub use ltc::{Ltc, LtcF64};
pub use polygon::{
    ClippedPolygon, MAX_CLIPPED_VERTICES, MAX_ONCE_CLIPPED_VERTICES, MAX_VERTICES, Polygon, clip_to_horizon,
};
pub use shade::{HorizonMode, Material, PolygonLight, ShadeOptions, Shaded, ShadingPoint, Tables, shade, try_shade};
pub use shadow::{
    ShadowRatio, ShadowSampling, ShadowSums, shade_shadowed, shade_shape_shadowed, shadow_ratio, shadow_sums,
    shape_shadow_sums,
};
pub use shapes::{Disk, Line, Shape, ShapeLight, Sphere, Tube, shade_shape, try_shade_shape};
pub use table::{LtcTable, TableBrdf};
