//! Symptom: a run resumed from its checkpoint diverged from the run that
//! never stopped, from the first step on; even the samples stored in
//! `checkpoint.json` read back with different bits (sample 0's `time`).
//! `serde_json` writes every f64 exactly (shortest round-trip digits) but,
//! without its `float_roundtrip` feature, parses decimals with a fast
//! best-effort algorithm that is off by one ulp for some inputs (e.g.
//! 9.335744933994957e-17 read back as 9.335744933994956e-17). Found by
//! `tests/determinism.rs`.
//!
//! Fixed by enabling `float_roundtrip` on the workspace's `serde_json`
//! dependency (root `Cargo.toml`, `[workspace.dependencies]`), so the program,
//! not just the tests, reads checkpoints exactly.

/// Checkpoints are JSON text: every f64 of the state must survive
/// `to_string` / `from_str` exactly, including the hard cases of decimal
/// parsing (long mantissas, subnormals, extremes).
#[test]
fn floats_round_trip_exactly_through_checkpoint_json() {
    // xorshift64*: seeded, no dependency on an RNG crate's API.
    let mut state = 0x9E37_79B9_7F4A_7C15_u64;
    let mut next = move || {
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        state.wrapping_mul(0x2545_F491_4F6C_DD1D)
    };
    let mut values: Vec<f64> = (0..200_000)
        .map(|_| f64::from_bits(next()))
        .filter(|x| x.is_finite())
        .collect();
    // Values of the size a state holds: positions, velocities, forces.
    values.extend((0..200_000).map(|_| (next() >> 11) as f64 / (1u64 << 53) as f64 * 40.0));
    values.extend((0..100_000).map(|_| ((next() >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 1e-3));
    values.extend([f64::MIN_POSITIVE, 5e-324, f64::MAX, -0.0, 0.1, 1.0 / 3.0]);
    let text = serde_json::to_string(&values).unwrap();
    let back: Vec<f64> = serde_json::from_str(&text).unwrap();
    let bad: Vec<(f64, f64)> = values
        .iter()
        .zip(&back)
        .filter(|(a, b)| a.to_bits() != b.to_bits())
        .map(|(a, b)| (*a, *b))
        .take(5)
        .collect();
    assert!(bad.is_empty(), "inexact JSON round trips, e.g. {bad:?}");
    // Through serde_json::Value too, as the checkpoint's `state` is stored.
    let value: serde_json::Value = serde_json::from_str(&text).unwrap();
    let back: Vec<f64> = serde_json::from_value(value).unwrap();
    assert!(
        values
            .iter()
            .zip(&back)
            .all(|(a, b)| a.to_bits() == b.to_bits()),
        "inexact round trip through serde_json::Value"
    );
}
