//! What a frame is asked to do: [`RenderSettings`] and its enums (plain data, no GPU).

use crate::scene::Camera;
use crate::tonemap::Tonemap;
use glam::Vec3;
use ltc_core::{EdgeMode, HorizonMode};

/// Diffuse model.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum DiffuseModel {
    /// Lambert (the identity LTC, exact).
    #[default]
    Lambert,
    /// Disney/Burley diffuse through its LTC table (needs one: [`crate::Renderer::with_tables`]).
    Disney,
}

/// What the shading pass outputs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum DebugView {
    /// Specular + diffuse + emission.
    #[default]
    Full,
    /// Specular only.
    Specular,
    /// Diffuse only.
    Diffuse,
    /// The shading normal, `n/2 + 1/2`.
    Normal,
    /// Lights shaded per pixel after culling, over the scene's light count.
    LightCount,
    /// The visible fraction of the reflected light ([`RenderSettings::shadows`]): shadowed over
    /// unshadowed specular + diffuse (sums of RGB) of every light, grey; 1 where nothing is
    /// shadowed or nothing is lit.
    ShadowRatio,
}

impl DebugView {
    pub(crate) fn id(self) -> u32 {
        match self {
            Self::Full => 0,
            Self::Specular => 1,
            Self::Diffuse => 2,
            Self::Normal => 3,
            Self::LightCount => 4,
            Self::ShadowRatio => 5,
        }
    }
}

/// Which light lists the shading pass reads (the light-count class of the pipeline key).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum LightLists {
    /// Per-draw lists below [`crate::TILED_LIGHT_THRESHOLD`] lights, GPU tiles from there on.
    #[default]
    Auto,
    /// Always per-draw lists (CPU culling only).
    PerDraw,
    /// Always GPU tiles (depth prepass + culling compute pass).
    Tiled,
}

/// How the shaders read textured lights' prefiltered pyramids
/// ([`crate::light_texture`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum LightTextureFetch {
    /// One hardware-filtered sample per level from the light atlas: the paper's cost (a
    /// texture fetch), within [`crate::light_texture::SAMPLER_PATH_TOLERANCE`] of the exact path.
    #[default]
    Sampler,
    /// The CPU's bilinear arithmetic on the pyramid's storage buffer, four texel loads per
    /// level: the conformance reference (`ltc_core::texture::LightTexture::sample`'s results).
    Exact,
}

/// Precision of the HDR target the shading pass writes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum HdrFormat {
    /// `Rgba16Float` (the default; ~3 significant digits).
    #[default]
    F16,
    /// `Rgba32Float` (for comparisons with the CPU). Not renderable on every device (wgpu's GL
    /// backend without `EXT_color_buffer_float`): see [`crate::Renderer::supports_hdr_format`].
    F32,
}

impl HdrFormat {
    /// The wgpu format.
    #[must_use]
    pub fn texture_format(self) -> wgpu::TextureFormat {
        match self {
            Self::F16 => wgpu::TextureFormat::Rgba16Float,
            Self::F32 => wgpu::TextureFormat::Rgba32Float,
        }
    }
}

/// Area-light shadows on the GPU: the ratio estimator of Heitz, Hill & McGuire 2018 (the twin of
/// `ltc_core::shadow`, drawing the same numbers), with shadow rays through the scene's BVH
/// ([`crate::Renderer::prepare_shadows`] uploads it). Each polygon (convex or not) or shape (disk,
/// sphere, line, tube) light's LTC result is multiplied, per lobe, by the visible fraction its
/// `samples_per_pixel` rays find (`ltc_core::shadow::shadow_sums` / `shape_shadow_sums`); a pixel whose
/// rays are all unblocked keeps the unshadowed value bit for bit. Point lights cast hard
/// shadows: one shadow ray each decides, exactly (no estimate, no noise, so neither the denoiser
/// nor accumulation touches them).
///
/// With `denoise` > 0 the estimator's numerator and denominator sums are filtered apart, as the
/// paper does, before their ratio is taken: a G-buffer pass, the estimates in a compute pass,
/// `denoise` edge-avoiding à-trous iterations (taps 1, 2, 4, … pixels apart, guided by the
/// shading normal and the distance to the eye), then the shading pass reads the ratios. Where no
/// ray is blocked around a pixel the ratio is exactly 1 (the unshadowed value, bit for bit);
/// elsewhere the filter trades noise for blur. Needs compute shaders.
///
/// With `accumulate` > 1 the renderer averages the estimates of still frames (temporal
/// accumulation): while the scene, the camera, the target size and these settings stay the same
/// from one [`crate::Renderer::render`] to the next, frame `k` of the run (from 0) draws its
/// samples with seed `seed + k` and its sums join the running mean of the frames before it,
/// numerator and denominator apart, up to `accumulate` frames; from then on the passes that
/// trace rays are skipped and the converged sums are reused. Any change starts a new run
/// ([`crate::FrameStats::shadow_frames`] says how many frames the image averages;
/// [`crate::Renderer::reset_shadow_history`] starts one by hand). Like the denoiser it runs the
/// estimate in a compute pass; the denoiser, if any, filters the averaged sums.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Shadows {
    /// Shadow rays per pixel per shadowed light (the estimator's samples); at least 1.
    pub samples_per_pixel: u32,
    /// À-trous iterations of the denoiser, 0 (none: each pixel's own estimate) to
    /// [`Shadows::MAX_DENOISE`].
    pub denoise: u32,
    /// Seed of the samples (`ltc_core::shadow::pixel_seed` of the seed, pixel and light): the
    /// same seed gives the same image; a new seed per frame lets a caller accumulate.
    pub seed: u32,
    /// Still frames averaged at most (temporal accumulation, see above); 0 and 1: none, each
    /// frame stands alone.
    pub accumulate: u32,
}

impl Shadows {
    /// Most à-trous iterations (the 9th would space its taps 256 pixels apart).
    pub const MAX_DENOISE: u32 = 8;

    /// Whether the estimate runs in the compute pass (denoised or accumulated shadows) rather
    /// than in the shading pass.
    #[must_use]
    pub fn uses_estimate_pass(&self) -> bool {
        self.denoise > 0 || self.accumulate > 1
    }
}

impl Default for Shadows {
    fn default() -> Self {
        Self { samples_per_pixel: 8, denoise: 0, seed: 0, accumulate: 0 }
    }
}

/// Per-frame settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    /// Overrides the scene's camera.
    pub camera: Option<Camera>,
    /// Exposure in EV stops (the HDR value is scaled by `2^ev` before tone mapping).
    pub exposure_ev: f32,
    /// Tone curve.
    pub tonemap: Tonemap,
    /// Horizon handling ([`HorizonMode::Clip`] exact, or the sphere approximations).
    pub horizon: HorizonMode,
    /// Edge integral.
    pub edge: EdgeMode,
    /// Diffuse model.
    pub diffuse: DiffuseModel,
    /// Output.
    pub debug_view: DebugView,
    /// Draw the light polygons.
    pub show_lights: bool,
    /// Background radiance (linear RGB).
    pub background: Vec3,
    /// Light-list source.
    pub light_lists: LightLists,
    /// HDR target precision.
    pub hdr_format: HdrFormat,
    /// Measure GPU pass times with timestamp queries (blocks until the frame is done).
    pub gpu_timing: bool,
    /// Area-light shadows ([`Shadows`]; `None`: unshadowed, and the shadow code is not compiled
    /// in).
    pub shadows: Option<Shadows>,
    /// How textured lights' pyramids are read (a pipeline-key bit: only in scenes with textured
    /// lights).
    pub light_textures: LightTextureFetch,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            camera: None,
            exposure_ev: 0.0,
            tonemap: Tonemap::Aces,
            horizon: HorizonMode::Clip,
            edge: EdgeMode::Polynomial,
            diffuse: DiffuseModel::Lambert,
            debug_view: DebugView::Full,
            show_lights: true,
            background: Vec3::ZERO,
            light_lists: LightLists::Auto,
            hdr_format: HdrFormat::F16,
            gpu_timing: false,
            shadows: None,
            light_textures: LightTextureFetch::Sampler,
        }
    }
}
