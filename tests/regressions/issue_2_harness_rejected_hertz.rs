//! Symptom: the potential harness rejected the shipped `Hertzian` potential
//! just inside contact (r = 0.9998 d): its tolerance assumed the central
//! difference has no truncation error, true for piecewise-quadratic
//! potentials but not for Hertz, whose third derivative diverges at contact.
//! Found by `tests/potential_harness.rs`.
//!
//! Fixed in `harness::check_force_is_minus_gradient`: the truncation error is
//! estimated from a second difference at step 2h (Richardson) and allowed for.

use rheodisk::potential::{Hertzian, harness};

#[test]
fn hertz_passes_the_gradient_check_next_to_contact() {
    let p = Hertzian::new(1.0).unwrap();
    for k in 1..200 {
        let r = 1.0 - k as f64 * 1e-6;
        harness::check_force_is_minus_gradient(&p, r, 1.0).unwrap();
    }
}
