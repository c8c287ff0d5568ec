//! The egui demo: real-time LTC polygon lights with a Monte Carlo reference.
//!
//! ```text
//! cargo run --release --example demo -- [scene.gltf]
//! cargo run --release --example demo -- --screenshot docs/demo.png [--size 1280x720] [--view ltc|ground-truth|error]
//! ```
//!
//! `--screenshot` renders the whole UI offscreen (egui_kittest's wgpu renderer, no window or
//! display needed), writes a PNG and exits. See the `ltc_demo` crate docs for the controls.

use clap::{Parser, ValueEnum};
use eframe::egui;
use ltc_demo::{DemoApp, Options, ViewMode, wgpu_setup};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Clone, Copy, Debug, ValueEnum)]
enum View {
    Ltc,
    GroundTruth,
    Error,
}

#[derive(Parser, Debug)]
#[command(about = "Interactive LTC polygon-light demo (eframe + wgpu)")]
struct Args {
    /// glTF scene; default: the shipped assets/scenes/default.gltf.
    scene: Option<PathBuf>,
    /// Render the UI offscreen into this PNG and exit.
    #[arg(long)]
    screenshot: Option<PathBuf>,
    /// Window / screenshot size in points, WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x760")]
    size: String,
    /// Initial view.
    #[arg(long, value_enum, default_value_t = View::Ltc)]
    view: View,
    /// With --screenshot of a reference view: Monte Carlo passes to wait for.
    #[arg(long, default_value_t = 8)]
    passes: u32,
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let (w, h) = args
        .size
        .split_once('x')
        .and_then(|(w, h)| Some((w.parse::<f32>().ok()?, h.parse::<f32>().ok()?)))
        .filter(|(w, h)| *w >= 64.0 && *h >= 64.0)
        .ok_or("--size must be WIDTHxHEIGHT, at least 64x64")?;
    let view = match args.view {
        View::Ltc => ViewMode::Ltc,
        View::GroundTruth => ViewMode::GroundTruth,
        View::Error => ViewMode::Error,
    };
    let options = Options { scene: args.scene.clone(), view: Some(view), ..Options::default() };
    if let Some(out) = &args.screenshot {
        return screenshot(out, egui::vec2(w, h), options, args.passes);
    }
    let native = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default().with_inner_size([w, h]).with_title("ltc demo"),
        renderer: eframe::Renderer::Wgpu,
        wgpu_options: egui_wgpu::WgpuConfiguration { wgpu_setup: wgpu_setup(), ..Default::default() },
        ..Default::default()
    };
    eframe::run_native("ltc demo", native, Box::new(move |cc| Ok(Box::new(DemoApp::new(cc, options)))))?;
    Ok(())
}

fn screenshot(
    out: &std::path::Path,
    size: egui::Vec2,
    options: Options,
    passes: u32,
) -> Result<(), Box<dyn std::error::Error>> {
    let view = options.view;
    let mut harness = egui_kittest::Harness::builder()
        .with_size(size)
        .wgpu_setup(wgpu_setup())
        .build_eframe(move |cc| DemoApp::new(cc, options));
    harness.run_steps(4);
    if view != Some(ViewMode::Ltc) {
        let start = std::time::Instant::now();
        while harness.state().reference_images().is_none_or(|i| i.passes < passes) {
            if start.elapsed().as_secs() > 300 {
                return Err("the Monte Carlo reference did not finish in 5 minutes".into());
            }
            std::thread::sleep(std::time::Duration::from_millis(50));
            harness.step();
        }
        harness.run_steps(2);
    }
    let image = harness.render()?;
    let (width, height) = image.dimensions();
    let img = ltc_render::Image { width, height, rgba8: image.into_raw() };
    ltc_render::write_png(out, &img)?;
    println!("wrote {} ({width}×{height})", out.display());
    if let Some(s) = harness.state().frame_stats() {
        println!("last frame: {:?}", s.gpu);
    }
    Ok(())
}
