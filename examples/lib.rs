//! Shared helpers for the headless ltc examples (`render`, `roughness_strip`,
//! `make_default_scene`, `byo_pipeline` — whose app is [`byo`]) and the egui demo (the `ltc-demo` package, which depends on this crate
//! for [`default_scene_path`]).

pub mod byo;

use ltc_render::{FrameStats, GpuContext, HdrImage, Image, RenderError, RenderSettings, Renderer, Scene};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// The examples' `main`: `run`'s error printed as `error: …` (no backtrace), exit status 1.
#[must_use]
pub fn exit_code(run: Result<(), Box<dyn std::error::Error>>) -> std::process::ExitCode {
    match run {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}

/// `Err` unless both sides of an image are positive (the examples' `--width`/`--height`).
///
/// # Errors
/// A message naming the flags.
pub fn check_size(width: u32, height: u32) -> Result<(), Box<dyn std::error::Error>> {
    if width == 0 || height == 0 {
        return Err("--width and --height must be positive".into());
    }
    Ok(())
}

/// The shipped default scene, `assets/scenes/default.gltf`.
#[must_use]
pub fn default_scene_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets/scenes/default.gltf")
}

/// Where the examples render: the GPU through wgpu, or the CPU through ltc-core when there is
/// no adapter, the device cannot run the renderer (a WebGL2-class device), or `--cpu` asked.
pub enum Backend {
    /// wgpu's adapter and the renderer made on it.
    Gpu(Box<(GpuContext, Renderer)>),
    /// `ltc_render::cpu::render` (rayon, one ray per pixel).
    Cpu,
}

/// One rendered frame.
pub struct Rendered {
    /// Tone-mapped, sRGB.
    pub ldr: Image,
    /// Linear radiance.
    pub hdr: HdrImage,
    /// The renderer's statistics (GPU only).
    pub stats: Option<FrameStats>,
    /// `prepare` (scene upload) on the GPU; zero on the CPU.
    pub setup: Duration,
    /// The frame itself, wall clock (with every frame an accumulation renders before it).
    pub wall: Duration,
}

impl Backend {
    /// The GPU when there is one the renderer can use, else the CPU; says why on stdout when it
    /// falls back (never panics: every failure is a message and the CPU path).
    #[must_use]
    pub fn new(force_cpu: bool) -> Self {
        if force_cpu {
            return Self::Cpu;
        }
        let gpu = match GpuContext::new_headless() {
            Ok(g) => g,
            Err(e) => {
                println!("{e}; rendering on the CPU through ltc-core instead");
                return Self::Cpu;
            }
        };
        match Renderer::new(&gpu.device, &gpu.queue) {
            Ok(renderer) => Self::Gpu(Box::new((gpu, renderer))),
            Err(e @ RenderError::Unsupported { .. }) => {
                println!("{e}; rendering on the CPU through ltc-core instead");
                Self::Cpu
            }
            Err(e) => {
                println!("GPU renderer failed ({e}); rendering on the CPU through ltc-core instead");
                Self::Cpu
            }
        }
    }

    /// What renders, in words.
    #[must_use]
    pub fn describe(&self) -> String {
        match self {
            Self::Gpu(g) => format!("GPU: {}", g.0.describe()),
            Self::Cpu => format!(
                "CPU: ltc-core, {} threads",
                std::thread::available_parallelism().map_or(1, std::num::NonZero::get)
            ),
        }
    }

    /// Renders `scene` at `width × height`; with [`RenderSettings::shadows`], the scene's BVH is
    /// uploaded first on the GPU (its time counts as setup); the CPU draws the same samples.
    ///
    /// # Errors
    /// The scene's or the renderer's [`RenderError`].
    pub fn render(
        &self,
        scene: &Scene,
        width: u32,
        height: u32,
        settings: &RenderSettings,
    ) -> Result<Rendered, RenderError> {
        match self {
            Self::Gpu(g) => {
                let renderer = &g.1;
                let t = Instant::now();
                let mut prepared = renderer.prepare(scene)?;
                if settings.shadows.is_some() {
                    renderer.prepare_shadows(&mut prepared, scene)?;
                }
                let setup = t.elapsed();
                let t = Instant::now();
                // Still frames that temporal accumulation averages into the last one.
                for _ in 1..settings.shadows.map_or(1, |s| s.accumulate.max(1)) {
                    renderer.render_offscreen(&prepared, width, height, settings)?;
                }
                let frame = renderer.render_offscreen(&prepared, width, height, settings)?;
                Ok(Rendered { ldr: frame.ldr, hdr: frame.hdr, stats: Some(frame.stats), setup, wall: t.elapsed() })
            }
            Self::Cpu => {
                let t = Instant::now();
                let hdr = ltc_render::cpu::render(scene, width, height, settings)?;
                let wall = t.elapsed();
                Ok(Rendered {
                    ldr: hdr.to_ldr(settings.tonemap, settings.exposure_ev),
                    hdr,
                    stats: None,
                    setup: Duration::ZERO,
                    wall,
                })
            }
        }
    }

    /// The GPU renderer, if rendering on the GPU.
    #[must_use]
    pub fn renderer(&self) -> Option<&Renderer> {
        match self {
            Self::Gpu(g) => Some(&g.1),
            Self::Cpu => None,
        }
    }
}

/// `images` side by side, left to right, `gap` black pixels between them (all of one height).
///
/// # Panics
/// If the images differ in height (a bug in the caller).
#[must_use]
pub fn side_by_side(images: &[Image], gap: u32) -> Image {
    let height = images.first().map_or(0, |i| i.height);
    assert!(images.iter().all(|i| i.height == height), "side_by_side: images of different heights");
    let width = images.iter().map(|i| i.width).sum::<u32>() + gap * images.len().saturating_sub(1) as u32;
    let mut rgba8 = vec![0u8; (width * height * 4) as usize];
    for a in rgba8.chunks_exact_mut(4) {
        a[3] = 255;
    }
    let mut x0 = 0;
    for im in images {
        for y in 0..im.height {
            let src = &im.rgba8[(y * im.width * 4) as usize..((y + 1) * im.width * 4) as usize];
            let at = ((y * width + x0) * 4) as usize;
            rgba8[at..at + src.len()].copy_from_slice(src);
        }
        x0 += im.width + gap;
    }
    Image { width, height, rgba8 }
}
