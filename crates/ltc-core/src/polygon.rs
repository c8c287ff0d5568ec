//! Planar polygons with a fixed maximum vertex count and horizon clipping.
//!
//! Twin: `ltc_clip_to_horizon` in `crates/ltc-render/shaders/ltc.wgsl`.

use crate::error::LtcError;
use glam::{DVec3, Vec3};

/// Largest number of input vertices a [`Polygon`] accepts.
pub const MAX_VERTICES: usize = 16;

/// Capacity of a [`ClippedPolygon`]. Clipping a closed n-vertex chain against a plane keeps the
/// `n - k` vertices above it and adds one vertex per crossing edge; with `k ≥ 1` vertices below
/// there are at most `2·min(k, n - k)` crossings, so the output has at most `n + k ≤ 3n/2`
/// vertices. Shading clips twice — at the surface's horizon, then at the cosine's horizon after
/// the LTC transform — so the capacity is `(3/2)²·16 = 36`; the first clip's output (≤ 24,
/// [`MAX_ONCE_CLIPPED_VERTICES`]) is the largest input [`clip_to_horizon`] accepts.
pub const MAX_CLIPPED_VERTICES: usize = MAX_VERTICES * 9 / 4;

/// Largest output of one clip of a [`Polygon`]: `3/2 · 16 = 24`.
pub const MAX_ONCE_CLIPPED_VERTICES: usize = MAX_VERTICES * 3 / 2;

/// A planar polygon light shape: 3..=[`MAX_VERTICES`] vertices, stored inline (no heap).
///
/// Winding: counter-clockwise when seen from the front, the side a one-sided light emits to
/// (the glTF front-face rule). The front normal is therefore the right-hand-rule normal
/// [`Polygon::normal`]. Simple (non-self-intersecting) polygons, convex or concave, are supported;
/// collinear and repeated vertices are allowed.
///
/// With the `serde` feature it (de)serializes as `{ "vertices": [[x, y, z], …] }`, and
/// deserializing validates through [`Polygon::try_new`] (see `polygon_serde.rs`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(try_from = "crate::polygon_serde::PolygonRepr", into = "crate::polygon_serde::PolygonRepr")
)]
pub struct Polygon {
    vertices: [Vec3; MAX_VERTICES],
    len: usize,
    // The unit area vector, computed once (shading needs it per point, and Newell's sum was ~9% of
    // a `shade` call), in f64 and rounded: each component is within an ulp of the exact normal of
    // the f32 vertices, which is what the facing test's error bound relies on.
    normal: Vec3,
}

impl Polygon {
    /// Validates and copies `vertices`.
    ///
    /// # Errors
    /// [`LtcError::VertexCount`], [`LtcError::NonFinite`], [`LtcError::Degenerate`] (zero area
    /// relative to the extent) or [`LtcError::NonPlanar`] (a vertex more than 1e-3 of the extent
    /// off the plane).
    pub fn try_new(vertices: &[Vec3]) -> Result<Self, LtcError> {
        let n = vertices.len();
        if !(3..=MAX_VERTICES).contains(&n) {
            return Err(LtcError::VertexCount { got: n, max: MAX_VERTICES });
        }
        if vertices.iter().any(|v| !v.is_finite()) {
            return Err(LtcError::NonFinite { what: "polygon vertex" });
        }
        let mut buf = [Vec3::ZERO; MAX_VERTICES];
        buf[..n].copy_from_slice(vertices);
        let mut poly = Self { vertices: buf, len: n, normal: Vec3::ZERO };
        let centroid = poly.centroid();
        let extent = vertices.iter().map(|v| (*v - centroid).length()).fold(0.0, f32::max);
        let area_vec = poly.area_vector();
        let area = area_vec.length();
        // Relative test: an area below ~f32 rounding of extent² is no area at all.
        if !(area > 1e-6 * extent * extent) {
            return Err(LtcError::Degenerate { area });
        }
        let normal = area_vec / area;
        let distance = vertices.iter().map(|v| (*v - centroid).dot(normal).abs()).fold(0.0, f32::max);
        if distance > 1e-3 * extent {
            return Err(LtcError::NonPlanar { distance, extent });
        }
        poly.normal = exact_normal(poly.vertices());
        Ok(poly)
    }

    /// Like [`Polygon::try_new`], for input known to be valid.
    ///
    /// # Panics
    /// If `vertices` is not a valid polygon (see [`Polygon::try_new`]).
    #[must_use]
    pub fn new(vertices: &[Vec3]) -> Self {
        match Self::try_new(vertices) {
            Ok(p) => p,
            Err(e) => panic!("invalid polygon: {e}"),
        }
    }

    /// A rectangle centred at `center` spanning `center ± half_x ± half_y`, front = `half_x × half_y`.
    ///
    /// # Panics
    /// If the axes are parallel, zero or not finite.
    #[must_use]
    pub fn rectangle(center: Vec3, half_x: Vec3, half_y: Vec3) -> Self {
        Self::new(&[
            center - half_x - half_y,
            center + half_x - half_y,
            center + half_x + half_y,
            center - half_x + half_y,
        ])
    }

    /// A regular n-gon of circumradius `radius` in the plane spanned by `axis_x`, `axis_y` (unit,
    /// orthogonal), front = `axis_x × axis_y`.
    ///
    /// # Panics
    /// If `n` is outside 3..=[`MAX_VERTICES`] or the input is degenerate (see
    /// [`Polygon::try_regular`]).
    #[must_use]
    pub fn regular(center: Vec3, axis_x: Vec3, axis_y: Vec3, radius: f32, n: usize) -> Self {
        match Self::try_regular(center, axis_x, axis_y, radius, n) {
            Ok(p) => p,
            Err(e) => panic!("invalid regular polygon: {e}"),
        }
    }

    /// [`Polygon::regular`] with validation.
    ///
    /// # Errors
    /// [`LtcError::VertexCount`] for `n` outside 3..=[`MAX_VERTICES`] (17 used to give a 16-gon
    /// with one side missing), otherwise those of [`Polygon::try_new`] (a zero radius or
    /// parallel axes are degenerate).
    pub fn try_regular(center: Vec3, axis_x: Vec3, axis_y: Vec3, radius: f32, n: usize) -> Result<Self, LtcError> {
        if !(3..=MAX_VERTICES).contains(&n) {
            return Err(LtcError::VertexCount { got: n, max: MAX_VERTICES });
        }
        let mut v = [Vec3::ZERO; MAX_VERTICES];
        for (i, vi) in v.iter_mut().enumerate().take(n) {
            let phi = std::f32::consts::TAU * i as f32 / n as f32;
            *vi = center + radius * (phi.cos() * axis_x + phi.sin() * axis_y);
        }
        Self::try_new(&v[..n])
    }

    /// The vertices, in order.
    #[inline]
    #[must_use]
    pub fn vertices(&self) -> &[Vec3] {
        &self.vertices[..self.len]
    }

    /// Number of vertices.
    #[inline]
    #[must_use]
    #[allow(clippy::len_without_is_empty)] // a valid polygon is never empty
    pub fn len(&self) -> usize {
        self.len
    }

    /// Mean of the vertices.
    #[must_use]
    pub fn centroid(&self) -> Vec3 {
        self.vertices().iter().copied().sum::<Vec3>() / self.len as f32
    }

    /// Newell's area vector: direction = front normal, length = area.
    #[must_use]
    pub fn area_vector(&self) -> Vec3 {
        let c = self.centroid();
        let v = self.vertices();
        let mut sum = Vec3::ZERO;
        for i in 0..v.len() {
            sum += (v[i] - c).cross(v[(i + 1) % v.len()] - c);
        }
        0.5 * sum
    }

    /// Unit front normal (right-hand rule): the direction of [`Polygon::area_vector`], computed at
    /// construction in f64 and rounded, so each component is within one ulp of the exact normal
    /// of the (f32) vertices: exactly axis-aligned for a light in an axis-aligned plane.
    #[inline]
    #[must_use]
    pub fn normal(&self) -> Vec3 {
        self.normal
    }

    /// Area.
    #[must_use]
    pub fn area(&self) -> f32 {
        self.area_vector().length()
    }

    /// Convex: counter-clockwise about the front normal at every corner, up to rounding
    /// (`(e_i × e_{i+1})·n ≥ −1e-6·extent²`). A convex light stays convex under any linear map and
    /// crosses a plane at most twice, which is what the fixed-size segment clipping of the batch
    /// kernel and of the GPU's convex-quad path rely on. Triangles are always convex.
    #[must_use]
    pub fn is_convex(&self) -> bool {
        let v = self.vertices();
        let n = v.len();
        let c = self.centroid();
        let extent = v.iter().map(|p| (*p - c).length()).fold(0.0, f32::max);
        (0..n).all(|i| {
            let e0 = v[(i + 1) % n] - v[i];
            let e1 = v[(i + 2) % n] - v[(i + 1) % n];
            e0.cross(e1).dot(self.normal) >= -1e-6 * extent * extent
        })
    }

    /// The same polygon with the opposite winding (front and back swapped).
    #[must_use]
    pub fn reversed(&self) -> Self {
        let mut p = *self;
        p.vertices[..p.len].reverse();
        // Reversing the winding negates the area vector exactly.
        p.normal = -p.normal;
        p
    }

    /// Vertices in f64.
    #[must_use]
    pub fn vertices_f64(&self) -> Vec<DVec3> {
        self.vertices().iter().map(|v| v.as_dvec3()).collect()
    }
}

/// The unit normal of Newell's area vector of `v`, in f64 (products of f32 differences are exact in
/// f64, so the sum is accurate to ~1e-16 of its terms) and rounded to f32 once.
fn exact_normal(v: &[Vec3]) -> Vec3 {
    let c = v.iter().map(|p| p.as_dvec3()).sum::<DVec3>() / v.len() as f64;
    let mut sum = DVec3::ZERO;
    for i in 0..v.len() {
        sum += (v[i].as_dvec3() - c).cross(v[(i + 1) % v.len()].as_dvec3() - c);
    }
    sum.normalize().as_vec3()
}

/// The result of [`clip_to_horizon`]: up to [`MAX_CLIPPED_VERTICES`] vertices, all with `z ≥ 0`.
#[derive(Clone, Copy, Debug)]
pub struct ClippedPolygon {
    vertices: [Vec3; MAX_CLIPPED_VERTICES],
    len: usize,
}

impl ClippedPolygon {
    /// The vertices; empty or fewer than 3 when nothing is above the horizon.
    #[inline]
    #[must_use]
    pub fn vertices(&self) -> &[Vec3] {
        &self.vertices[..self.len]
    }

    /// Number of vertices.
    #[inline]
    #[must_use]
    pub fn len(&self) -> usize {
        self.len
    }

    /// No area left above the horizon.
    #[inline]
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len < 3
    }
}

/// Clips a polygon (any vertex count up to [`MAX_ONCE_CLIPPED_VERTICES`]) against the half-space `z > 0`
/// (Sutherland–Hodgman, one plane). Vertices exactly at `z = 0` count as below; an edge that
/// starts on the plane emits that vertex as its crossing point, so the result is closed.
///
/// Twin: `ltc_clip_to_horizon` (WGSL).
#[must_use]
pub fn clip_to_horizon(input: &[Vec3]) -> ClippedPolygon {
    debug_assert!(input.len() <= MAX_ONCE_CLIPPED_VERTICES);
    let mut out = ClippedPolygon { vertices: [Vec3::ZERO; MAX_CLIPPED_VERTICES], len: 0 };
    out.len = clip_to_horizon_into(input, &mut out.vertices);
    out
}

/// [`clip_to_horizon`] into a caller's buffer of capacity `C`, returning the output's length:
/// the fixed-size form the shading kernels use per light class (a triangle needs `C = 4` for one
/// clip, a quad 6; see [`MAX_CLIPPED_VERTICES`] for the bound `n + k ≤ 3n/2`). Same operations,
/// same output as [`clip_to_horizon`].
///
/// # Panics
/// If the output does not fit in `C` (an input longer than `2C/3`).
#[inline]
pub fn clip_to_horizon_into<const C: usize>(input: &[Vec3], out: &mut [Vec3; C]) -> usize {
    let n = input.len();
    let mut len = 0;
    for i in 0..n {
        let a = input[i];
        let b = input[if i + 1 == n { 0 } else { i + 1 }];
        let a_in = a.z > 0.0;
        let b_in = b.z > 0.0;
        if a_in {
            out[len] = a;
            len += 1;
        }
        if a_in != b_in {
            // a.z and b.z have opposite signs (or one is 0), so a.z - b.z != 0 and both weights
            // are in [0, 1], each accurate to 2 ulps. The convex combination, not `a + t(b − a)`:
            // with |b| ≪ |a| (a vertex near the shading point) t rounds to 1, `b − a` loses b, and
            // the crossing collapsed to the origin (a 5% error for a vertex 1e-7 from the point).
            let d = a.z - b.z;
            let mut p = (-b.z / d) * a + (a.z / d) * b;
            p.z = 0.0;
            out[len] = p;
            len += 1;
        }
    }
    len
}

/// f64 twin of [`clip_to_horizon`] for the reference path (heap-allocated; not for hot loops).
#[must_use]
pub fn clip_to_horizon_f64(input: &[DVec3]) -> Vec<DVec3> {
    let n = input.len();
    let mut out = Vec::with_capacity(n + n / 2 + 1);
    for i in 0..n {
        let a = input[i];
        let b = input[(i + 1) % n];
        let a_in = a.z > 0.0;
        let b_in = b.z > 0.0;
        if a_in {
            out.push(a);
        }
        if a_in != b_in {
            // As in `clip_to_horizon`: the convex combination stays accurate near a short vertex.
            let d = a.z - b.z;
            let mut p = (-b.z / d) * a + (a.z / d) * b;
            p.z = 0.0;
            out.push(p);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_input() {
        assert!(matches!(Polygon::try_new(&[Vec3::ZERO, Vec3::X]), Err(LtcError::VertexCount { .. })));
        assert!(matches!(
            Polygon::try_new(&[Vec3::ZERO, Vec3::X, Vec3::new(f32::NAN, 0.0, 0.0)]),
            Err(LtcError::NonFinite { .. })
        ));
        assert!(matches!(Polygon::try_new(&[Vec3::ZERO, Vec3::X, 2.0 * Vec3::X]), Err(LtcError::Degenerate { .. })));
        assert!(matches!(
            Polygon::try_new(&[Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::new(0.0, 1.0, 0.5)]),
            Err(LtcError::NonPlanar { .. })
        ));
        assert!(matches!(Polygon::try_new(&[Vec3::ZERO; 17]), Err(LtcError::VertexCount { .. })));
    }

    #[test]
    fn regular_rejects_vertex_counts_outside_the_range() {
        for n in [0, 1, 2, 17, 100] {
            assert!(
                matches!(Polygon::try_regular(Vec3::ZERO, Vec3::X, Vec3::Y, 1.0, n), Err(LtcError::VertexCount { .. })),
                "{n}"
            );
            let r = std::panic::catch_unwind(|| Polygon::regular(Vec3::ZERO, Vec3::X, Vec3::Y, 1.0, n));
            assert!(r.is_err(), "regular({n}) must panic as documented, not return a different polygon");
        }
        assert_eq!(Polygon::try_regular(Vec3::ZERO, Vec3::X, Vec3::Y, 1.0, 16).unwrap().len(), 16);
        assert!(matches!(Polygon::try_regular(Vec3::ZERO, Vec3::X, Vec3::Y, 0.0, 5), Err(LtcError::Degenerate { .. })));
    }

    #[test]
    fn convexity() {
        assert!(Polygon::rectangle(Vec3::ZERO, Vec3::X, Vec3::Y).is_convex());
        assert!(Polygon::regular(Vec3::ZERO, Vec3::X, Vec3::Y, 1.0, 7).is_convex());
        assert!(Polygon::new(&[Vec3::ZERO, Vec3::X, Vec3::Y]).is_convex());
        // A dart: the third vertex pushed inside.
        let dart = [Vec3::ZERO, Vec3::new(2.0, 0.0, 0.0), Vec3::new(0.5, 0.5, 0.0), Vec3::new(0.0, 2.0, 0.0)];
        assert!(!Polygon::new(&dart).is_convex());
        assert!(Polygon::rectangle(Vec3::ZERO, Vec3::X, Vec3::Y).reversed().is_convex());
    }

    #[test]
    fn normal_follows_ccw_winding() {
        let p = Polygon::rectangle(Vec3::ZERO, Vec3::X, Vec3::Y);
        assert!((p.normal() - Vec3::Z).length() < 1e-6);
        assert!((p.area() - 4.0).abs() < 1e-5);
        assert!((p.reversed().normal() + Vec3::Z).length() < 1e-6);
    }

    #[test]
    fn clipping_counts() {
        // A square straddling the horizon: 2 above, 2 below → 2 + 2 crossings = 4.
        let sq = [
            Vec3::new(-1.0, 1.0, -1.0),
            Vec3::new(1.0, 1.0, -1.0),
            Vec3::new(1.0, 1.0, 1.0),
            Vec3::new(-1.0, 1.0, 1.0),
        ];
        let c = clip_to_horizon(&sq);
        assert_eq!(c.len(), 4);
        assert!(c.vertices().iter().all(|v| v.z >= 0.0));
        // One vertex below → 5 vertices (the reference shaders' worst case).
        let sq1 =
            [Vec3::new(-1.0, 1.0, 0.5), Vec3::new(1.0, 1.0, -0.5), Vec3::new(1.0, 1.0, 1.0), Vec3::new(-1.0, 1.0, 1.0)];
        assert_eq!(clip_to_horizon(&sq1).len(), 5);
        // Everything below → empty.
        let below: Vec<Vec3> = sq.iter().map(|v| Vec3::new(v.x, v.y, -2.0)).collect();
        assert!(clip_to_horizon(&below).is_empty());
    }

    #[test]
    fn concave_worst_case_fits() {
        // A comb: 8 teeth alternate above/below → 8 above, 8 below, 16 crossings → 24 vertices.
        let mut v = Vec::new();
        for i in 0..MAX_VERTICES {
            let z = if i % 2 == 0 { 1.0 } else { -1.0 };
            v.push(Vec3::new(i as f32, 1.0, z));
        }
        let c = clip_to_horizon(&v);
        assert!(c.len() <= MAX_CLIPPED_VERTICES);
        assert_eq!(c.len(), clip_to_horizon_f64(&v.iter().map(|x| x.as_dvec3()).collect::<Vec<_>>()).len());
    }
}
