//! Typed errors of the `try_` API.

use thiserror::Error;

/// Everything that can be wrong with the input of ltc-core.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum LtcError {
    /// A vertex, direction or parameter is NaN or infinite.
    #[error("non-finite input: {what}")]
    NonFinite {
        /// Which input was not finite.
        what: &'static str,
    },
    /// Fewer than 3 or more than [`crate::MAX_VERTICES`] vertices.
    #[error("a polygon needs 3..={max} vertices, got {got}")]
    VertexCount {
        /// Vertices given.
        got: usize,
        /// The maximum accepted.
        max: usize,
    },
    /// The polygon has (numerically) zero area: all vertices collinear or coincident.
    #[error("degenerate polygon: its area {area:e} is zero relative to its extent")]
    Degenerate {
        /// The area that was found.
        area: f32,
    },
    /// The vertices do not lie in one plane.
    #[error("non-planar polygon: a vertex is {distance:e} from the plane (extent {extent:e})")]
    NonPlanar {
        /// Largest distance of a vertex from the best-fit plane.
        distance: f32,
        /// Size of the polygon, for scale.
        extent: f32,
    },
    /// A matrix that must be invertible is singular.
    #[error("singular matrix (determinant {det:e})")]
    Singular {
        /// The determinant found.
        det: f32,
    },
    /// A parameter is outside its documented range.
    #[error("{what} = {value} is outside {range}")]
    OutOfRange {
        /// The parameter.
        what: &'static str,
        /// Its value.
        value: f32,
        /// The accepted range, in words.
        range: &'static str,
    },
    /// Lookup-table bytes could not be decoded.
    #[error("corrupt lookup table: {0}")]
    Table(#[from] TableError),
    /// A disk, sphere, line or tube light is degenerate, or the point is inside it
    /// ([`crate::shapes`]).
    #[error("invalid light shape: {0}")]
    Shape(#[from] ShapeError),
}

/// Why a light shape of [`crate::shapes`] was rejected, or cannot be shaded at a point.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ShapeError {
    /// A centre, axis, end point or radius is NaN or infinite.
    #[error("non-finite {what}")]
    NonFinite {
        /// Which input.
        what: &'static str,
    },
    /// A radius that must be positive is zero or negative.
    #[error("radius {radius:e} is not positive")]
    Radius {
        /// The radius given.
        radius: f32,
    },
    /// A line or tube whose end points coincide (relative to their magnitude).
    #[error("zero-length segment (length {length:e})")]
    ZeroLength {
        /// The length found.
        length: f32,
    },
    /// A disk's half-axes are zero or parallel: it has no area.
    #[error("degenerate disk axes: |u × v| = {area:e} is zero relative to |u|·|v|")]
    DegenerateAxes {
        /// `|u × v|`, π⁻¹ × the ellipse's area.
        area: f32,
    },
    /// The shading point is inside a sphere or tube light, or within a line light's radius: the
    /// emitter surrounds it.
    #[error("the shading point is inside the {what} light")]
    PointInside {
        /// Which shape.
        what: &'static str,
    },
}

/// Why a serialized [`crate::LtcTable`] was rejected.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum TableError {
    /// The bytes are shorter than the header or than the header says.
    #[error("wrong size: expected {expected} bytes, got {got}")]
    Size {
        /// Bytes the header implies.
        expected: usize,
        /// Bytes given.
        got: usize,
    },
    /// The magic number is not `LTCT`.
    #[error("not an ltc table (bad magic)")]
    Magic,
    /// A format version this build does not read.
    #[error("unknown table version {0}")]
    Version(u32),
    /// An unknown BRDF id in the header.
    #[error("unknown BRDF id {0}")]
    Brdf(u32),
    /// Table resolution outside 2..=1024.
    #[error("table size {0} outside 2..=1024")]
    Resolution(u32),
    /// The payload checksum does not match.
    #[error("checksum mismatch (stored {stored:#018x}, computed {computed:#018x})")]
    Checksum {
        /// From the header.
        stored: u64,
        /// Over the payload.
        computed: u64,
    },
    /// A header field that must be 0 (flags, reserved) is not.
    #[error("header field {field} is {value:#x}, expected 0")]
    Header {
        /// Which field.
        field: &'static str,
        /// Its value.
        value: u32,
    },
    /// A cell's `M⁻¹` is singular, reflecting or not finite (determinant ≤
    /// [`crate::table::MIN_INV_DET`]).
    #[error("singular or reflecting M⁻¹ at cell {cell} (determinant {det:e})")]
    Singular {
        /// Cell index (t * N + a).
        cell: usize,
        /// Its determinant.
        det: f32,
    },
    /// A stored value is NaN, infinite or outside its channel's range (see
    /// [`crate::LtcTable::try_new`]).
    #[error("invalid value {value} at cell {cell}, channel {channel}")]
    Value {
        /// Cell index (t * N + a).
        cell: usize,
        /// Channel 0..8.
        channel: usize,
        /// The value.
        value: f32,
    },
}
