//! ltc's area lights inside someone else's wgpu renderer: a minimal app with its own mesh,
//! pipeline and WGSL, lit through `ltc_render::LtcLighting` (the app: `ltc_examples::byo`):
//!
//! ```text
//! cargo run --release --example byo_pipeline -- --out byo.png [--width 640 --height 360]
//! ```

use clap::Parser;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(about = "A minimal wgpu app of its own, lit by ltc's LtcLighting layer (headless)")]
struct Args {
    /// Output PNG (ACES tone-mapped, sRGB).
    #[arg(long, default_value = "byo.png")]
    out: PathBuf,
    #[arg(long, default_value_t = 640)]
    width: u32,
    #[arg(long, default_value_t = 360)]
    height: u32,
}

fn main() -> ExitCode {
    ltc_examples::exit_code(run())
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    ltc_examples::check_size(args.width, args.height)?;
    ltc_render::check_output_path(&args.out, &["png"])?;
    let gpu = ltc_render::GpuContext::new_headless()?;
    println!("GPU: {}", gpu.describe());
    let t = std::time::Instant::now();
    let hdr = ltc_examples::byo::render(&gpu.device, &gpu.queue, &ltc_examples::byo::scene(), args.width, args.height)?;
    println!(
        "rendered {}×{} in {:.1} ms (own pipeline + LtcLighting)",
        args.width,
        args.height,
        t.elapsed().as_secs_f64() * 1e3
    );
    ltc_render::write_png(&args.out, &hdr.to_ldr(ltc_render::Tonemap::Aces, 0.0))?;
    println!("wrote {}", args.out.display());
    Ok(())
}
