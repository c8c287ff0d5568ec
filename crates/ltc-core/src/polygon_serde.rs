//! `serde` for [`Polygon`] (feature `serde`): a plain list of vertices, validated on the way in.
//!
//! The derived impls wrote the inline buffer, the length and the cached normal, and read them
//! back unchecked: a `len` of 17 or more then panicked in [`Polygon::vertices`], and a wrong
//! normal or non-planar vertices shaded wrongly. Deserializing now goes through
//! [`Polygon::try_new`], the constructor every other polygon comes from.

use crate::error::LtcError;
use crate::polygon::Polygon;
use glam::Vec3;

/// The serialized form of a [`Polygon`]: its vertices, in order.
#[derive(serde::Serialize, serde::Deserialize)]
pub(crate) struct PolygonRepr {
    vertices: Vec<Vec3>,
}

impl TryFrom<PolygonRepr> for Polygon {
    type Error = LtcError;
    fn try_from(r: PolygonRepr) -> Result<Self, LtcError> {
        Polygon::try_new(&r.vertices)
    }
}

impl From<Polygon> for PolygonRepr {
    fn from(p: Polygon) -> Self {
        Self { vertices: p.vertices().to_vec() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;
    use serde::de::IntoDeserializer;
    use serde::de::value::{Error, SeqDeserializer};

    /// `{ vertices }` as serde's in-memory deserializer of nested sequences sees it.
    fn from_vertices(v: &[[f32; 3]]) -> Result<Polygon, Error> {
        let vertices: Vec<Vec<f32>> = v.iter().map(|p| p.to_vec()).collect();
        let de: SeqDeserializer<_, Error> = vec![vertices].into_deserializer();
        Polygon::deserialize(de)
    }

    #[test]
    fn deserializing_validates() {
        let square = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
        let p = from_vertices(&square).unwrap();
        assert_eq!(p, Polygon::new(&square.map(Vec3::from)));
        // 17 vertices, 2 vertices, collinear, non-finite: typed errors, not a later panic.
        let many: Vec<[f32; 3]> = (0..17).map(|i| [(i as f32).cos(), (i as f32).sin(), 0.0]).collect();
        for bad in [&many[..], &square[..2], &[[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]], &[[f32::NAN; 3]; 3]] {
            let err = from_vertices(bad).unwrap_err().to_string();
            assert!(err.contains("polygon") || err.contains("non-finite"), "{err}");
        }
    }

    #[test]
    fn the_serialized_form_is_the_vertex_list() {
        let p = Polygon::regular(Vec3::ZERO, Vec3::X, Vec3::Y, 1.0, 5);
        let r = PolygonRepr::from(p);
        assert_eq!(r.vertices, p.vertices());
        assert_eq!(Polygon::try_from(r).unwrap(), p);
    }
}
