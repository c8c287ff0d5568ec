//! The committed default tables are what the fitter bakes, the bake is deterministic across
//! thread counts, the exports round-trip, and the CLI rejects bad arguments.

use ltc_core::{LtcTable, TableBrdf};
use ltc_fit::export::{ExrPrecision, read_f32_pair, write_exr, write_f32_pair, write_previews};
use ltc_fit::{FitConfig, bake};
use std::process::Command;

#[test]
fn committed_defaults_are_what_the_fitter_bakes() {
    // Full size (64²): ~4 s per table on 2 cores with the optimized test profile.
    for (kind, bytes) in [
        (TableBrdf::Ggx, ltc_core::defaults::ggx_bytes()),
        (TableBrdf::DisneyDiffuse, &ltc_core::defaults::disney_diffuse().to_bytes()[..]),
    ] {
        let baked = bake(kind, &FitConfig::default(), &|_| {});
        assert!(
            baked.table.to_bytes() == bytes,
            "crates/ltc-core/tables/*_64.ltct is stale for {}: regenerate with \
             `cargo run --release -p ltc-fit -- --brdf {} --out crates/ltc-core/tables`",
            kind.name(),
            if kind == TableBrdf::Ggx { "ggx" } else { "disney" }
        );
    }
}

#[test]
fn same_bytes_on_any_thread_count() {
    let cfg = FitConfig { size: 8, samples: 256, ..FitConfig::default() };
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let three = rayon::ThreadPoolBuilder::new().num_threads(3).build().unwrap();
    let a = one.install(|| bake(TableBrdf::Ggx, &cfg, &|_| {})).table.to_bytes();
    let b = three.install(|| bake(TableBrdf::Ggx, &cfg, &|_| {})).table.to_bytes();
    assert_eq!(a, b);
}

#[test]
fn fitted_cells_are_sane() {
    let baked = bake(TableBrdf::Ggx, &FitConfig { size: 16, samples: 512, ..FitConfig::default() }, &|_| {});
    for c in &baked.cells {
        assert!(c.inv_packed.iter().all(|v| v.is_finite()));
        // The albedo of GGX with height-correlated Smith lies in (0, 1]; the MC moments carry
        // ~1e-3 noise at 2048 stratified samples.
        assert!(c.albedo > 0.0 && c.albedo <= 1.0 + 2e-3, "{c:?}");
        // The renormalized norm divides by the LTC's mass above the horizon (in (0, 1]).
        assert!(c.norm >= c.albedo * (1.0 - 1e-12));
        assert!(c.error.is_finite() && c.error >= 0.0);
    }
    // Normal incidence, rough: the fitted lobe is close to the BRDF (relative L1 < 10%).
    assert!(baked.cells[15].error < 0.1, "{:?}", baked.cells[15]);
}

#[test]
fn exports_round_trip() {
    let dir = std::env::temp_dir().join(format!("ltc-fit-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let t = ltc_core::defaults::ggx();
    write_f32_pair(t, &dir).unwrap();
    let back = read_f32_pair(&dir, TableBrdf::Ggx).unwrap();
    assert_eq!(back.inv_plane(), t.inv_plane());
    for (a, b) in back.mag_plane().iter().zip(t.mag_plane()) {
        assert_eq!([a[0], a[1], a[3]], [b[0], b[1], b[3]]);
        assert_eq!(a[2], 0.0, "the interop layout's third channel is 0");
    }
    assert_eq!(std::fs::metadata(dir.join("ltc_1.f32")).unwrap().len(), 64 * 64 * 16);
    let [e1, _e2] = write_exr(t, &dir, "ggx", ExrPrecision::F32).unwrap();
    let img = exr::prelude::read_first_rgba_layer_from_file(
        &e1,
        |res, _| vec![[0.0f32; 4]; res.width() * res.height()],
        |px: &mut Vec<[f32; 4]>, pos, (r, g, b, a): (f32, f32, f32, f32)| px[pos.y() * 64 + pos.x()] = [r, g, b, a],
    )
    .unwrap();
    assert_eq!(img.layer_data.channel_data.pixels, t.inv_plane());
    write_exr(t, &dir, "ggx_f16", ExrPrecision::F16).unwrap();
    // Deterministic bytes for a table of several 64² tiles, written twice.
    let big = LtcTable::identity(TableBrdf::Ggx, 130);
    let [a, _] = write_exr(&big, &dir, "big_a", ExrPrecision::F32).unwrap();
    let [b, _] = write_exr(&big, &dir, "big_b", ExrPrecision::F32).unwrap();
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap(), "two writes of one table differ");
    let previews = write_previews(t, &dir.join("preview"), "ggx").unwrap();
    assert_eq!(previews.len(), 8);
    assert!(previews.iter().all(|(p, _, _)| p.exists()));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn corrupt_interop_files_are_rejected() {
    let dir = std::env::temp_dir().join(format!("ltc-fit-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("ltc_1.f32"), vec![0u8; 48]).unwrap();
    std::fs::write(dir.join("ltc_2.f32"), vec![0u8; 48]).unwrap();
    assert!(read_f32_pair(&dir, TableBrdf::Ggx).is_err());
    std::fs::remove_dir_all(&dir).ok();
    let _ = LtcTable::identity(TableBrdf::Ggx, 2);
}

#[test]
fn cli_bakes_and_rejects_bad_arguments() {
    let exe = env!("CARGO_BIN_EXE_ltc-fit");
    let bad = Command::new(exe).args(["--size", "1", "--out", "/tmp/x"]).output().unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--size"));
    let bad = Command::new(exe).args(["--brdf", "phong", "--out", "/tmp/x"]).output().unwrap();
    assert!(!bad.status.success());
    let dir = std::env::temp_dir().join(format!("ltc-fit-cli-{}", std::process::id()));
    let ok = Command::new(exe)
        .args(["--size", "4", "--samples", "64", "--quiet", "--format", "binary,f32-pair", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(ok.status.success(), "{}", String::from_utf8_lossy(&ok.stderr));
    let t = LtcTable::from_bytes(&std::fs::read(dir.join("ggx_4.ltct")).unwrap()).unwrap();
    assert_eq!(t.size(), 4);
    assert!(dir.join("ltc_2.f32").exists());
    // An output path that is a file: a clear error, non-zero exit, no panic.
    let file = dir.join("ggx_4.ltct");
    let clash = Command::new(exe).args(["--size", "2", "--quiet", "--out"]).arg(&file).output().unwrap();
    assert!(!clash.status.success());
    let err = String::from_utf8_lossy(&clash.stderr);
    assert!(err.contains("ltc-fit: error") && !err.contains("panicked"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}
