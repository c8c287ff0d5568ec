//! Typed errors.

use glam::Vec3;
use std::path::PathBuf;
use thiserror::Error;

/// The cause of an I/O failure: the image codec's, the file system's, or a check's.
pub type BoxError = Box<dyn std::error::Error + Send + Sync + 'static>;

/// Everything that can go wrong rendering.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum RenderError {
    /// No GPU adapter is available (no driver, or none that wgpu's enabled backends can use).
    #[error("no GPU adapter available: {0}")]
    NoAdapter(#[from] wgpu::RequestAdapterError),
    /// The adapter refused to create a device.
    #[error("could not create a GPU device: {0}")]
    RequestDevice(#[from] wgpu::RequestDeviceError),
    /// Waiting for the GPU failed (device lost, timeout).
    #[error("waiting for the GPU failed: {0}")]
    Poll(#[from] wgpu::PollError),
    /// Mapping a readback buffer failed.
    #[error("mapping a GPU buffer failed: {0}")]
    Map(#[from] wgpu::BufferAsyncError),
    /// Reading a mapped buffer failed.
    #[error("reading a mapped GPU buffer failed: {0}")]
    MapRange(#[from] wgpu::MapRangeError),
    /// A state ltc-render's own logic rules out was reached (a bug: please report it).
    #[error("internal error in ltc-render: {0}")]
    Internal(&'static str),
    /// wgpu reported an error (validation, out of memory, internal) while ltc-render did
    /// `operation` — captured with an error scope instead of reaching wgpu's default handler
    /// (which panics).
    #[error("wgpu error in {operation}: {message}")]
    Wgpu {
        /// What ltc-render was doing: the pipeline's or resource's label.
        operation: String,
        /// wgpu's message (its first line names the call).
        message: String,
    },
    /// A request exceeds a limit of the device (checked before any resource is created).
    #[error("{what} is {value}, more than this device allows ({limit}, limit `{limit_name}`)")]
    Limit {
        /// What was asked for, e.g. "render target width".
        what: String,
        /// The value asked for.
        value: u64,
        /// The device's limit.
        limit: u64,
        /// The limit's name: a field of [`wgpu::Limits`], or [`crate::cpu::MAX_PIXELS`].
        limit_name: &'static str,
    },
    /// The device lacks a capability the renderer needs (e.g. storage buffers and a compute pass
    /// for textured lights on WebGL2-class devices); the CPU path ([`crate::cpu`]) renders the
    /// same scene.
    #[error("the {backend} device lacks {what}")]
    Unsupported {
        /// The missing capability.
        what: String,
        /// The device's backend (Vulkan, Gl, ...).
        backend: String,
    },
    /// The scene could not be loaded or is invalid.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The render settings are invalid (e.g. a zero-sized target).
    #[error("invalid render settings: {0}")]
    Settings(String),
    /// A light image handed to the GPU prefilter cannot be a light texture.
    #[error("light image: {0}")]
    LightImage(#[from] LightImageError),
    /// Reading an image failed.
    #[error("could not read {path}: {source}")]
    Input {
        /// The file.
        path: PathBuf,
        /// Why: the decoder's or the file system's error.
        #[source]
        source: BoxError,
    },
    /// Writing an image failed, or its path cannot be written ([`crate::check_output_path`]).
    #[error("could not write {path}: {source}")]
    Output {
        /// The file.
        path: PathBuf,
        /// Why: the encoder's or the file system's error.
        #[source]
        source: BoxError,
    },
}

/// Why an image cannot be a light texture ([`crate::light_image::check_image`]).
#[derive(Clone, Debug, Error, PartialEq)]
#[non_exhaustive]
pub enum LightImageError {
    /// Empty, or the texel count is not `width × height`.
    #[error("{texels} texels for {width}×{height}")]
    Size {
        /// Texels given.
        texels: usize,
        /// Width.
        width: u32,
        /// Height.
        height: u32,
    },
    /// Beyond [`crate::light_image::MAX_TEXELS`] or [`crate::light_image::MAX_SIDE`].
    #[error("{width}×{height} exceeds {max_texels} texels or {max_side} per side")]
    TooLarge {
        /// Width.
        width: u32,
        /// Height.
        height: u32,
        /// The texel limit.
        max_texels: usize,
        /// The side limit.
        max_side: u32,
    },
    /// A texel is NaN, infinite or negative.
    #[error("texel {index} is {value}: NaN, infinite or negative (texels must be finite and ≥ 0)")]
    Texel {
        /// Its index (row-major).
        index: usize,
        /// Its value.
        value: Vec3,
    },
}

/// A scene file could not be loaded, or a scene description is invalid.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum SceneError {
    /// The glTF document or its buffers could not be read or parsed.
    #[error("{path}: not a readable glTF 2.0 file: {reason}")]
    Gltf {
        /// The file.
        path: PathBuf,
        /// What the parser said.
        reason: String,
    },
    /// A buffer (the geometry's bytes) is missing, unreadable or shorter than declared.
    #[error("{path}: buffer {buffer} ({uri}) could not be loaded: {reason}")]
    MissingBuffer {
        /// The glTF file.
        path: PathBuf,
        /// Buffer index in the document.
        buffer: usize,
        /// The file it refers to (resolved against the .gltf's directory), or `<data uri>` /
        /// `<GLB binary chunk>`.
        uri: String,
        /// Why.
        reason: String,
    },
    /// A texture image is missing or cannot be decoded.
    #[error("{path}: image {image} ({uri}) could not be loaded: {reason}")]
    MissingTexture {
        /// The glTF file.
        path: PathBuf,
        /// Image index in the document.
        image: usize,
        /// Its URI, or `<buffer view>`.
        uri: String,
        /// Why.
        reason: String,
    },
    /// A light texture (PNG, JPEG, EXR, HDR) is missing, cannot be decoded, or is unusable
    /// (too large, NaN/negative texels).
    #[error("light texture {path}: {source}")]
    LightTexture {
        /// The image file (or the glTF image's URI / name).
        path: PathBuf,
        /// Why: the decoder's error, or a [`LightImageError`].
        #[source]
        source: BoxError,
    },
    /// The document is readable but its content is invalid (bad accessor, bad light, ...).
    #[error("{path}: {reason}")]
    Invalid {
        /// The file (or `<scene>` for a scene built in code).
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

/// Runs `f` (wgpu calls on `device`) inside validation, out-of-memory and internal error scopes
/// and returns the first error they caught as [`RenderError::Wgpu`] naming `operation`. Every
/// resource and pipeline ltc-render creates, and every frame it records, goes through this, so
/// no wgpu error reaches the device's uncaptured-error handler (wgpu's default one panics).
///
/// Scopes are per thread (wgpu's rule): `f` must make its wgpu calls on the calling thread.
pub(crate) fn captured<T>(device: &wgpu::Device, operation: &str, f: impl FnOnce() -> T) -> Result<T, RenderError> {
    let internal = device.push_error_scope(wgpu::ErrorFilter::Internal);
    let oom = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
    let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let value = f();
    // Pop innermost first; each pop takes effect immediately, the futures only report.
    let errors = [validation.pop(), oom.pop(), internal.pop()].map(pollster::block_on);
    match errors.into_iter().flatten().next() {
        None => Ok(value),
        Some(e) => Err(RenderError::Wgpu { operation: operation.to_owned(), message: e.to_string() }),
    }
}

/// [`RenderError::Limit`] unless `value ≤ limit`.
pub(crate) fn check_limit(what: &str, value: u64, limit: u64, limit_name: &'static str) -> Result<(), RenderError> {
    if value <= limit { Ok(()) } else { Err(RenderError::Limit { what: what.to_owned(), value, limit, limit_name }) }
}
