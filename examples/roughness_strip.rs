//! The same light on the same floor at four roughness values, side by side — the LTC's
//! signature: a polygonal light's reflection stretches and blurs as the surface gets rougher,
//! keeping its sharp outline at low roughness:
//!
//! ```text
//! cargo run --release --example roughness_strip -- --out docs/roughness.png [--roughness 0.05,0.15,0.3,0.5]
//!     [--width 320 --height 360] [--cpu]
//! ```
//!
//! The scene is built here: a glossy black dielectric floor (uniform roughness, the only thing
//! that changes between the panels) and one tall rectangular light standing on it, facing the
//! camera, seen from low down so the reflection runs towards the viewer. GPU through wgpu, the
//! CPU path (ltc-core) without an adapter, as `render`.

use clap::Parser;
use glam::{Mat4, Vec3};
use ltc_render::{Camera, Mesh, PbrMaterial, RenderSettings, Scene};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(about = "One light on a glossy floor at several roughness values, side by side")]
struct Args {
    /// Output PNG.
    #[arg(long, default_value = "roughness.png")]
    out: PathBuf,
    /// Roughness of each panel (perceptual, α = roughness²), left to right.
    #[arg(long, value_delimiter = ',', default_values_t = [0.05, 0.15, 0.3, 0.5])]
    roughness: Vec<f32>,
    /// Width of one panel.
    #[arg(long, default_value_t = 320)]
    width: u32,
    /// Height of one panel.
    #[arg(long, default_value_t = 360)]
    height: u32,
    /// Render on the CPU even if a GPU is available.
    #[arg(long)]
    cpu: bool,
}

/// The strip's scene with the floor at `roughness`.
fn scene(roughness: f32) -> Result<Scene, ltc_core::LtcError> {
    let mut s = Scene::new(&format!("roughness {roughness}"));
    let floor = Mesh::floor(6.0);
    let mesh = s.add_mesh(floor);
    let material =
        s.add_material(PbrMaterial { name: "floor".into(), ..PbrMaterial::new(Vec3::splat(0.03), 0.0, roughness) });
    s.add_instance(mesh, material, Mat4::IDENTITY);
    // 0.6 wide, 1.6 tall, standing just above the floor 3 m in front of the camera, facing it
    // (+z): counter-clockwise seen from +z.
    s.add_rect_light(Vec3::new(0.0, 0.85, -1.5), Vec3::X * 0.3, Vec3::Y * 0.8, Vec3::new(8.0, 7.4, 6.6), false)?;
    s.camera = Some(Camera::look_at(Vec3::new(0.0, 0.9, 3.0), Vec3::new(0.0, 0.35, -1.5), Vec3::Y, 0.8));
    Ok(s)
}

fn main() -> ExitCode {
    ltc_examples::exit_code(run())
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    ltc_examples::check_size(args.width, args.height)?;
    if args.roughness.is_empty() || args.roughness.iter().any(|r| !(0.0..=1.0).contains(r)) {
        return Err("--roughness takes values in [0, 1], comma-separated".into());
    }
    ltc_render::check_output_path(&args.out, &["png"])?;
    let backend = ltc_examples::Backend::new(args.cpu);
    println!("{}", backend.describe());
    let settings = RenderSettings { show_lights: true, ..RenderSettings::default() };
    let mut panels = Vec::new();
    for &r in &args.roughness {
        let frame = backend.render(&scene(r)?, args.width, args.height, &settings)?;
        println!("roughness {r:.2}: {}×{} in {:.1} ms", args.width, args.height, frame.wall.as_secs_f64() * 1e3);
        panels.push(frame.ldr);
    }
    ltc_render::write_png(&args.out, &ltc_examples::side_by_side(&panels, 4))?;
    println!("wrote {}", args.out.display());
    Ok(())
}
