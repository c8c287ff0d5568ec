//! Picking and moving lights in the viewport: the ray–polygon test, the nearest of several
//! polygons, and the two constrained moves of a drag (in a horizontal plane, along a vertical
//! line).
//!
//! Rays come from [`ltc_render::Camera::ray`] (origin and unit direction of the primary ray
//! through a pixel position, pixel units, y down), so picking sees what the GPU draws.

use glam::{Vec2, Vec3};
use ltc_core::{LtcError, Polygon};
use ltc_render::AreaLight;

/// Which light the viewport picked.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LightId {
    /// `Scene::lights[i]` of the loaded scene.
    Scene(usize),
    /// The demo's own light ([`crate::light::LightParams`]).
    Demo,
}

/// Where the ray `o + t·d` (`t > 0`) crosses `polygon`, from either side: the ray parameter `t`
/// (a distance when `d` is unit), or `None` for a miss, a ray parallel to the polygon's plane
/// or a hit behind the origin.
///
/// The inside test is the even–odd rule in the polygon's plane, so concave (simple) polygons
/// are exact too, unlike a triangle fan from vertex 0. Points exactly on an edge may go either
/// way.
#[must_use]
pub fn ray_polygon(o: Vec3, d: Vec3, polygon: &Polygon) -> Option<f32> {
    let n = polygon.normal();
    let denom = n.dot(d);
    // Edge-on (or a zero direction): the plane has no single crossing.
    if denom.abs() <= 1e-7 * d.length() || denom.is_nan() {
        return None;
    }
    // Measured from the centroid: the plane equation is best conditioned there.
    let c = polygon.centroid();
    let t = n.dot(c - o) / denom;
    if !(t > 0.0 && t.is_finite()) {
        return None;
    }
    let (u, w) = n.any_orthonormal_pair();
    let local = |p: Vec3| Vec2::new((p - c).dot(u), (p - c).dot(w));
    let p = local(o + t * d);
    let v = polygon.vertices();
    let mut inside = false;
    let mut b = local(v[v.len() - 1]);
    for &vi in v {
        let a = local(vi);
        // Edge a–b straddles the horizontal line through p and crosses it right of p.
        if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (b.x - a.x) * (p.y - a.y) / (b.y - a.y) {
            inside = !inside;
        }
        b = a;
    }
    inside.then_some(t)
}

/// The polygon the ray hits first, with its ray parameter.
#[must_use]
pub fn nearest<'a, K: Copy>(
    o: Vec3,
    d: Vec3,
    candidates: impl IntoIterator<Item = (K, &'a Polygon)>,
) -> Option<(K, f32)> {
    candidates.into_iter().filter_map(|(k, p)| ray_polygon(o, d, p).map(|t| (k, t))).min_by(|a, b| a.1.total_cmp(&b.1))
}

/// Where the ray meets the horizontal plane `y = height` in front of its origin; `None` when it
/// runs (nearly) parallel to it (grazing rays would fling a dragged light to the horizon).
#[must_use]
pub fn ray_horizontal_plane(o: Vec3, d: Vec3, height: f32) -> Option<Vec3> {
    if d.y.abs() < 1e-4 {
        return None;
    }
    let t = (height - o.y) / d.y;
    (t > 0.0 && t.is_finite()).then(|| o + t * d)
}

/// The height on the vertical line through `anchor` closest to the ray (the line–line closest
/// approach, with the ray's point in front of its origin); `None` when the ray is (nearly)
/// vertical itself, where every height is equally close.
#[must_use]
pub fn ray_vertical_line(o: Vec3, d: Vec3, anchor: Vec3) -> Option<f32> {
    // Ray o + t·d, line anchor + s·Y: minimise |o + t·d − anchor − s·Y|² over t and s.
    let w0 = o - anchor;
    let (a, b, dw, e) = (d.dot(d), d.y, d.dot(w0), w0.y);
    let den = a - b * b;
    if den <= 1e-6 * a || den.is_nan() {
        return None;
    }
    let t = (b * e - dw) / den;
    let s = (a * e - b * dw) / den;
    (t > 0.0 && s.is_finite()).then_some(anchor.y + s)
}

/// `light` moved by `offset`: its polygon and, for a textured light, its texture frame (so the
/// image moves with the polygon instead of sliding across it).
///
/// # Errors
/// [`Polygon::try_new`]'s, were the moved vertices to lose the polygon to rounding (an offset
/// many orders of magnitude larger than the light).
pub fn translated(light: &AreaLight, offset: Vec3) -> Result<AreaLight, LtcError> {
    if offset == Vec3::ZERO {
        return Ok(light.clone());
    }
    let v: Vec<Vec3> = light.light.polygon.vertices().iter().map(|p| *p + offset).collect();
    let mut moved = light.clone();
    moved.light.polygon = Polygon::try_new(&v)?;
    if let Some(t) = &mut moved.texture {
        t.frame.origin += offset;
    }
    Ok(moved)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ltc_core::PolygonLight;
    use ltc_core::texture::TextureFrame;

    fn square(center: Vec3, half: f32) -> Polygon {
        // Facing down (−Y), as a ceiling light.
        Polygon::rectangle(center, Vec3::X * half, Vec3::Z * half)
    }

    #[test]
    fn hits_inside_misses_outside_and_behind() {
        let p = square(Vec3::new(0.0, 2.0, 0.0), 0.5);
        assert!(p.normal().dot(Vec3::NEG_Y) > 0.999);
        // From below, straight up: t = 2 at the centre, and near a corner.
        let t = ray_polygon(Vec3::ZERO, Vec3::Y, &p).expect("centre hit");
        assert!((t - 2.0).abs() < 1e-6, "{t}");
        assert!(ray_polygon(Vec3::new(0.49, 0.0, -0.49), Vec3::Y, &p).is_some());
        // Just outside each edge.
        for off in [Vec3::X, Vec3::NEG_X, Vec3::Z, Vec3::NEG_Z] {
            assert!(ray_polygon(off * 0.51, Vec3::Y, &p).is_none(), "{off}");
        }
        // From above (the back face) it is still a hit: picking is two-sided.
        let t = ray_polygon(Vec3::new(0.0, 5.0, 0.0), Vec3::NEG_Y, &p).expect("back hit");
        assert!((t - 3.0).abs() < 1e-6);
        // Pointing away, and parallel to the plane.
        assert!(ray_polygon(Vec3::ZERO, Vec3::NEG_Y, &p).is_none());
        assert!(ray_polygon(Vec3::new(-3.0, 2.0, 0.0), Vec3::X, &p).is_none());
        // An oblique ray through the centre.
        let d = (Vec3::new(0.0, 2.0, 0.0) - Vec3::new(3.0, 0.0, 1.0)).normalize();
        let t = ray_polygon(Vec3::new(3.0, 0.0, 1.0), d, &p).expect("oblique hit");
        assert!((t - Vec3::new(3.0, 2.0, 1.0).length()).abs() < 1e-5, "{t}");
    }

    #[test]
    fn concave_polygons_use_the_even_odd_rule() {
        // An L: the notch at (+x, +z) is outside although a fan from vertex 0 would cover it.
        let l = Polygon::new(&[
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.0, 1.0, 2.0),
            Vec3::new(1.0, 1.0, 2.0),
            Vec3::new(1.0, 1.0, 1.0),
            Vec3::new(2.0, 1.0, 1.0),
            Vec3::new(2.0, 1.0, 0.0),
        ]);
        assert!(!l.is_convex());
        let up = |x: f32, z: f32| ray_polygon(Vec3::new(x, 0.0, z), Vec3::Y, &l);
        assert!(up(0.5, 0.5).is_some());
        assert!(up(0.5, 1.5).is_some());
        assert!(up(1.5, 0.5).is_some());
        assert!(up(1.5, 1.5).is_none(), "the notch");
        assert!(up(2.5, 0.5).is_none());
    }

    #[test]
    fn nearest_of_two_overlapping_polygons_is_the_closer() {
        let near = square(Vec3::new(0.0, 1.0, 0.0), 0.5);
        let far = square(Vec3::new(0.2, 3.0, 0.0), 1.0);
        let o = Vec3::ZERO;
        assert_eq!(nearest(o, Vec3::Y, [(0, &far), (1, &near)]).map(|h| h.0), Some(1));
        assert_eq!(nearest(o, Vec3::Y, [(1, &near), (0, &far)]).map(|h| h.0), Some(1));
        // Beside the near one, only the far one is hit.
        let hit = nearest(Vec3::new(0.8, 0.0, 0.0), Vec3::Y, [(0, &far), (1, &near)]);
        assert_eq!(hit.map(|h| h.0), Some(0));
        assert!(nearest(Vec3::new(5.0, 0.0, 0.0), Vec3::Y, [(0, &far), (1, &near)]).is_none());
        assert!(nearest::<usize>(o, Vec3::Y, []).is_none());
    }

    #[test]
    fn drag_constraints() {
        let o = Vec3::new(0.0, 2.0, 5.0);
        let d = (Vec3::new(1.0, 1.0, 0.0) - o).normalize();
        let p = ray_horizontal_plane(o, d, 1.0).unwrap();
        assert!(p.distance(Vec3::new(1.0, 1.0, 0.0)) < 1e-5, "{p}");
        assert!(ray_horizontal_plane(o, d, 3.0).is_none(), "behind the eye");
        assert!(ray_horizontal_plane(o, Vec3::NEG_Z, 1.0).is_none(), "parallel");
        // A horizontal ray passing the line x = z = 0 sees the line at its own height.
        let y = ray_vertical_line(Vec3::new(0.3, 1.7, 5.0), Vec3::NEG_Z, Vec3::new(0.0, 0.4, 0.0)).unwrap();
        assert!((y - 1.7).abs() < 1e-5, "{y}");
        // A ray aimed at a point of the line finds that point's height.
        let target = Vec3::new(1.0, 2.5, -1.0);
        let y = ray_vertical_line(o, (target - o).normalize(), Vec3::new(1.0, 0.0, -1.0)).unwrap();
        assert!((y - 2.5).abs() < 1e-4, "{y}");
        assert!(ray_vertical_line(o, Vec3::NEG_Y, Vec3::ZERO).is_none(), "a vertical ray");
        assert!(ray_vertical_line(o, Vec3::Z, Vec3::ZERO).is_none(), "line behind the eye");
    }

    #[test]
    fn translating_moves_the_polygon_and_the_texture_frame() {
        let p = square(Vec3::new(0.0, 2.0, 0.0), 0.5);
        let light = AreaLight::new(PolygonLight { polygon: p, radiance: Vec3::ONE, two_sided: false }).with_texture(0);
        let off = Vec3::new(0.25, -0.5, 1.0);
        let moved = translated(&light, off).unwrap();
        for (a, b) in p.vertices().iter().zip(moved.light.polygon.vertices()) {
            assert!((*b - *a - off).length() < 1e-6);
        }
        let (f0, f1): (TextureFrame, TextureFrame) = (light.texture.unwrap().frame, moved.texture.unwrap().frame);
        assert!((f1.origin - f0.origin - off).length() < 1e-6);
        assert_eq!((f1.u_axis, f1.v_axis), (f0.u_axis, f0.v_axis));
        // The same texel sits at the same place of the moved polygon.
        let x = p.vertices()[2] * 0.3 + p.vertices()[0] * 0.7;
        assert!((f0.uv(x) - f1.uv(x + off)).length() < 1e-5);
        assert_eq!(translated(&light, Vec3::ZERO).unwrap(), light);
    }
}
