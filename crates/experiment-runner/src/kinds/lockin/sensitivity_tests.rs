//! Tests of `sensitivity` (kept beside it so that the module stays one job: the code).

use super::*;

fn row(sigma: f64, offset: [f64; 2], error: [f64; 2], tolerance: f64) -> TrialRow {
    TrialRow {
        estimator: "e".into(),
        terrain: "thesis".into(),
        sigma_in: sigma,
        offset_dx_in: offset[0],
        offset_dy_in: offset[1],
        error_dx_in: error[0],
        error_dy_in: error[1],
        locked_in: locked_in(error, tolerance),
        ..TrialRow::default()
    }
}

#[test]
fn each_tolerance_recounts_the_locks_and_leaves_out_the_starts_within_it() {
    let rows = vec![
        row(6.0, [10.0, 0.0], [0.0, 0.0], 3.0),   // zero error
        row(6.0, [10.0, 5.0], [0.4, -0.2], 3.0),  // within 0.5
        row(6.0, [-20.0, 1.0], [2.5, 0.0], 3.0),  // within 3 only
        row(6.0, [2.0, 1.0], [2.0, 1.0], 3.0),    // started within 3: never moved
        row(6.0, [30.0, 30.0], [12.0, 6.0], 3.0), // not locked
    ];
    let t = tolerance_rows(&rows, &[0.0, 0.5, 3.0]);
    let got: Vec<(f64, u64, u64, u64)> =
        t.iter().map(|r| (r.tolerance_in, r.started_within, r.trials, r.locked_trials)).collect();
    assert_eq!(got, vec![(0.0, 0, 5, 1), (0.5, 0, 5, 2), (3.0, 1, 4, 3)]);
    assert_eq!(t[2].lock_rate, 0.75);
    assert!(t[2].wilson_lo < 0.75 && t[2].wilson_hi > 0.75);
}

#[test]
fn residues_are_taken_modulo_the_cell_and_negative_offsets_wrap() {
    let rows = vec![
        row(6.0, [9.0, 0.0], [9.0, 0.0], 3.0),
        row(6.0, [-3.0, 12.0], [0.0, 0.0], 3.0), // -3 mod 6 = 3, 12 mod 6 = 0: the same bin
        row(6.0, [6.5, -5.5], [0.0, 0.0], 3.0),  // (0.5, 0.5): bin (0, 0)
        row(6.0, [1.0, 1.0], [0.0, 0.0], 3.0),   // within the tolerance: left out
    ];
    let r = residue_rows(&rows, 6.0, 3.0);
    let got: Vec<(f64, f64, u64, u64)> =
        r.iter().map(|r| (r.residue_x_in, r.residue_y_in, r.trials, r.locked_trials)).collect();
    assert_eq!(got, vec![(0.0, 0.0, 1, 1), (3.0, 0.0, 2, 1)]);
    assert!(r.iter().all(|r| r.bin_in == 1.0));
}

#[test]
fn bands_split_by_the_start_s_distance() {
    let rows = vec![
        row(6.0, [4.0, 3.0], [0.0, 0.0], 3.0),   // 5 in
        row(6.0, [0.0, 7.0], [9.0, 0.0], 3.0),   // 7 in
        row(6.0, [-8.0, 6.0], [0.0, 0.0], 3.0),  // 10 in
        row(12.0, [-8.0, 6.0], [0.0, 0.0], 3.0), // another sigma
    ];
    let b = band_rows(&rows, 6.0, 3.0);
    let got: Vec<(f64, f64, f64, u64, u64)> =
        b.iter().map(|r| (r.sigma_in, r.from_in, r.to_in, r.trials, r.locked_trials)).collect();
    assert_eq!(got, vec![(6.0, 0.0, 6.0, 1, 1), (6.0, 6.0, 12.0, 2, 1), (12.0, 6.0, 12.0, 1, 1)]);
}
