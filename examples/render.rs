//! Headless render of a glTF scene (the shipped default scene when none is given):
//!
//! ```text
//! cargo run --release --example render -- [scene.gltf] --out out.png [--exr out.exr]
//!     [--width 960 --height 540] [--horizon clip|sphere|sphere-analytic] [--exposure 0] [--cpu]
//!     [--shadows 4 [--denoise 3] [--accumulate 16]]
//! ```
//!
//! Renders on the GPU when an adapter exists; otherwise (or with `--cpu`) on the CPU through
//! ltc-core (rayon), and says so. Prints what it did and how long it took. Errors (no
//! adapter, a broken scene) are reported as messages, never panics.

use clap::{Parser, ValueEnum};
use ltc_core::HorizonMode;
use ltc_render::{RenderSettings, Scene};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

#[derive(Clone, Copy, Debug, ValueEnum)]
enum Horizon {
    /// Exact polygon clipping.
    Clip,
    /// Horizon-clipped sphere through the table (the paper's shaders).
    Sphere,
    /// Horizon-clipped sphere, analytic formula.
    SphereAnalytic,
}

#[derive(Parser, Debug)]
#[command(about = "Render a glTF scene with LTC polygon lights (headless)")]
struct Args {
    /// glTF scene; default: the shipped assets/scenes/default.gltf.
    scene: Option<PathBuf>,
    /// Output PNG (tone-mapped, sRGB).
    #[arg(long, default_value = "out.png")]
    out: PathBuf,
    /// Also write the linear HDR radiance as OpenEXR.
    #[arg(long)]
    exr: Option<PathBuf>,
    #[arg(long, default_value_t = 960)]
    width: u32,
    #[arg(long, default_value_t = 540)]
    height: u32,
    /// Horizon handling.
    #[arg(long, value_enum, default_value_t = Horizon::Clip)]
    horizon: Horizon,
    /// Exposure in EV stops.
    #[arg(long, default_value_t = 0.0)]
    exposure: f32,
    /// Render on the CPU even if a GPU is available.
    #[arg(long)]
    cpu: bool,
    /// Area-light shadows with this many shadow rays per pixel per light (every area light, by
    /// the ratio estimator; point lights cast hard shadows). Default: no shadows.
    #[arg(long)]
    shadows: Option<u32>,
    /// With --shadows: the denoiser's à-trous iterations (0: none).
    #[arg(long, default_value_t = 3)]
    denoise: u32,
    /// With --shadows: still frames averaged (temporal accumulation: the GPU renders this many
    /// frames and writes the last; the CPU draws as many samples).
    #[arg(long, default_value_t = 1)]
    accumulate: u32,
}

fn main() -> ExitCode {
    ltc_examples::exit_code(run())
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    ltc_examples::check_size(args.width, args.height)?;
    // Before any work: a render that cannot be written is not started.
    ltc_render::check_output_path(&args.out, &["png"])?;
    if let Some(exr) = &args.exr {
        ltc_render::check_output_path(exr, &["exr"])?;
    }
    let path = args.scene.clone().unwrap_or_else(ltc_examples::default_scene_path);
    let t = Instant::now();
    let scene = Scene::load_gltf(&path)?;
    println!(
        "loaded {} in {:.1} ms: {} instances, {} materials, {} textures, {} polygon lights",
        path.display(),
        t.elapsed().as_secs_f64() * 1e3,
        scene.instances.len(),
        scene.materials.len(),
        scene.textures.len(),
        scene.lights.len()
    );
    let settings = RenderSettings {
        horizon: match args.horizon {
            Horizon::Clip => HorizonMode::Clip,
            Horizon::Sphere => HorizonMode::SphereTable,
            Horizon::SphereAnalytic => HorizonMode::Sphere,
        },
        exposure_ev: args.exposure,
        gpu_timing: true,
        shadows: args.shadows.map(|samples_per_pixel| ltc_render::Shadows {
            samples_per_pixel,
            denoise: args.denoise,
            seed: 0,
            accumulate: args.accumulate,
        }),
        ..RenderSettings::default()
    };
    let backend = ltc_examples::Backend::new(args.cpu);
    println!("{}", backend.describe());
    let frame = backend.render(&scene, args.width, args.height, &settings)?;
    match (&frame.stats, backend.renderer()) {
        (Some(stats), Some(renderer)) => {
            println!(
                "rendered {}×{} on the GPU in {:.1} ms wall (scene upload {:.1} ms before it), key {:?}, {} draws, {:.1} lights/draw after culling, tables {:?}",
                args.width,
                args.height,
                frame.wall.as_secs_f64() * 1e3,
                frame.setup.as_secs_f64() * 1e3,
                stats.key,
                stats.draws,
                stats.mean_lights_per_draw,
                renderer.tables().format()
            );
            if let Some(g) = &stats.gpu {
                println!(
                    "GPU time {:.2} ms (shading {:.2} ms, tonemap {:.2} ms{})",
                    g.total_ms(),
                    g.shading_ms,
                    g.tonemap_ms,
                    g.cull_ms.map_or(String::new(), |c| format!(", tile culling {c:.2} ms"))
                        + &g.shadow_ms.map_or(String::new(), |c| format!(", shadow passes {c:.2} ms"))
                );
            }
            if stats.shadow_frames > 1 {
                println!(
                    "shadows: {} still frames averaged (the GPU time above is the last frame's)",
                    stats.shadow_frames
                );
            }
        }
        _ => println!("rendered {}×{} on the CPU in {:.1} ms", args.width, args.height, frame.wall.as_secs_f64() * 1e3),
    }
    let (ldr, hdr) = (frame.ldr, frame.hdr);
    ltc_render::write_png(&args.out, &ldr)?;
    println!("wrote {}", args.out.display());
    if let Some(exr) = &args.exr {
        ltc_render::write_exr(exr, &hdr)?;
        println!("wrote {}", exr.display());
    }
    Ok(())
}
