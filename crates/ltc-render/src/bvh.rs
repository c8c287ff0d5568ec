//! The project's one bounding-volume hierarchy over a [`Scene`]'s world-space triangles: the CPU
//! fallback's primary rays (`cpu::render`), its shadow rays (`cpu::render_shadowed`),
//! and the demo's reference tracer and picking all ask this one.
//!
//! Queries: [`Bvh::intersect`] (closest hit: `t`, triangle index and barycentrics) and
//! [`Bvh::occluded`] (any hit before `t_max`, stopping at the first one: shadow rays). Both see
//! both faces of every triangle (culling is the material's business) and ignore hits closer than
//! [`T_MIN`].
//!
//! ## Why obvhs
//! The tree is built and traversed by [obvhs](https://docs.rs/obvhs) 0.3 (PLOC BVH2 with
//! reinsertion, Meister et al. 2018/2021), not by hand: it is on glam 0.30 (the workspace's; obvhs
//! 0.4 moved to glam 0.34), builds single-threaded and deterministically without its `parallel`
//! feature, and adds only small pure-Rust crates (rdst, partition, arbitrary-chunks,
//! static_assertions; bytemuck, half and log were already in the tree). Its traversal calls back
//! for each primitive, so the ray–triangle test stays ours ([`ray_triangle`], Möller–Trumbore):
//! `t` and the barycentrics are bit for bit what the two hand-written median-split BVHs that this
//! module replaced computed, and the CPU fallback's images did not change (a built scene — floor,
//! three 1152-triangle UV spheres, two rect lights, 160×120 — rendered by `cpu::render` before
//! and after compared equal byte for byte; commit fef8063). Its `ray_traverse_miss` is the
//! early-exit shadow query, and its flat node array (`min, count, max, first`, 32 bytes) is what a
//! GPU traversal can upload as a storage buffer.

use crate::scene::Scene;
use glam::{Vec2, Vec3, Vec3A, Vec4};
use obvhs::ray::{Ray, RayHit};

/// Hits closer than this ray parameter are ignored (self-intersection of a ray leaving a
/// surface; the value the two former BVHs used).
pub const T_MIN: f32 = 1e-5;

/// One world-space triangle with the per-vertex data the CPU shaders need.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle {
    /// Positions.
    pub p: [Vec3; 3],
    /// Normals (the instance's inverse-transpose applied, not renormalized).
    pub n: [Vec3; 3],
    /// Texture coordinates (zero where the mesh has none).
    pub uv: [Vec2; 3],
    /// Tangents (xyz world space, w the bitangent sign), computed from the UVs where the mesh has
    /// none.
    pub tangent: [Vec4; 3],
    /// Index into [`Scene::materials`].
    pub material: usize,
}

impl Triangle {
    /// The unnormalized geometric normal `(p1 − p0) × (p2 − p0)` (its winding's front).
    #[inline]
    #[must_use]
    pub fn geometric_normal(&self) -> Vec3 {
        (self.p[1] - self.p[0]).cross(self.p[2] - self.p[0])
    }
}

/// A closest hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Ray parameter (`o + t·d`; a distance for a unit `d`).
    pub t: f32,
    /// Index into [`Bvh::triangles`].
    pub triangle: usize,
    /// Barycentrics `(u, v)` of vertices 1 and 2 (vertex 0 has `1 − u − v`).
    pub barycentrics: Vec2,
}

/// The scene's triangles in a BVH2.
pub struct Bvh {
    triangles: Vec<Triangle>,
    tree: obvhs::bvh2::Bvh2,
}

impl std::fmt::Debug for Bvh {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Bvh").field("triangles", &self.triangles.len()).field("nodes", &self.tree.nodes.len()).finish()
    }
}

impl Bvh {
    /// Every instance's triangles in world space. Tolerates what [`Scene::validate`] rejects: a
    /// missing mesh or out-of-range indices are skipped, missing normals are `+Y`, missing UVs 0.
    #[must_use]
    pub fn new(scene: &Scene) -> Self {
        let mut triangles = Vec::new();
        for inst in &scene.instances {
            let Some(m) = scene.meshes.get(inst.mesh) else { continue };
            let nm = inst.transform.inverse().transpose();
            let tangents = m.tangents.clone().unwrap_or_else(|| {
                let mut mm = m.clone();
                mm.compute_tangents();
                mm.tangents.unwrap_or_default()
            });
            for t in m.indices.chunks_exact(3) {
                let idx = [t[0], t[1], t[2]].map(|i| i as usize);
                if idx.iter().any(|i| *i >= m.positions.len()) {
                    continue;
                }
                triangles.push(Triangle {
                    p: idx.map(|i| inst.transform.transform_point3(m.positions[i])),
                    n: idx.map(|i| nm.transform_vector3(m.normals.get(i).copied().unwrap_or(Vec3::Y))),
                    uv: idx.map(|i| m.uvs.get(i).copied().unwrap_or(Vec2::ZERO)),
                    tangent: idx.map(|i| {
                        let tt = tangents.get(i).copied().unwrap_or(Vec4::X);
                        inst.transform.transform_vector3(tt.truncate()).extend(tt.w)
                    }),
                    material: inst.material,
                });
            }
        }
        Self::from_triangles(triangles)
    }

    /// A BVH over the given triangles (kept in this order: [`Hit::triangle`] indexes them).
    #[must_use]
    pub fn from_triangles(triangles: Vec<Triangle>) -> Self {
        let prims: Vec<obvhs::triangle::Triangle> = triangles
            .iter()
            .map(|t| obvhs::triangle::Triangle {
                v0: Vec3A::from(t.p[0]),
                v1: Vec3A::from(t.p[1]),
                v2: Vec3A::from(t.p[2]),
            })
            .collect();
        let tree = obvhs::bvh2::builder::build_bvh2_from_tris(
            &prims,
            obvhs::BvhBuildParams::medium_build(),
            &mut std::time::Duration::default(),
        );
        Self { triangles, tree }
    }

    /// The triangles, in input order.
    #[must_use]
    pub fn triangles(&self) -> &[Triangle] {
        &self.triangles
    }

    /// The obvhs tree (for [`crate::gpu::pack_bvh`], the GPU's copy).
    pub(crate) fn tree(&self) -> &obvhs::bvh2::Bvh2 {
        &self.tree
    }

    fn ray(o: Vec3, d: Vec3, t_max: f32) -> Ray {
        Ray::new(Vec3A::from(o), Vec3A::from(d), 0.0, t_max)
    }

    /// The closest triangle the ray `o + t·d` hits at `t > T_MIN` (either face).
    #[must_use]
    pub fn intersect(&self, o: Vec3, d: Vec3) -> Option<Hit> {
        if self.triangles.is_empty() || !(o.is_finite() && d.is_finite()) {
            return None;
        }
        let mut hit = RayHit::none();
        let found = self.tree.ray_traverse(Self::ray(o, d, f32::INFINITY), &mut hit, |_, id| {
            let k = self.tree.primitive_indices[id] as usize;
            ray_triangle(o, d, self.triangles[k].p).map_or(f32::INFINITY, |(t, _)| t)
        });
        if !found {
            return None;
        }
        let triangle = self.tree.primitive_indices[hit.primitive_id as usize] as usize;
        // Recomputed for the winner: the same arithmetic, so the same `t` and barycentrics.
        let (t, barycentrics) = ray_triangle(o, d, self.triangles[triangle].p)?;
        Some(Hit { t, triangle, barycentrics })
    }

    /// Whether any triangle blocks the ray `o + t·d` for `T_MIN < t < t_max` (either face):
    /// the shadow query, which stops at the first blocker found. A non-finite ray is not
    /// occluded (it hits nothing).
    #[must_use]
    pub fn occluded(&self, o: Vec3, d: Vec3, t_max: f32) -> bool {
        if self.triangles.is_empty() || !(o.is_finite() && d.is_finite()) || t_max.is_nan() || t_max <= T_MIN {
            return false;
        }
        !self.tree.ray_traverse_miss(Self::ray(o, d, t_max), |_, id| {
            let k = self.tree.primitive_indices[id] as usize;
            ray_triangle(o, d, self.triangles[k].p).map_or(f32::INFINITY, |(t, _)| t)
        })
    }
}

impl Bvh {
    /// Whether nothing blocks the segment from `from` to `to` (exclusive of both ends within
    /// [`T_MIN`]): a shadow ray from an offset shading point to a point just short of the light,
    /// aimed at that point, so that moving the origin off the surface cannot carry the ray past
    /// the light into the light's own geometry.
    #[must_use]
    pub fn segment_visible(&self, from: Vec3, to: Vec3) -> bool {
        let v = to - from;
        let len = v.length();
        // A zero-length (or NaN) segment has nothing on it.
        if len > 0.0 { !self.occluded(from, v / len, len) } else { true }
    }
}

/// Möller–Trumbore ray–triangle intersection, both faces: `(t, (u, v))` for a hit at
/// `t > T_MIN`.
#[inline]
#[must_use]
pub fn ray_triangle(o: Vec3, d: Vec3, p: [Vec3; 3]) -> Option<(f32, Vec2)> {
    let e1 = p[1] - p[0];
    let e2 = p[2] - p[0];
    let h = d.cross(e2);
    let a = e1.dot(h);
    if a.abs() < 1e-12 {
        return None;
    }
    let f = 1.0 / a;
    let s = o - p[0];
    let u = f * s.dot(h);
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = f * d.dot(q);
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = f * e2.dot(q);
    (t > T_MIN).then_some((t, Vec2::new(u, v)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri(z: f32, material: usize) -> Triangle {
        Triangle {
            p: [Vec3::new(-1.0, -1.0, z), Vec3::new(1.0, -1.0, z), Vec3::new(0.0, 1.0, z)],
            n: [Vec3::Z; 3],
            uv: [Vec2::ZERO; 3],
            tangent: [Vec4::X; 3],
            material,
        }
    }

    /// A brute-force closest hit over all triangles: what the BVH must reproduce.
    fn brute(tris: &[Triangle], o: Vec3, d: Vec3) -> Option<(f32, usize)> {
        let mut best: Option<(f32, usize)> = None;
        for (k, t) in tris.iter().enumerate() {
            if let Some((t, _)) = ray_triangle(o, d, t.p)
                && best.is_none_or(|b| t < b.0)
            {
                best = Some((t, k));
            }
        }
        best
    }

    #[test]
    fn closest_and_any_hit_agree_with_brute_force() {
        // A stack of 200 triangles along z, shuffled laterally so that the tree has depth.
        let mut rng = ltc_core::rng::Pcg32::new(3, 1);
        let tris: Vec<Triangle> = (0..200)
            .map(|i| {
                let mut t = tri(i as f32 * 0.1, i);
                let off = Vec3::new(rng.next_f32() * 6.0 - 3.0, rng.next_f32() * 6.0 - 3.0, 0.0);
                t.p = t.p.map(|p| p + off);
                t
            })
            .collect();
        let bvh = Bvh::from_triangles(tris.clone());
        let mut hits = 0;
        for _ in 0..500 {
            let o = Vec3::new(rng.next_f32() * 8.0 - 4.0, rng.next_f32() * 8.0 - 4.0, -1.0);
            let d = Vec3::new(rng.next_f32() - 0.5, rng.next_f32() - 0.5, 1.0).normalize();
            let want = brute(&tris, o, d);
            let got = bvh.intersect(o, d);
            assert_eq!(got.map(|h| (h.t, h.triangle)), want, "o={o} d={d}");
            if let Some((t, _)) = want {
                hits += 1;
                assert!(bvh.occluded(o, d, t * 1.001));
                assert!(!bvh.occluded(o, d, t * 0.999));
            } else {
                assert!(!bvh.occluded(o, d, 1e6));
            }
        }
        assert!(hits > 100, "{hits}");
    }

    #[test]
    fn empty_and_non_finite_rays_hit_nothing() {
        let empty = Bvh::from_triangles(Vec::new());
        assert!(empty.intersect(Vec3::ZERO, Vec3::Z).is_none());
        assert!(!empty.occluded(Vec3::ZERO, Vec3::Z, 1.0));
        let one = Bvh::from_triangles(vec![tri(1.0, 0)]);
        assert_eq!(one.intersect(Vec3::ZERO, Vec3::Z).map(|h| h.triangle), Some(0));
        assert!(one.intersect(Vec3::ZERO, Vec3::new(f32::NAN, 0.0, 1.0)).is_none());
        assert!(!one.occluded(Vec3::ZERO, Vec3::Z, f32::NAN));
        // Behind the origin, and before T_MIN: no hit.
        assert!(one.intersect(Vec3::ZERO, -Vec3::Z).is_none());
        assert!(!one.occluded(Vec3::new(0.0, 0.0, 1.0 - 1e-7), Vec3::Z, 1.0));
    }
}
