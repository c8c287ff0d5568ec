//! Light culling on the CPU (per draw) and the constants of the GPU tile pass (`cull.wgsl`).
//!
//! # Cost with the number of lights
//! Shading cost per fragment is linear in the lights that survive culling: each costs one
//! LTC evaluation per lobe (transform ≤ 16 vertices, clip, ≤ 24 edge integrals). Culling is
//! three-level:
//! 1. per draw, here, `O(draws × lights)` once per [`crate::Renderer::prepare`]: range, facing
//!    (one-sided light with the whole draw behind its plane) and, for flat single-sided draws,
//!    the draw's tangent plane;
//! 2. per 16×16 tile on the GPU (`cull.wgsl`, scenes with ≥ [`TILED_LIGHT_THRESHOLD`] lights):
//!    `O(tiles × lights)` cheap box tests against the tile's visible-surface bounds;
//! 3. per fragment (`light_in_range` and the tangent-plane test of each light class in `scene.wgsl`): range, facing and tangent plane.
//!
//! So a frame costs `O(pixels × lights reaching them)` shading plus `O(tiles × lights)` culling;
//! lights that reach everything (large, unranged, facing all surfaces) cannot be culled, and
//! then cost grows linearly with their number (measured in `docs/BENCHMARKS.md`).

use glam::{Mat4, Vec3};
use ltc_core::PolygonLight;

/// Lights from which on a scene uses the GPU tile pass (the "many" light class).
pub const TILED_LIGHT_THRESHOLD: usize = 64;
/// Tile edge in pixels (`TILE` in `cull.wgsl`).
pub const TILE_SIZE: u32 = 16;
/// Most light indices one tile list holds.
pub const MAX_TILE_LIGHTS: usize = 1024;

/// What the CPU knows about a draw for culling: its world bounds and, if it is flat and
/// single-sided, its plane (a point and the unit normal its front faces).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrawBounds {
    /// World-space box minimum.
    pub min: Vec3,
    /// World-space box maximum.
    pub max: Vec3,
    /// The plane of a flat single-sided draw.
    pub plane: Option<(Vec3, Vec3)>,
}

impl DrawBounds {
    /// Bounds of a mesh under `transform`; `single_sided` enables the plane test.
    #[must_use]
    pub fn new(positions: &[Vec3], normals: &[Vec3], transform: Mat4, single_sided: bool) -> Self {
        let mut min = Vec3::splat(f32::INFINITY);
        let mut max = Vec3::splat(f32::NEG_INFINITY);
        for p in positions {
            let w = transform.transform_point3(*p);
            min = min.min(w);
            max = max.max(w);
        }
        let mut plane = None;
        if single_sided && !positions.is_empty() {
            let nm = transform.inverse().transpose();
            let n0 = nm.transform_vector3(normals[0]).normalize_or_zero();
            let p0 = transform.transform_point3(positions[0]);
            let extent = (max - min).length().max(1e-6);
            let flat = n0 != Vec3::ZERO
                && normals.iter().all(|n| nm.transform_vector3(*n).normalize_or_zero().dot(n0) > 0.9999)
                && positions.iter().all(|p| (transform.transform_point3(*p) - p0).dot(n0).abs() <= 1e-5 * extent);
            if flat {
                plane = Some((p0, n0));
            }
        }
        Self { min, max, plane }
    }

    /// Distance from a point to the box (0 inside).
    #[must_use]
    pub fn distance(&self, p: Vec3) -> f32 {
        p.clamp(self.min, self.max).distance(p)
    }
}

/// Can `light` (with an optional range) reach any point of the draw? Conservative: `false` only
/// when it certainly contributes nothing.
#[must_use]
pub fn light_may_reach(light: &PolygonLight, range: Option<f32>, draw: &DrawBounds) -> bool {
    let verts = light.polygon.vertices();
    if let Some(r) = range {
        let (c, radius) = crate::gpu::bounding_sphere(verts);
        if draw.distance(c) - radius > r {
            return false;
        }
    }
    if !light.two_sided {
        // The box corner furthest in front of the light's plane.
        let n = light.polygon.normal();
        let corner = Vec3::select(n.cmpgt(Vec3::ZERO), draw.max, draw.min);
        if n.dot(corner - verts[0]) <= 0.0 {
            return false;
        }
    }
    if let Some((p0, n)) = draw.plane
        && verts.iter().all(|v| (*v - p0).dot(n) <= 0.0)
    {
        return false; // wholly on or below the draw's (single) tangent plane
    }
    true
}

/// Can the device run the compute passes (tile culling: 16×16 workgroups)?
pub(crate) fn has_compute(limits: &wgpu::Limits) -> bool {
    limits.max_compute_invocations_per_workgroup >= 256
        && limits.max_compute_workgroup_size_x >= TILE_SIZE
        && limits.max_compute_workgroup_size_y >= TILE_SIZE
        && limits.max_compute_workgroups_per_dimension > 0
}

#[cfg(test)]
mod tests {
    use super::*;
    use ltc_core::Polygon;

    fn floor() -> DrawBounds {
        let p = [Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 0.0, -1.0), Vec3::new(1.0, 0.0, 1.0)];
        DrawBounds::new(&p, &[Vec3::Y; 3], Mat4::IDENTITY, true)
    }

    fn light(center: Vec3, facing_down: bool, two_sided: bool) -> PolygonLight {
        let (a, b) = if facing_down { (Vec3::X * 0.2, Vec3::Z * 0.2) } else { (Vec3::Z * 0.2, Vec3::X * 0.2) };
        PolygonLight { polygon: Polygon::rectangle(center, a, b), radiance: Vec3::ONE, two_sided }
    }

    #[test]
    fn culls_only_what_cannot_reach() {
        let f = floor();
        assert!(f.plane.is_some());
        let above_down = light(Vec3::Y, true, false);
        assert!(above_down.polygon.normal().y < 0.0);
        assert!(light_may_reach(&above_down, None, &f));
        // Facing up, above the floor: the floor is behind it.
        assert!(!light_may_reach(&light(Vec3::Y, false, false), None, &f));
        // Two-sided: reaches.
        assert!(light_may_reach(&light(Vec3::Y, false, true), None, &f));
        // Below the floor plane, facing up (towards the floor's back): below its tangent plane.
        assert!(!light_may_reach(&light(-Vec3::Y, false, false), None, &f));
        // Range.
        assert!(!light_may_reach(&light(Vec3::Y * 10.0, true, false), Some(1.0), &f));
        assert!(light_may_reach(&light(Vec3::Y * 10.0, true, false), Some(20.0), &f));
    }
}
