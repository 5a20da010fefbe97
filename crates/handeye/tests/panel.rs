//! The benchmark panel's claims, on a smaller panel than the one in `docs/calibration.md`.
//!
//! On clean data the default method's median errors beat every baseline's;
//! with 20 % gross outliers it stays within 2x of its clean error while the
//! closed forms fail.

use reachline_handeye::Method;
use reachline_handeye::panel::run_cell;
use reachline_handeye::synthetic::Scenario;

const TRIALS: u64 = 16;

#[test]
fn default_beats_the_baselines_on_clean_data_and_survives_outliers() {
    let clean = Scenario { pairs: 30, rot_noise_deg: 0.5, trans_noise_m: 0.003, outlier_fraction: 0.0 };
    let dirty = Scenario { outlier_fraction: 0.2, ..clean };
    let c = run_cell(&clean, TRIALS, 4242);
    let d = run_cell(&dirty, TRIALS, 4242);
    let get =
        |cell: &reachline_handeye::panel::Cell, m: Method| cell.errors.iter().find(|e| e.method == m).unwrap().clone();
    let ours = get(&c, Method::Reachline);
    for m in [Method::Tsai, Method::Park, Method::Daniilidis] {
        let b = get(&c, m);
        println!(
            "clean {m}: {:.3} deg {:.2} mm; reachline {:.3} deg {:.2} mm",
            b.rotation_deg,
            b.translation_m * 1e3,
            ours.rotation_deg,
            ours.translation_m * 1e3
        );
        assert!(ours.rotation_deg < b.rotation_deg && ours.translation_m < b.translation_m, "{m}: {b:?} vs {ours:?}");
    }
    let ours_dirty = get(&d, Method::Reachline);
    println!("20% outliers: reachline {:.3} deg {:.2} mm", ours_dirty.rotation_deg, ours_dirty.translation_m * 1e3);
    assert!(ours_dirty.rotation_deg < 2.0 * ours.rotation_deg && ours_dirty.translation_m < 2.0 * ours.translation_m);
    for m in [Method::Tsai, Method::Park, Method::Daniilidis] {
        let b = get(&d, m);
        println!("20% outliers {m}: {:.3} deg {:.2} mm", b.rotation_deg, b.translation_m * 1e3);
        assert!(
            b.rotation_deg > 5.0 * ours_dirty.rotation_deg || b.translation_m > 5.0 * ours_dirty.translation_m,
            "{m}: {b:?}"
        );
    }
}
