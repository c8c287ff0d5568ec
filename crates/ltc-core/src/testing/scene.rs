//! The CPU bench scene (one home for `crates/ltc-core/benches/shade.rs` and `ltc-report`):
//! [`POINTS`] seeded shading points per pass on a floor under a tilted quad light, so that a
//! pass has realistic branch behaviour (lights above, straddling and below the horizon; views
//! from normal to grazing).

use crate::rng::Pcg32;
use crate::{Material, Polygon, PolygonLight, ShadingPoint};
use glam::Vec3;

/// Evaluations per pass.
pub const POINTS: usize = 64;

fn unit(r: &mut Pcg32) -> Vec3 {
    let z = 2.0 * r.next_f64() as f32 - 1.0;
    let phi = std::f32::consts::TAU * r.next_f64() as f32;
    let s = (1.0 - z * z).max(0.0).sqrt();
    Vec3::new(s * phi.cos(), s * phi.sin(), z)
}

/// Points on a 4 m × 4 m floor patch under the light, with random normals (within 60° of up)
/// and views: most lights are above the horizon, some straddle it.
#[must_use]
pub fn points(seed: u64) -> Vec<ShadingPoint> {
    let mut r = Pcg32::new(seed, 1);
    (0..POINTS)
        .map(|_| {
            let mut n = unit(&mut r);
            n.y = n.y.abs() + 1.0;
            let n = n.normalize();
            let mut v = unit(&mut r);
            if v.dot(n) < 0.0 {
                v = -v;
            }
            let x = 4.0 * r.next_f64() as f32 - 2.0;
            let z = 4.0 * r.next_f64() as f32 - 2.0;
            ShadingPoint { position: Vec3::new(x, 0.0, z), normal: n, view: v }
        })
        .collect()
}

/// The same positions on a flat floor (normal up), views random: the light is above every
/// point's horizon.
#[must_use]
pub fn floor_points(seed: u64) -> Vec<ShadingPoint> {
    points(seed)
        .into_iter()
        .map(|p| {
            let v = if p.view.y < 0.05 { Vec3::new(p.view.x, 0.05, p.view.z).normalize() } else { p.view };
            ShadingPoint { normal: Vec3::Y, view: v, ..p }
        })
        .collect()
}

/// A 1 m × 1 m light 1.5 m up, tilted 30°, facing down (CCW seen from below).
#[must_use]
pub fn quad_light() -> PolygonLight {
    let (s, c) = 30f32.to_radians().sin_cos();
    PolygonLight {
        polygon: Polygon::rectangle(Vec3::new(0.0, 1.5, 0.0), Vec3::new(0.5, 0.0, 0.0), Vec3::new(0.0, s, c) * 0.5),
        radiance: Vec3::splat(10.0),
        two_sided: false,
    }
}

/// The quad's first three vertices: a triangle light of the same orientation.
#[must_use]
pub fn triangle_light() -> PolygonLight {
    let q = quad_light();
    PolygonLight { polygon: Polygon::new(&q.polygon.vertices()[..3]), ..q }
}

/// A regular n-gon of radius 0.6 m, 1.5 m up, facing down (axes X and Z: front = X × Z = −Y).
#[must_use]
pub fn ngon_light(n: usize) -> PolygonLight {
    PolygonLight {
        polygon: Polygon::regular(Vec3::new(0.0, 1.5, 0.0), Vec3::X, Vec3::Z, 0.6, n),
        radiance: Vec3::splat(10.0),
        two_sided: false,
    }
}

/// Dielectric or metal, roughness 0.05–0.95.
#[must_use]
pub fn materials(seed: u64) -> Vec<Material> {
    let mut r = Pcg32::new(seed, 2);
    (0..POINTS)
        .map(|_| Material {
            base_color: Vec3::splat(0.8),
            metallic: if r.next_f64() < 0.5 { 0.0 } else { 1.0 },
            roughness: 0.05 + 0.9 * r.next_f64() as f32,
            dielectric_f0: 0.04,
        })
        .collect()
}
