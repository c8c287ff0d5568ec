//! Shading one polygon light at one point: specular (GGX LTC + Fresnel) and diffuse.
//!
//! Twin: `ltc_shade_light` in `ltc.wgsl`.

use crate::edge::{
    EdgeMode, form_factor_vector, form_factor_vector_pair, form_factor_z, form_factor_z_pair, sphere_form_factor,
};
use crate::error::LtcError;
use crate::ltc::Ltc;
use crate::polygon::{MAX_CLIPPED_VERTICES, MAX_ONCE_CLIPPED_VERTICES, MAX_VERTICES, Polygon, clip_to_horizon_into};
use crate::table::LtcTable;
use glam::{Mat3, Vec3};

/// How the part of a light below the surface's horizon is removed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum HorizonMode {
    /// Exact Sutherland–Hodgman clipping of the transformed polygon.
    #[default]
    Clip,
    /// No clipping: the analytic horizon-clipped sphere with the polygon's vector form factor.
    Sphere,
    /// As [`HorizonMode::Sphere`], through the table's sphere channel (what shaders do).
    SphereTable,
}

/// Options of [`shade`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ShadeOptions {
    /// Horizon handling.
    pub horizon: HorizonMode,
    /// Edge integral.
    pub edge: EdgeMode,
}

/// A polygonal area light of constant radiance.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PolygonLight {
    /// Shape, world space; emits from its front face (CCW seen from the front).
    pub polygon: Polygon,
    /// Emitted radiance, linear RGB (W·sr⁻¹·m⁻² per channel, or any consistent unit).
    pub radiance: Vec3,
    /// Emits from both faces.
    pub two_sided: bool,
}

/// Metallic-roughness material (glTF 2.0 core).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Material {
    /// Linear base colour.
    pub base_color: Vec3,
    /// 0 = dielectric, 1 = metal.
    pub metallic: f32,
    /// Perceptual roughness `√α` in [0, 1].
    pub roughness: f32,
    /// Dielectric reflectance at normal incidence (0.04 for IOR 1.5).
    pub dielectric_f0: f32,
}

impl Default for Material {
    fn default() -> Self {
        Self { base_color: Vec3::splat(0.8), metallic: 0.0, roughness: 0.5, dielectric_f0: 0.04 }
    }
}

impl Material {
    /// `F0`: mix of the dielectric F0 and the base colour by metallic.
    #[must_use]
    pub fn f0(&self) -> Vec3 {
        Vec3::splat(self.dielectric_f0).lerp(self.base_color, self.metallic)
    }
    /// Diffuse albedo: base colour × (1 − metallic).
    #[must_use]
    pub fn diffuse_color(&self) -> Vec3 {
        self.base_color * (1.0 - self.metallic)
    }
}

/// A point to shade: position, unit normal, unit direction towards the viewer (world space).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadingPoint {
    /// World position.
    pub position: Vec3,
    /// Unit shading normal.
    pub normal: Vec3,
    /// Unit vector from the point towards the eye.
    pub view: Vec3,
}

/// The tables shading needs: GGX always; a diffuse table for Disney diffuse (`None` = Lambert).
#[derive(Clone, Copy, Debug)]
pub struct Tables<'a> {
    /// The GGX table.
    pub ggx: &'a LtcTable,
    /// Disney diffuse table, or Lambert when `None`.
    pub diffuse: Option<&'a LtcTable>,
}

/// Outgoing radiance from one light, split into its parts.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Shaded {
    /// Specular reflection.
    pub specular: Vec3,
    /// Diffuse reflection.
    pub diffuse: Vec3,
}

impl Shaded {
    /// Specular + diffuse.
    #[must_use]
    pub fn total(&self) -> Vec3 {
        self.specular + self.diffuse
    }
}

/// The local shading frame `(T1, T2, N)` as the rows of a matrix mapping world → local: `T1` is
/// the view projected on the tangent plane (any tangent when the view is along the normal).
///
/// Twin: `ltc_shading_frame`.
#[inline]
#[must_use]
pub fn shading_frame(n: Vec3, v: Vec3) -> (Mat3, f32) {
    let cos_theta = n.dot(v);
    let t = v - n * cos_theta;
    // Second Gram–Schmidt pass: for a view near the normal, `t` is a small difference of O(1)
    // vectors and keeps a component ~u/|t| along `n` (a view 2e-6 rad off the normal sheared the
    // frame enough to change a Lambert form factor by 7%); removing it again leaves ~u·|t|.
    let t = t - n * n.dot(t);
    let len2 = t.length_squared();
    // Below ~1e-12 the projection is rounding noise: the view is along the normal and, the
    // BRDF being isotropic, any tangent is right.
    let t1 = if len2 > 1e-12 { t / len2.sqrt() } else { crate::numerics::orthonormal_basis(n).0 };
    let t2 = n.cross(t1);
    (Mat3::from_cols(t1, t2, n).transpose(), cos_theta.clamp(0.0, 1.0))
}

/// Geometry of a light relative to a point, in the local frame, with its facing.
#[derive(Clone, Copy, Debug)]
pub struct LocalPolygon {
    /// Vertices relative to the point, local frame.
    pub vertices: [Vec3; MAX_VERTICES],
    /// Vertex count.
    pub len: usize,
    /// +1 if the point is in front of the light, −1 behind, 0 on its plane.
    pub facing: f32,
}

impl LocalPolygon {
    /// Transforms `light` into the frame `to_local` centred at `position`.
    #[must_use]
    pub fn new(polygon: &Polygon, position: Vec3, to_local: Mat3) -> Self {
        let mut vertices = [Vec3::ZERO; MAX_VERTICES];
        let facing = local_vertices(polygon, position, to_local, &mut vertices);
        Self { vertices, len: polygon.len(), facing }
    }

    /// The vertices.
    #[must_use]
    pub fn vertices(&self) -> &[Vec3] {
        &self.vertices[..self.len]
    }
}

/// Writes the vertices of `polygon` relative to `position` in the frame `to_local` into `out`
/// (capacity `C ≥ polygon.len()`) and returns the facing of [`LocalPolygon`]: +1 in front, −1
/// behind, 0 on the plane. The body of [`LocalPolygon::new`], sized per light class.
#[inline(always)]
fn local_vertices<const C: usize>(polygon: &Polygon, position: Vec3, to_local: Mat3, out: &mut [Vec3; C]) -> f32 {
    let src = polygon.vertices();
    let mut nearest = Vec3::ZERO;
    let mut best = f32::INFINITY;
    for (i, v) in src.iter().enumerate() {
        let rel = *v - position;
        let d = rel.length_squared();
        if d < best {
            best = d;
            nearest = rel;
        }
        out[i] = to_local * rel;
    }
    facing_from_nearest(polygon.normal(), nearest)
}

/// The side of the light's plane the point is on, from the offset `nearest` of the light's
/// nearest vertex (the plane through it is the most accurate one near the point): +1 in front,
/// −1 behind, 0 where `side = −n·nearest` is within its own error bound. That bound is
/// `3ε·Σ|n_i·nearest_i|`: the rounding of `nearest` (u per component), of the dot product (≤ 3u
/// relative to the sum of |terms|) and of the stored normal (u per component, see
/// [`Polygon::normal`]) add up to `5u·Σ|n_i·nearest_i| ≤ 3ε·Σ|n_i·nearest_i|`. It is relative to
/// the terms, not to the vertex's distance: a light in an axis-aligned plane has exact normal
/// components 0, so its side is resolved at any height (a 4-ulp-of-the-distance test blacked out
/// a light of half-size 10 at 1e-6, where the exact answer is ≈ 1).
///
/// Twin: the facing test of `ltc_local_polygon` (WGSL).
#[inline(always)]
pub(crate) fn facing_from_nearest(normal: Vec3, nearest: Vec3) -> f32 {
    let side = -normal.dot(nearest);
    let terms = normal.abs().dot(nearest.abs());
    if side.abs() <= 3.0 * f32::EPSILON * terms { 0.0 } else { side.signum() }
}

/// `M⁻¹` as a table stores it, packed `(m00, m20, m02, m22)` with rows `[[m00, 0, m02], [0, 1, 0],
/// [m20, 0, m22]]` ([`Ltc::inverse_from_packed`]), or the identity (Lambert). Applying it costs 4
/// multiplies and gives the same values as the `Mat3` product (up to the sign of zeros); shading
/// never needs `M` itself, so no inverse is computed.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Lobe {
    Identity,
    Packed([f32; 4]),
}

impl Lobe {
    /// From a table's packed `M⁻¹`, with [`specular_ltc`]'s fallback to the identity for a
    /// singular or non-finite matrix (`Ltc::try_from_inverse`'s test on the same determinant).
    #[inline(always)]
    pub(crate) fn from_packed(p: [f32; 4]) -> Self {
        let det = p[0] * p[3] - p[1] * p[2];
        if p.iter().all(|x| x.is_finite()) && det.abs() > 1e-20 { Self::Packed(p) } else { Self::Identity }
    }

    #[inline(always)]
    fn apply(self, v: Vec3) -> Vec3 {
        match self {
            Self::Identity => v,
            Self::Packed(p) => Vec3::new(p[0] * v.x + p[2] * v.z, v.y, p[1] * v.x + p[3] * v.z),
        }
    }
}

/// A general `M⁻¹` (the public [`integrate_light`] takes any [`Ltc`]).
#[derive(Clone, Copy, Debug)]
pub(crate) struct LobeMat(pub(crate) Mat3);

/// What the per-class kernels need of an LTC: `M⁻¹ v` and whether it is the identity.
pub(crate) trait InvM: Copy {
    fn apply(self, v: Vec3) -> Vec3;
    fn is_identity(self) -> bool;
}

impl InvM for Lobe {
    #[inline(always)]
    fn apply(self, v: Vec3) -> Vec3 {
        Lobe::apply(self, v)
    }
    #[inline(always)]
    fn is_identity(self) -> bool {
        matches!(self, Self::Identity)
    }
}

impl InvM for LobeMat {
    #[inline(always)]
    fn apply(self, v: Vec3) -> Vec3 {
        self.0 * v
    }
    #[inline(always)]
    fn is_identity(self) -> bool {
        self.0 == Mat3::IDENTITY
    }
}

/// Clips `v` at `z > 0` into `buf` unless every vertex is already above, when the clip would
/// copy it unchanged: the common case of a light well above the horizon costs one compare per
/// vertex.
#[inline(always)]
fn clip_if_needed<'a, const C: usize>(v: &'a [Vec3], buf: &'a mut [Vec3; C]) -> &'a [Vec3] {
    if v.iter().all(|p| p.z > 0.0) {
        v
    } else {
        let k = clip_to_horizon_into(v, buf);
        &buf[..k]
    }
}

/// `f` of `v` clipped at `z > 0` (into a buffer of capacity `C`), or of `v` itself when every
/// vertex is above, without touching a buffer: the continuation form of [`clip_if_needed`].
#[inline(always)]
fn with_clipped<const C: usize, R>(v: &[Vec3], f: impl FnOnce(&[Vec3]) -> R) -> R {
    if v.iter().all(|p| p.z > 0.0) {
        f(v)
    } else {
        let mut buf = [Vec3::ZERO; C];
        let k = clip_to_horizon_into(v, &mut buf);
        f(&buf[..k])
    }
}

/// `M⁻¹ v` into `t` (capacity `C ≥ v.len()`).
#[inline(always)]
fn transform<'a, const C: usize>(inv: impl InvM, v: &[Vec3], t: &'a mut [Vec3; C]) -> &'a [Vec3] {
    for (ti, vi) in t.iter_mut().zip(v) {
        *ti = inv.apply(*vi);
    }
    &t[..v.len()]
}

/// The signed LTC integral of a polygon already clipped at the surface's horizon (`above`, at
/// most `C2·2/3` vertices): transform by `M⁻¹`, clip at the cosine's horizon where some vertex
/// went below, integrate. The identity skips both: a clip's output re-clipped is itself (its
/// `z = 0` vertices come in exit/entry pairs that a second clip re-emits exactly).
#[inline(always)]
fn integrate_above<const C2: usize>(inv: impl InvM, above: &[Vec3], edge: EdgeMode) -> f32 {
    if inv.is_identity() {
        return form_factor_z(above, edge);
    }
    let mut t = [Vec3::ZERO; C2];
    with_clipped::<C2, _>(transform(inv, above, &mut t), |p| form_factor_z(p, edge))
}

/// Both lobes' signed LTC integrals of a polygon already clipped at the surface's horizon
/// (`above`, at most `C1` vertices; `C2` for a cosine clip's output): each lobe's `M⁻¹` and
/// cosine-horizon clip (only where a vertex went below), then both lobes' edges in one lane pass
/// ([`form_factor_z_pair`]), bit for bit [`integrate_above`] of each. The identity (Lambert)
/// diffuse lobe integrates `above` itself. The clips hand their output to a continuation, so
/// that a buffer is only filled (and zeroed) where its clip is needed. [`shade`]'s polygons and
/// `crate::shapes`' outlines.
#[inline(always)]
pub(crate) fn lobes_above<const C1: usize, const C2: usize>(
    spec: impl InvM,
    diff: impl InvM,
    above: &[Vec3],
    edge: EdgeMode,
) -> (f32, f32) {
    let mut ts = [Vec3::ZERO; C1];
    let spec_poly = transform(spec, above, &mut ts);
    with_clipped::<C2, _>(spec_poly, |spec_poly| {
        if diff.is_identity() {
            form_factor_z_pair(spec_poly, above, edge)
        } else {
            let mut td = [Vec3::ZERO; C1];
            let diff_poly = transform(diff, above, &mut td);
            with_clipped::<C2, _>(diff_poly, |diff_poly| form_factor_z_pair(spec_poly, diff_poly, edge))
        }
    })
}

/// The unclipped vector form factor of `M⁻¹ v` (the sphere approximation's input).
#[inline(always)]
fn transformed_form_factor<const C: usize>(inv: impl InvM, v: &[Vec3], edge: EdgeMode) -> Vec3 {
    if inv.is_identity() {
        return form_factor_vector(v, edge);
    }
    let mut t = [Vec3::ZERO; C];
    form_factor_vector(transform(inv, v, &mut t), edge)
}

/// The sphere-mode integral of [`integrate_light`] from a vector form factor (facing applied).
#[inline(always)]
pub(crate) fn sphere_integral(f: Vec3, horizon: HorizonMode, sphere_table: Option<&LtcTable>) -> f32 {
    match (horizon, sphere_table) {
        (HorizonMode::SphereTable, Some(t)) => t.sphere_form_factor(f),
        _ => sphere_form_factor(f),
    }
}

/// The surface-horizon clip of [`shade`] for a polygon of at most `C·2/3` vertices that faces
/// the origin: `v` itself when wholly above (no copy), else the clipped polygon in `buf`. The
/// part shared by both lobes of `crate::shapes`' outlines.
#[inline(always)]
pub(crate) fn clip_surface<'a, const C: usize>(v: &'a [Vec3], buf: &'a mut [Vec3; C]) -> &'a [Vec3] {
    clip_if_needed(v, buf)
}

/// The LTC integral for one lobe of a polygon that faces the origin (local frame, at most
/// `C0` vertices): with [`HorizonMode::Clip`], `above` must be the output of [`clip_surface`]
/// (at most `C2·2/3` vertices) and the cosine's horizon is clipped exactly; the sphere modes
/// take the unclipped vector form factor. `crate::shapes`' line and tube outlines.
#[inline(always)]
pub(crate) fn outline_integral<I: InvM, const C0: usize, const C2: usize>(
    inv: I,
    above: &[Vec3],
    options: ShadeOptions,
    table: Option<&LtcTable>,
) -> f32 {
    match options.horizon {
        HorizonMode::Clip => integrate_above::<C2>(inv, above, options.edge).max(0.0),
        HorizonMode::Sphere | HorizonMode::SphereTable => {
            sphere_integral(transformed_form_factor::<C0>(inv, above, options.edge), options.horizon, table)
        }
    }
}

/// The LTC integral of one light for one lobe: `∫_P D dω` for the LTC `ltc`, with the facing and
/// horizon rules applied (0 behind a one-sided light; the flipped polygon behind a two-sided one).
/// `sphere_table` is needed for [`HorizonMode::SphereTable`].
///
/// Twin: `ltc_integrate_light`.
#[must_use]
pub fn integrate_light(
    ltc: &Ltc,
    local: &LocalPolygon,
    two_sided: bool,
    options: ShadeOptions,
    sphere_table: Option<&LtcTable>,
) -> f32 {
    if local.facing == 0.0 || (!two_sided && local.facing < 0.0) {
        return 0.0;
    }
    let inv = LobeMat(ltc.inv_m);
    let v = local.vertices();
    match options.horizon {
        HorizonMode::Clip => {
            // Clip at the surface's horizon first: the BRDF is zero below it, but a fitted LTC
            // need not be, and a light reaching below the horizon would otherwise collect the
            // LTC's leaked mass there (measured: up to several % of the albedo for lights
            // straddling the horizon). Then the cosine's horizon, after M⁻¹.
            let mut buf = [Vec3::ZERO; MAX_ONCE_CLIPPED_VERTICES];
            let above = clip_if_needed(v, &mut buf);
            (local.facing * integrate_above::<MAX_CLIPPED_VERTICES>(inv, above, options.edge)).max(0.0)
        }
        HorizonMode::Sphere | HorizonMode::SphereTable => {
            let f = local.facing * transformed_form_factor::<MAX_VERTICES>(inv, v, options.edge);
            sphere_integral(f, options.horizon, sphere_table)
        }
    }
}

/// The specular LTC for a roughness and view cosine, from the GGX table.
#[must_use]
pub fn specular_ltc(table: &LtcTable, roughness: f32, cos_theta: f32) -> (Ltc, crate::table::TableSample) {
    let s = table.sample(roughness, cos_theta);
    let inv = Ltc::inverse_from_packed(s.inv);
    // A table from `LtcTable::try_new` holds finite values; a singular interpolated matrix can only
    // come from a corrupt table that passed validation, so fall back to the identity.
    (Ltc::try_from_inverse(inv).unwrap_or(Ltc::IDENTITY), s)
}

/// Shades one light at one point. Inputs are assumed valid (see [`try_shade`]; normal and view
/// unit to within [`UNIT_TOLERANCE`]); degenerate
/// configurations (point on the light's plane, light behind the horizon) give 0, never NaN.
///
/// One kernel per light class (triangles, quads, up to 8 and up to 16 vertices), each with buffers
/// sized for its largest clipped polygon; clips are skipped where every vertex is above the
/// plane (a provable no-op), the surface-horizon clip is shared by both lobes, `M⁻¹` is
/// applied from the table's packed form without inverting it, and with
/// [`HorizonMode::Clip`] both lobes' edges are integrated together in lanes
/// ([`crate::edge::form_factor_z_pair`], bit for bit the scalar edges).
#[must_use]
pub fn shade(
    point: &ShadingPoint,
    light: &PolygonLight,
    material: &Material,
    tables: Tables<'_>,
    options: ShadeOptions,
) -> Shaded {
    // Capacities (first clip, second clip) per class: n + k ≤ 3n/2 per clip (see
    // `MAX_CLIPPED_VERTICES`).
    match light.polygon.len() {
        3 => shade_class::<4, 6>(point, light, material, tables, options),
        4 => shade_class::<6, 9>(point, light, material, tables, options),
        5..=8 => shade_class::<12, 18>(point, light, material, tables, options),
        _ => shade_class::<MAX_ONCE_CLIPPED_VERTICES, MAX_CLIPPED_VERTICES>(point, light, material, tables, options),
    }
}

/// [`shade`] for lights of at most `C1·2/3` vertices: `C1` holds the light clipped once, `C2`
/// twice.
#[inline(always)]
fn shade_class<const C1: usize, const C2: usize>(
    point: &ShadingPoint,
    light: &PolygonLight,
    material: &Material,
    tables: Tables<'_>,
    options: ShadeOptions,
) -> Shaded {
    let (to_local, cos_theta) = shading_frame(point.normal, point.view);
    let mut local = [Vec3::ZERO; C1];
    let facing = local_vertices(&light.polygon, point.position, to_local, &mut local);
    if facing == 0.0 || (!light.two_sided && facing < 0.0) {
        return Shaded::default();
    }
    let local = &local[..light.polygon.len()];
    let PointLobes { spec, s, diff, diff_norm } = point_lobes(material, tables, cos_theta);
    let (i_spec, i_diff) = match options.horizon {
        HorizonMode::Clip => {
            // The surface's horizon once for both lobes (see `integrate_light` for why it is
            // clipped before the LTC), then each lobe's cosine horizon and both lobes' edges in
            // one lane pass (`lobes_above`). Most lights are above both horizons: no clip buffer
            // is filled for them.
            let (zs, zd) = with_clipped::<C1, _>(local, |above| lobes_above::<C1, C2>(spec, diff, above, options.edge));
            ((facing * zs).max(0.0), (facing * zd).max(0.0))
        }
        HorizonMode::Sphere | HorizonMode::SphereTable => {
            sphere_lobes::<C1>(spec, diff, local, facing, options, tables.ggx)
        }
    };
    combine_lobes(light.radiance, material, &s, diff_norm, i_spec, i_diff)
}

/// [`shade`]'s two lobes with the sphere approximation: both lobes' unclipped vector form
/// factors in one lane pass ([`form_factor_vector_pair`], bit for bit `transformed_form_factor`
/// of each), then the horizon-clipped sphere per lobe. Kept out of `shade_class`, so that the
/// default (clip) path's code stays what it was: inlined there, alternating runs of `cargo bench
/// -p ltc-core --bench shade` (its paper ratios) put the clip path at 0.84–0.94× the paper
/// against 0.80–0.82× before (a noisy VM; out of line: 0.81–0.90 against 0.82–0.93).
#[inline(never)]
fn sphere_lobes<const C1: usize>(
    spec: Lobe,
    diff: Lobe,
    local: &[Vec3],
    facing: f32,
    options: ShadeOptions,
    table: &LtcTable,
) -> (f32, f32) {
    let (mut ts, mut td) = ([Vec3::ZERO; C1], [Vec3::ZERO; C1]);
    let ps = if spec.is_identity() { local } else { transform(spec, local, &mut ts) };
    let pd = if diff.is_identity() { local } else { transform(diff, local, &mut td) };
    let (fs, fd) = form_factor_vector_pair(ps, pd, options.edge);
    let lobe = |f: Vec3| sphere_integral(facing * f, options.horizon, Some(table));
    (lobe(fs), lobe(fd))
}

/// The two lobes of a point: the specular LTC (with its table sample: norm and Fresnel) and the
/// diffuse one (the identity for Lambert) with its norm. Shared by [`shade`] and
/// [`crate::shapes::shade_shape`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct PointLobes {
    pub(crate) spec: Lobe,
    pub(crate) s: crate::table::TableSample,
    pub(crate) diff: Lobe,
    pub(crate) diff_norm: f32,
}

/// [`PointLobes`] for a material at a view cosine.
#[inline(always)]
pub(crate) fn point_lobes(material: &Material, tables: Tables<'_>, cos_theta: f32) -> PointLobes {
    let roughness = material.roughness.clamp(0.0, 1.0);
    let s = tables.ggx.sample(roughness, cos_theta);
    let spec = Lobe::from_packed(s.inv);
    let (diff, diff_norm) = match tables.diffuse {
        None => (Lobe::Identity, 1.0),
        Some(t) => {
            let ds = t.sample(roughness, cos_theta);
            (Lobe::from_packed(ds.inv), ds.norm)
        }
    };
    PointLobes { spec, s, diff, diff_norm }
}

/// Radiance from the two lobes' LTC integrals: specular with Schlick through the table, diffuse
/// with the diffuse table's norm.
#[inline(always)]
pub(crate) fn combine_lobes(
    radiance: Vec3,
    material: &Material,
    s: &crate::table::TableSample,
    diff_norm: f32,
    i_spec: f32,
    i_diff: f32,
) -> Shaded {
    let f0 = material.f0();
    // Schlick through the table: ∫ f cos F = F0·norm + (1 − F0)·fresnel (Hill & Heitz 2016).
    let spec_weight = f0 * s.norm + (Vec3::ONE - f0) * s.fresnel;
    Shaded {
        specular: radiance * spec_weight * i_spec,
        diffuse: radiance * material.diffuse_color() * (diff_norm * i_diff),
    }
}

/// How far from 1 the squared length of a normal or view may be for [`try_shade`] to pass it to
/// [`shade`] unchanged: f32 normalization leaves `|len² − 1|` within a few ulps; 1e-5 leaves room
/// for vectors that went through a few more operations, while the frame's distortion stays ~1e-5.
pub const UNIT_TOLERANCE: f32 = 1e-5;

/// `v` as a unit vector for [`shade`]: unchanged if it is already unit (within
/// [`UNIT_TOLERANCE`]), so that [`try_shade`] and [`shade`] agree bit for bit on the inputs
/// [`shade`] accepts (re-normalizing a unit vector moved its last ulp, which flipped the facing
/// of points near a light's plane); otherwise scaled by its largest component first, so that
/// lengths whose squares overflow (1e20) or underflow (1e-25) f32 normalize too. `None` for a
/// zero vector.
#[inline]
#[must_use]
pub fn unit_for_shading(v: Vec3) -> Option<Vec3> {
    let len2 = v.length_squared();
    if (len2 - 1.0).abs() <= UNIT_TOLERANCE {
        return Some(v);
    }
    let m = v.abs().max_element();
    if !(m > 0.0) || !m.is_finite() {
        return None;
    }
    (v / m).try_normalize()
}

/// [`shade`] with validation.
///
/// Normals and views of any finite non-zero length are accepted (see [`unit_for_shading`]); on
/// inputs [`shade`] accepts (unit vectors) the result is [`shade`]'s, bit for bit.
///
/// # Errors
/// [`LtcError::NonFinite`] for a non-finite point, normal, view, radiance or material;
/// [`LtcError::OutOfRange`] for a zero normal or view, a roughness, metallic, dielectric F0 or
/// base-colour channel outside [0, 1] (glTF's ranges; a negative base colour or an F0 above 1
/// shaded negative), or negative radiance.
pub fn try_shade(
    point: &ShadingPoint,
    light: &PolygonLight,
    material: &Material,
    tables: Tables<'_>,
    options: ShadeOptions,
) -> Result<Shaded, LtcError> {
    let p = validate_inputs(point, light.radiance, material)?;
    Ok(shade(&p, light, material, tables, options))
}

/// The checks of [`try_shade`] on the point, the light's radiance and the material, shared with
/// [`crate::shapes::try_shade_shape`]: the point with its normal and view made unit.
pub(crate) fn validate_inputs(
    point: &ShadingPoint,
    radiance: Vec3,
    material: &Material,
) -> Result<ShadingPoint, LtcError> {
    let finite = point.position.is_finite() && point.normal.is_finite() && point.view.is_finite();
    if !finite {
        return Err(LtcError::NonFinite { what: "shading point" });
    }
    if !radiance.is_finite() {
        return Err(LtcError::NonFinite { what: "light radiance" });
    }
    // Every field of the material: a NaN `dielectric_f0` reached F0 and made the specular NaN.
    let material_finite = material.base_color.is_finite()
        && material.metallic.is_finite()
        && material.roughness.is_finite()
        && material.dielectric_f0.is_finite();
    if !material_finite {
        return Err(LtcError::NonFinite { what: "material" });
    }
    if radiance.min_element() < 0.0 {
        return Err(LtcError::OutOfRange { what: "radiance", value: radiance.min_element(), range: "[0, ∞)" });
    }
    let base = material.base_color;
    let base_worst = if base.min_element() < 0.0 { base.min_element() } else { base.max_element() };
    for (what, value) in [
        ("roughness", material.roughness),
        ("metallic", material.metallic),
        ("dielectric_f0", material.dielectric_f0),
        ("base colour", base_worst),
    ] {
        if !(0.0..=1.0).contains(&value) {
            return Err(LtcError::OutOfRange { what, value, range: "[0, 1]" });
        }
    }
    let n = unit_for_shading(point.normal).ok_or(LtcError::OutOfRange {
        what: "|normal|",
        value: point.normal.length(),
        range: "(0, ∞)",
    })?;
    let v = unit_for_shading(point.view).ok_or(LtcError::OutOfRange {
        what: "|view|",
        value: point.view.length(),
        range: "(0, ∞)",
    })?;
    Ok(ShadingPoint { position: point.position, normal: n, view: v })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sphere modes' lane pass (both lobes' vector form factors at once) gives, bit for bit,
    /// what each lobe's own `transformed_form_factor` gives: random polygons of every class
    /// around random points, every edge mode, both tables' sphere modes.
    #[test]
    fn sphere_modes_pair_both_lobes_bit_for_bit() {
        let mut r = crate::rng::Pcg32::new(5, 9);
        let mut f = || r.next_f64() as f32 * 2.0 - 1.0;
        let table = crate::defaults::ggx();
        let tables = Tables { ggx: table, diffuse: None };
        let mats = crate::testing::scene::materials(2);
        for i in 0..20_000 {
            let n = 3 + i % 8;
            let c = Vec3::new(f(), 0.5 * f() + 0.6, f());
            let (t, b) = crate::numerics::orthonormal_basis(Vec3::new(f(), f(), f()).normalize_or(Vec3::Y));
            let vs: Vec<Vec3> = (0..n)
                .map(|k| {
                    let a = std::f32::consts::TAU * k as f32 / n as f32;
                    c + 0.6 * (a.cos() * t + a.sin() * b)
                })
                .collect();
            let light = PolygonLight { polygon: Polygon::new(&vs), radiance: Vec3::ONE, two_sided: i % 3 == 0 };
            let nrm = Vec3::new(f(), 1.0 + f().abs(), f()).normalize();
            let v = Vec3::new(f(), f(), f()).normalize();
            let v = if v.dot(nrm) < 0.0 { -v } else { v };
            let p = ShadingPoint { position: Vec3::new(2.0 * f(), 0.0, 2.0 * f()), normal: nrm, view: v };
            let m = &mats[i % mats.len()];
            for horizon in [HorizonMode::Sphere, HorizonMode::SphereTable] {
                for edge in [EdgeMode::Polynomial, EdgeMode::Fast, EdgeMode::Exact] {
                    let options = ShadeOptions { horizon, edge };
                    let (to_local, cos_theta) = shading_frame(p.normal, p.view);
                    let mut local = [Vec3::ZERO; MAX_ONCE_CLIPPED_VERTICES];
                    let facing = local_vertices(&light.polygon, p.position, to_local, &mut local);
                    let single = if facing == 0.0 || (!light.two_sided && facing < 0.0) {
                        Shaded::default()
                    } else {
                        let local = &local[..n];
                        let PointLobes { spec, s, diff, diff_norm } = point_lobes(m, tables, cos_theta);
                        let lobe = |inv: Lobe| {
                            let f = facing * transformed_form_factor::<MAX_ONCE_CLIPPED_VERTICES>(inv, local, edge);
                            sphere_integral(f, horizon, Some(table))
                        };
                        combine_lobes(light.radiance, m, &s, diff_norm, lobe(spec), lobe(diff))
                    };
                    let got = shade(&p, &light, m, tables, options);
                    let bits = |x: Vec3| (x + Vec3::ZERO).to_array().map(f32::to_bits);
                    assert_eq!(bits(got.specular), bits(single.specular), "case {i}, {options:?}");
                    assert_eq!(bits(got.diffuse), bits(single.diffuse), "case {i}, {options:?}");
                }
            }
        }
    }
}
