//! Prints the hand-eye benchmark panel as the markdown table in `docs/calibration.md`.
//!
//! `cargo run --release -p reachline-handeye --example panel [TRIALS]`

fn main() {
    let trials: u64 = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(200);
    let cells: Vec<_> = reachline_handeye::panel::standard_scenarios()
        .iter()
        .map(|s| {
            eprintln!(
                "{} poses, {}°/{} mm, {:.0}% outliers ...",
                s.pairs,
                s.rot_noise_deg,
                s.trans_noise_m * 1e3,
                s.outlier_fraction * 100.0
            );
            reachline_handeye::panel::run_cell(s, trials, 1000)
        })
        .collect();
    println!("Median error of X_GC over {trials} seeds per row: rotation (deg) / translation (mm).\n");
    print!("{}", reachline_handeye::panel::markdown(&cells));
    println!(
        "\nThe default method's median over the best closed form's (below 1 is better), clean rows, 95 % paired bootstrap over the seeds (2000 resamples):\n"
    );
    print!("{}", reachline_handeye::panel::margin_markdown(&cells, 2000));
}
