//! The demo's own light: a rectangle or regular n-gon — or a disk, sphere, tube or line — the
//! side panel edits.

use glam::{EulerRot, Quat, Vec3};
use ltc_core::{Disk, Line, LtcError, Polygon, PolygonLight, Shape, ShapeLight, Sphere, Tube};
use ltc_render::AreaLight;
use ltc_render::scene::LightImage;

/// The demo light's shape (the side panel's selector).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LightShape {
    /// A rectangle or regular n-gon ([`LightParams::vertices`]).
    Polygon,
    /// A true disk: the width × height ellipse.
    Disk,
    /// A sphere of diameter width.
    Sphere,
    /// A capsule along the light's local X: length width between the end centres, radius height / 2.
    Tube,
    /// A thin line along local X: length width, radius height / 2.
    Line,
}

impl LightShape {
    /// Every shape, in the selector's order.
    pub const ALL: [Self; 5] = [Self::Polygon, Self::Disk, Self::Sphere, Self::Tube, Self::Line];

    /// The selector's label.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Polygon => "polygon",
            Self::Disk => "disk",
            Self::Sphere => "sphere",
            Self::Tube => "tube",
            Self::Line => "line",
        }
    }
}

/// What the side panel edits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightParams {
    /// The shape.
    pub shape: LightShape,
    /// Add the light to the scene.
    pub enabled: bool,
    /// Centre, world space.
    pub position: Vec3,
    /// Extent along the light's local X.
    pub width: f32,
    /// Extent along the light's local Z.
    pub height: f32,
    /// Rotation about +Y, degrees.
    pub yaw: f32,
    /// Tilt about the light's local X, degrees (0 = facing straight down).
    pub pitch: f32,
    /// Rotation about the light's normal, degrees.
    pub roll: f32,
    /// 4 = rectangle; otherwise the regular n-gon inscribed in the width × height ellipse.
    pub vertices: usize,
    /// Linear RGB colour.
    pub color: [f32; 3],
    /// Radiance scale (the polygon's radiance is `color × intensity`).
    pub intensity: f32,
    /// Emits from both faces.
    pub two_sided: bool,
    /// Modulate the radiance by one of [`light_images`].
    pub textured: bool,
    /// Index into [`light_images`].
    pub texture: usize,
}

impl LightParams {
    /// A light of `size` placed at `position`, facing down.
    #[must_use]
    pub fn new(position: Vec3, size: f32) -> Self {
        Self {
            shape: LightShape::Polygon,
            enabled: true,
            position,
            width: size,
            height: size * 0.5,
            yaw: 0.0,
            pitch: 0.0,
            roll: 0.0,
            vertices: 4,
            color: [1.0, 0.9, 0.8],
            intensity: 6.0,
            two_sided: false,
            textured: false,
            texture: 0,
        }
    }

    /// The light's half-axes (local X × width/2, local Z × height/2, rotated): it emits along
    /// `ax × ay` = q·(X × Z) = q·(−Y), down when unrotated.
    fn axes(&self) -> (Vec3, Vec3) {
        let q = Quat::from_euler(EulerRot::YXZ, self.yaw.to_radians(), self.pitch.to_radians(), self.roll.to_radians());
        (q * Vec3::X * (0.5 * self.width), q * Vec3::Z * (0.5 * self.height))
    }

    /// World-space vertices, counter-clockwise seen from the side it emits to (down when
    /// unrotated).
    #[must_use]
    pub fn vertices(&self) -> Vec<Vec3> {
        let (ax, ay) = self.axes();
        let c = self.position;
        let n = self.vertices.clamp(3, ltc_core::MAX_VERTICES);
        if n == 4 {
            return vec![c - ax - ay, c + ax - ay, c + ax + ay, c - ax + ay];
        }
        (0..n)
            .map(|i| {
                let phi = std::f32::consts::TAU * i as f32 / n as f32;
                c + phi.cos() * ax + phi.sin() * ay
            })
            .collect()
    }

    /// The light.
    ///
    /// # Errors
    /// The polygon's [`LtcError`] (a zero width or height makes it degenerate).
    pub fn area_light(&self) -> Result<AreaLight, LtcError> {
        let radiance = Vec3::from(self.color) * self.intensity;
        let (ax, ay) = self.axes();
        let c = self.position;
        let shape = match self.shape {
            LightShape::Polygon => None,
            LightShape::Disk => Some(Shape::Disk(Disk::try_new(c, ax, ay)?)),
            LightShape::Sphere => Some(Shape::Sphere(Sphere::try_new(c, 0.5 * self.width)?)),
            LightShape::Tube => Some(Shape::Tube(Tube::try_new(c - ax, c + ax, 0.5 * self.height)?)),
            LightShape::Line => Some(Shape::Line(Line::try_new(c - ax, c + ax, 0.5 * self.height)?)),
        };
        let mut light = match shape {
            Some(shape) => AreaLight::from_shape(ShapeLight { shape, radiance, two_sided: self.two_sided }),
            None => {
                let polygon = Polygon::try_new(&self.vertices())?;
                AreaLight::new(PolygonLight { polygon, radiance, two_sided: self.two_sided })
            }
        };
        light.name = "demo light".into();
        Ok(light)
    }
}

/// The demo's light textures (made here, 64²): a checkerboard, RGB stripes, a warm-to-cool
/// gradient with a bright spot.
#[must_use]
pub fn light_images() -> Vec<LightImage> {
    let n = 64u32;
    let make = |name: &str, f: &dyn Fn(f32, f32) -> Vec3| LightImage {
        width: n,
        height: n,
        texels: (0..n * n).map(|i| f(((i % n) as f32 + 0.5) / n as f32, ((i / n) as f32 + 0.5) / n as f32)).collect(),
        name: name.to_owned(),
    };
    vec![
        make("checker", &|u, v| {
            let odd = ((u * 8.0) as u32 + (v * 8.0) as u32) % 2 == 1;
            Vec3::splat(if odd { 1.0 } else { 0.1 })
        }),
        make("RGB stripes", &|u, _| match (u * 6.0) as u32 % 3 {
            0 => Vec3::new(1.0, 0.1, 0.1),
            1 => Vec3::new(0.1, 1.0, 0.1),
            _ => Vec3::new(0.1, 0.2, 1.0),
        }),
        make("gradient + spot", &|u, v| {
            let base = Vec3::new(1.0, 0.55, 0.2).lerp(Vec3::new(0.2, 0.45, 1.0), u);
            let spot = (-((u - 0.7).powi(2) + (v - 0.35).powi(2)) * 60.0).exp();
            base * 0.6 + Vec3::splat(2.0 * spot)
        }),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unrotated_light_faces_down_for_every_vertex_count() {
        for n in 3..=16 {
            let l = LightParams { vertices: n, ..LightParams::new(Vec3::Y, 1.0) };
            let a = l.area_light().unwrap();
            assert_eq!(a.light.polygon.len(), n);
            assert!(a.light.polygon.normal().dot(Vec3::NEG_Y) > 0.999, "{n}: {}", a.light.polygon.normal());
        }
    }

    #[test]
    fn zero_width_is_an_error_not_a_panic() {
        let l = LightParams { width: 0.0, ..LightParams::new(Vec3::Y, 1.0) };
        assert!(l.area_light().is_err());
    }

    #[test]
    fn every_shape_makes_a_light_of_that_shape() {
        for shape in LightShape::ALL {
            let l = LightParams { shape, ..LightParams::new(Vec3::Y, 1.0) }.area_light().unwrap();
            assert_eq!(l.shape.is_some(), shape != LightShape::Polygon, "{shape:?}");
            // The outline bounds the light: its centre is the light's position.
            let (c, _) = ltc_render::gpu::bounding_sphere(l.light.polygon.vertices());
            assert!(c.distance(Vec3::Y) < 1e-5, "{shape:?}: {c}");
        }
    }
}
