//! Extended XYZ: exact round trips, appending after a torn tail, errors.

use crate::common;

use common::sample_frame;
use rheodisk_traj::{Frame, TrajError, XyzWriter, parse_xyz, read_xyz};
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rheodisk-traj-xyz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn frames() -> Vec<Frame> {
    let mut out: Vec<Frame> = (1..=4).map(|s| sample_frame(20, s, true)).collect();
    out[1].vel = None;
    out[2].contacts = None;
    out[3].type_names.push("wall".into());
    out
}

#[test]
fn round_trip_is_exact() {
    let path = tmp("round.xyz");
    let frames = frames();
    let mut w = XyzWriter::create(&path).unwrap();
    for f in &frames {
        w.write_frame(f).unwrap();
    }
    drop(w);
    assert_eq!(read_xyz(&path).unwrap(), frames);
    let text = std::fs::read_to_string(&path).unwrap();
    let comment = text.lines().nth(1).unwrap();
    assert!(comment.starts_with("Lattice=\""), "{comment}");
    assert!(
        comment.contains("Properties=species:S:1:pos:R:3:radius:R:1"),
        "{comment}"
    );
    assert!(comment.contains(" strain="), "{comment}");
}

#[test]
fn positions_outside_the_cell_are_written_wrapped() {
    let f = sample_frame(30, 2, false);
    let path = tmp("wrapped.xyz");
    let mut w = XyzWriter::create(&path).unwrap();
    w.write_frame(&f).unwrap();
    drop(w);
    let g = &read_xyz(&path).unwrap()[0];
    for (p, q) in f.pos.iter().zip(&g.pos) {
        assert_eq!(f.wrap_into_cell(*p), *q);
    }
}

#[test]
fn append_drops_a_torn_tail_and_reader_ignores_it() {
    let frames = frames();
    let path = tmp("full.xyz");
    let mut w = XyzWriter::create(&path).unwrap();
    for f in &frames[..3] {
        w.write_frame(f).unwrap();
    }
    drop(w);
    let full = std::fs::read(&path).unwrap();
    let two: usize = {
        let t = std::str::from_utf8(&full).unwrap();
        // Byte offset after frame 2: 2 x (N + 2) lines.
        t.match_indices('\n').nth(2 * 22 - 1).unwrap().0 + 1
    };
    let torn = tmp("torn.xyz");
    for cut in (two + 1..full.len()).step_by(97) {
        std::fs::write(&torn, &full[..cut]).unwrap();
        assert_eq!(read_xyz(&torn).unwrap(), frames[..2], "cut at {cut}");
        let mut w = XyzWriter::append(&torn).unwrap();
        assert_eq!(w.frames(), 2);
        w.write_frame(&frames[3]).unwrap();
        drop(w);
        let got = read_xyz(&torn).unwrap();
        assert_eq!(got.len(), 3, "cut at {cut}");
        assert_eq!(got[2], frames[3], "cut at {cut}");
    }
}

#[test]
fn bad_text_gives_line_numbers() {
    let f = sample_frame(3, 1, true);
    let mut w = XyzWriter::create(tmp("bad.xyz")).unwrap();
    w.write_frame(&f).unwrap();
    w.write_frame(&f).unwrap();
    drop(w);
    let text = std::fs::read_to_string(tmp("bad.xyz")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let mut broken = lines.clone();
    broken[3] = "small 1.0 2.0";
    let e = parse_xyz(&(broken.join("\n") + "\n")).unwrap_err();
    assert!(matches!(e, TrajError::Parse { line: 4, .. }), "{e}");
    let mut broken = lines.clone();
    broken[5] = "three";
    let e = parse_xyz(&(broken.join("\n") + "\n")).unwrap_err();
    assert!(matches!(e, TrajError::Parse { line: 6, .. }), "{e}");
    let mut broken = lines.clone();
    broken[1] = "Properties=species:S:1:pos:R:3";
    let e = parse_xyz(&(broken.join("\n") + "\n")).unwrap_err();
    assert!(
        matches!(e, TrajError::Parse { line: 2, expected, .. } if expected.contains("Lattice")),
        "{e}"
    );
    let mut g = f.clone();
    g.log.push(("Lattice".into(), 1.0));
    let mut w = XyzWriter::create(tmp("bad2.xyz")).unwrap();
    assert!(matches!(w.write_frame(&g), Err(TrajError::BadName { .. })));
}
