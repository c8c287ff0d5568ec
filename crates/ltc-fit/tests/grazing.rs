//! Where the default scene's shadowed floor pixels get their LTC error (docs/ACCURACY.md,
//! *Image-level error on the default scene*): a light on the viewer's side of a glossy surface
//! seen at a grazing angle, which GGX reflects almost nothing of and the LTC reflects several
//! times that. This asks whether the table's interpolation or the fit itself is the cause.
//!
//! `cargo test -p ltc-fit --test grazing -- --nocapture` (under a second: one GGX ground truth
//! and 41 cell fits per objective).

use glam::DVec3;
use ltc_core::brdf::{Ggx, view_dir};
use ltc_core::ground_truth::polygon_integral;
use ltc_core::table::TableBrdf;
use ltc_core::{Ltc, LtcF64};
use ltc_fit::{FitConfig, Objective, fit::fit_at};

/// The default scene's overhead light in the shading frame of floor pixel (158, 64) of the
/// 240×135 study (view cosine and texture-mapped roughness of that pixel): printed from
/// `ltc_render::cpu`'s shading point, its view along +x.
const ROUGHNESS: f64 = 0.329_956_17;
const COS_THETA: f64 = 0.136_775_27;
const OVERHEAD: [[f64; 3]; 4] = [
    [4.492_705_3, -3.035_119, 2.6],
    [3.515_407, -3.246_986_2, 2.6],
    [2.667_938_7, 0.662_207_37, 2.6],
    [3.645_237_2, 0.874_074_46, 2.6],
];

/// `∫ D` over the polygon (above both horizons here) × the lobe's norm.
fn lobe_integral(inv_packed: [f64; 4], norm: f64, v: &[DVec3]) -> f64 {
    let inv = Ltc::inverse_from_packed(inv_packed.map(|x| x as f32)).as_dmat3();
    LtcF64::from_inverse(inv).expect("a fitted LTC is invertible").integrate(v) * norm
}

#[test]
fn grazing_backscatter_is_the_fit_not_the_table() {
    let v: Vec<DVec3> = OVERHEAD.iter().map(|a| DVec3::from_array(*a)).collect();
    let wo = view_dir(COS_THETA);
    let gt = polygon_integral(&Ggx::from_roughness(ROUGHNESS), wo, &v, 1 << 20, 9);
    let t = ltc_core::defaults::ggx().sample(ROUGHNESS as f32, COS_THETA as f32);
    let table = lobe_integral(t.inv.map(f64::from), f64::from(t.norm), &v);
    println!("GGX (F = 1): {:.6} ± {:.6}", gt.value, gt.std_error);
    println!("shipped 64² table, bilinear: {table:.6} ({:.2}× GGX)", table / gt.value);
    for objective in [Objective::MassMatched, Objective::L3] {
        // Fitted at the pixel's own (roughness, cosine), warm-started down from normal incidence
        // as the baker's columns are.
        let cfg = FitConfig { objective, ..FitConfig::default() };
        let steps = 40;
        let (mut warm, mut fit) = (None, None);
        for k in 0..=steps {
            let c = 1.0 - (1.0 - COS_THETA) * f64::from(k) / f64::from(steps);
            let f = fit_at(TableBrdf::Ggx, &cfg, ROUGHNESS, c, warm, 1);
            warm = Some(f.params);
            fit = Some(f);
        }
        let f = fit.expect("fitted");
        let direct = lobe_integral(f.inv_packed, f.norm, &v);
        println!(
            "{objective:?} fit at the pixel's own cell: {direct:.6} ({:.2}× GGX), the lobe's relative L1 error {:.1}%",
            direct / gt.value,
            100.0 * f.error
        );
        if objective == Objective::MassMatched {
            // The shipped table is this objective's fit: its bilinear lookup between cells gives
            // what a fit at the pixel's own cell gives (the cells 1/63 apart in roughness and in
            // √(1 − cos θ) vary smoothly here), so the table's resolution is not the cause.
            assert!((table - direct).abs() < 0.05 * direct, "table {table} against a direct fit {direct}");
        }
    }
}
