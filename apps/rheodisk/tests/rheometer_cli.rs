//! `rheodisk sweep rheometer-quick --plan` lists the preset's protocol
//! points with their drives and cost, and runs nothing.

use std::process::Command;

#[test]
fn the_rheometer_preset_plan_lists_its_protocol_points() {
    let out_dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("rheometer-plan");
    let _ = std::fs::remove_dir_all(&out_dir);
    let out = Command::new(env!("CARGO_BIN_EXE_rheodisk"))
        .args(["sweep", "rheometer-quick", "--plan", "--out"])
        .arg(&out_dir)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("41 points in 41 chains"), "{text}");
    assert!(
        text.contains("phi0.82_u0.002_N256_s1_osc_g1e-4_w0.006283185307179587_c4")
            && text.contains("oscillation gamma_0 = 1e-4, omega = 6.2832e-3 (period 1.0000e3)"),
        "{text}"
    );
    assert!(text.contains("creep sigma_0 = 2e-4 for time 1e4"), "{text}");
    assert!(
        text.contains("start-up at gammadot = 1e-3 to strain 1.5"),
        "{text}"
    );
    assert!(!text.contains("strain tiers"), "no steady grids: {text}");
    assert!(!out_dir.exists(), "--plan writes nothing");
}
