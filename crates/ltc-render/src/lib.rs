//! # ltc-render
//!
//! Real-time shading of polygonal area lights with Linearly Transformed Cosines (Heitz, Dupuy,
//! Hill, Neubelt, SIGGRAPH 2016) on wgpu: glTF scenes, metallic-roughness materials, one- and
//! two-sided n-gon lights (3..=16 vertices), HDR with exposure and tone mapping, headless or
//! into any texture view an engine owns. ltc-render never depends on a windowing or UI crate.
//!
//! ## Usage
//! Give it a device and queue, prepare a scene, render into a texture view:
//! ```no_run
//! use glam::Vec3;
//! use ltc_render::{GpuContext, RenderSettings, Renderer, Scene};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let gpu = GpuContext::new_headless()?; // or your engine's device and queue
//! let renderer = Renderer::new(&gpu.device, &gpu.queue)?;
//! let mut scene = Scene::load_gltf("assets/scenes/default.gltf".as_ref())?;
//! scene.add_rect_light(Vec3::new(0.0, 2.0, 0.0), Vec3::Z * 0.5, Vec3::X * 0.5, Vec3::splat(8.0), false)?;
//! let prepared = renderer.prepare(&scene)?;
//! // Into your own view (any size; sRGB, unorm or float format):
//! # let view: wgpu::TextureView = unimplemented!();
//! renderer.render(&prepared, &view, &RenderSettings::default())?;
//! // Or headless, read back, write PNG (sRGB) and EXR (linear):
//! let frame = renderer.render_offscreen(&prepared, 640, 360, &RenderSettings::default())?;
//! ltc_render::write_png("out.png".as_ref(), &frame.ldr)?;
//! ltc_render::write_exr("out.exr".as_ref(), &frame.hdr)?;
//! # Ok(()) }
//! ```
//! Without a GPU, [`cpu::render`] produces the same images through ltc-core (rayon).
//!
//! ## In an engine's own pipeline
//! [`LtcLighting`] is the layer without the renderer: the tables, the lights and their textures
//! in one bind group for whatever group index the engine has free; the engine's fragment shader
//! calls `ltc_shade_lights(position, normal, view, material)` from [`LtcLighting::wgsl`]. See
//! [`lighting`] and the `byo_pipeline` example. [`Renderer`] is itself built on the layer: each
//! prepared scene owns one ([`GpuScene::lighting`]), bound as group 0 of every pass, and its
//! forward pass calls the same per-light WGSL function (`ltc_shade_stored_light`) over its
//! culled light lists.
//!
//! ## Conventions
//! ltc-core's: right-handed, metres, linear RGB radiance, directions away from the surface; a
//! polygon light emits from the side its vertices are counter-clockwise from (glTF's
//! front-face rule), unless two-sided; roughness is perceptual `√α`.
//!
//! ## How it works
//! * **Tables** ([`tables`]): the GGX (and Disney-diffuse) [`ltc_core::LtcTable`]s as RGBA
//!   textures, `Rgba32Float` where the adapter filters f32, else `Rgba16Float`; bilinear,
//!   clamp-to-edge, sampled exactly where [`ltc_core::LtcTable::sample`] looks.
//! * **Shaders** ([`shaders`]): ltc-wgsl's `ltc.wgsl` is the line-by-line twin of ltc-core
//!   (`ltc_clip_to_horizon` ⇔ `clip_to_horizon`, ...); a conformance kernel (the `conformance` module,
//!   with the `testing` feature) checks it stage by stage on the GPU; a naga test validates every variant and the struct
//!   layouts of [`gpu`].
//! * **Specialization**: a [`PipelineKey`] (bitflags) derived from the scene and settings
//!   (two-sided lights, textured lights, horizon and edge modes, light-count class, light-class
//!   paths, ...) selects WGSL `override` constants; pipelines are cached per key.
//! * **Light classes**: convex triangles and quads ([`gpu::LIGHT_CONVEX_QUAD`]) take the
//!   register-resident `ltc_shade_convex_quad` (constant-index vertex reads, fixed-size segment
//!   clipping, no loops; textured ones `ltc_shade_textured_quad`); shape lights the shape path;
//!   other lights the general `ltc_shade_light`. Each path is
//!   compiled in only when the scene has such a light. `kernel_bench` (with `testing`) times
//!   both against the paper's quad shader (`shaders/paper.wgsl`) and a point light.
//! * **Textured lights** ([`light_texture`], Heitz et al. 2016 §5.3): an [`AreaLight`] with a
//!   [`LightTextureRef`] (a [`LightImage`] — PNG, JPEG, EXR, HDR, or a glTF `emissiveTexture` —
//!   and a texture frame) is shaded as each lobe's LTC integral × the prefiltered texture where
//!   the lobe's vector form factor points on the light. The pyramid is built by a compute pass
//!   (`shaders/prefilter.wgsl`, the twin of `ltc_core::texture::LightTexture::prefilter`) at
//!   [`Renderer::prepare`] and again whenever [`Renderer::update_light_texture`] is given new
//!   texels (video, animated screens); the shaders sample it through the light atlas's
//!   hardware filter ([`light_texture::Atlas`]) or, with [`LightTextureFetch::Exact`], with the
//!   CPU's bilinear arithmetic.
//! * **Culling** ([`culling`]): per draw on the CPU; per 16×16 tile on the GPU from
//!   [`TILED_LIGHT_THRESHOLD`] lights on; per fragment in the shader.
//! * **Frame** (one function per pass in `passes.rs`, pipelines from one cache in
//!   `pipelines.rs`): (depth prepass + tile culling) → shading into an HDR target → light
//!   polygons → exposure, tone mapping, output encoding into the caller's view. GPU pass times come from
//!   timestamp queries where the adapter has them ([`RenderSettings::gpu_timing`]).
//!
//! The fragment shader's culls skip only lights whose contribution is exactly zero in
//! ltc-core's `shade` (points behind a one-sided light, lights wholly below the tangent plane,
//! which `shade` clips away), plus an optional user range (a hard cut).

//! ## Features
//! `gltf` (glTF loading, [`Scene::load_gltf`]), `image-io` (PNG/JPEG/EXR/HDR files:
//! [`write_png`], [`write_exr`], [`read_png`], [`scene::LightImage::load`]) and `cpu-fallback`
//! ([`cpu::render`], rayon) are on by default; an engine that brings its own scenes and images
//! can leave them out (`default-features = false`: wgpu, glam, ltc-core and ltc-wgsl remain).
//! `testing` adds the conformance kernels and bench support the tests use.

#![warn(missing_docs)]

#[cfg(feature = "testing")]
pub mod bench;
pub mod bindings;
pub mod bvh;
#[cfg(feature = "testing")]
pub mod conformance;
pub mod context;
#[cfg(feature = "cpu-fallback")]
pub mod cpu;
pub mod culling;
pub mod error;
#[cfg(feature = "gltf")]
pub mod gltf_scene;
pub mod gpu;
pub mod gpu_scene;
pub mod image;
#[cfg(feature = "testing")]
pub mod kernel_bench;
pub mod light_image;
pub mod light_texture;
pub mod lighting;
mod passes;
mod pipelines;
pub mod readback;
pub mod renderer;
pub mod scene;
pub mod settings;
pub mod shaders;
pub mod tables;
pub mod timing;
pub mod tonemap;

pub use context::GpuContext;
pub use culling::TILED_LIGHT_THRESHOLD;
pub use error::{LightImageError, RenderError, SceneError};
#[cfg(feature = "gltf")]
pub use gltf_scene::GltfOptions;
pub use gpu_scene::GpuScene;
pub use image::{HdrImage, Image, Offscreen, check_output_path};
#[cfg(feature = "image-io")]
pub use image::{read_png, write_exr, write_png};
pub use lighting::{LightingOptions, LtcLighting};
pub use renderer::{FrameStats, Renderer};
pub use scene::{
    AreaLight, Camera, Instance, LightImage, LightTextureRef, Mesh, PbrMaterial, PointLight, Projection, Scene, Texture,
};
pub use settings::{DebugView, DiffuseModel, HdrFormat, LightLists, LightTextureFetch, RenderSettings, Shadows};
pub use shaders::PipelineKey;
pub use timing::PassTimings;
pub use tonemap::Tonemap;
