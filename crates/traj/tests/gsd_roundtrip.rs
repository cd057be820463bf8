//! GSD: exact write/read round trips, appending, torn frames, bad files.

use crate::common;

use common::sample_frame;
use rheodisk_traj::{Frame, GsdReader, GsdWriter, TrajError};
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rheodisk-traj-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Frames that exercise every optional field, a frame without disks, and
/// a change of the logged names.
fn frames() -> Vec<Frame> {
    let mut out: Vec<Frame> = (1..=5).map(|s| sample_frame(33, s, false)).collect();
    out[1].vel = None;
    out[2].contacts = None;
    out[3].log.reverse();
    out[3].log.push(("pressure".into(), 2.5));
    out[4].type_names.push("wall".into());
    out[4].type_id[0] = 2;
    out.push(Frame {
        box_lengths: (3.0, 4.0),
        tilt: -1.0,
        type_names: vec!["small".into()],
        ..Frame::default()
    });
    out
}

#[test]
fn round_trip_is_exact_over_several_frames() {
    let path = tmp("round_trip.gsd");
    let frames = frames();
    let mut w = GsdWriter::create(&path).unwrap();
    for f in &frames {
        w.write_frame(f).unwrap();
    }
    assert_eq!(w.frames(), frames.len());
    drop(w);
    let r = GsdReader::open(&path).unwrap();
    assert_eq!(r.len(), frames.len());
    assert_eq!(r.application(), "rheodisk");
    assert_eq!(r.schema(), ("hoomd", (1, 4)));
    for (i, f) in frames.iter().enumerate() {
        assert_eq!(&r.read_frame(i).unwrap(), f, "frame {i}");
    }
    assert_eq!(r.last_frame().unwrap(), frames[frames.len() - 1]);
    assert_eq!(r.frame_index(-2).unwrap(), frames.len() - 2);
    assert_eq!(
        r.read_frame(0).unwrap().logged("strain"),
        Some(frames[0].log[0].1)
    );
    // "pressure" (frame 3) is padded with NaN in frame 4 for gsd.hoomd, and
    // not reported by this reader.
    assert!(r.chunk_names(4).contains(&"log/rheodisk/pressure"));
    assert_eq!(r.read_frame(4).unwrap().logged("pressure"), None);
}

#[test]
fn many_frames_and_names_grow_the_index_and_name_list() {
    let path = tmp("grow.gsd");
    let mut w = GsdWriter::create(&path).unwrap();
    let mut frames = Vec::new();
    for s in 0..60 {
        let mut f = sample_frame(5, s, true);
        if s == 30 {
            for k in 0..200 {
                f.log
                    .push((format!("quantity_with_a_long_name_{k}"), k as f64));
            }
        }
        w.write_frame(&f).unwrap();
        frames.push(f);
    }
    drop(w);
    let r = GsdReader::open(&path).unwrap();
    assert_eq!(r.len(), 60);
    for (i, f) in frames.iter().enumerate() {
        assert_eq!(&r.read_frame(i).unwrap(), f, "frame {i}");
    }
}

#[test]
fn append_continues_after_the_last_frame() {
    let path = tmp("append.gsd");
    let frames = frames();
    let mut w = GsdWriter::create(&path).unwrap();
    for f in &frames[..3] {
        w.write_frame(f).unwrap();
    }
    drop(w);
    let mut w = GsdWriter::append(&path).unwrap();
    assert_eq!(w.frames(), 3);
    for f in &frames[3..] {
        w.write_frame(f).unwrap();
    }
    drop(w);
    let r = GsdReader::open(&path).unwrap();
    assert_eq!(r.len(), frames.len());
    for (i, f) in frames.iter().enumerate() {
        assert_eq!(&r.read_frame(i).unwrap(), f, "frame {i}");
    }
    // Only frame 0 carries the dimensions chunk.
    assert!(r.chunk_names(0).contains(&"configuration/dimensions"));
    assert!(!r.chunk_names(3).contains(&"configuration/dimensions"));
}

#[test]
fn torn_last_frame_is_ignored_by_reader_and_dropped_by_append() {
    let frames = frames();
    let good = tmp("torn_good.gsd");
    let mut w = GsdWriter::create(&good).unwrap();
    for f in &frames[..2] {
        w.write_frame(f).unwrap();
    }
    drop(w);
    let two = std::fs::metadata(&good).unwrap().len();
    let mut w = GsdWriter::append(&good).unwrap();
    w.write_frame(&frames[2]).unwrap();
    drop(w);
    let full = std::fs::read(&good).unwrap();
    let three = full.len() as u64;
    assert!(three > two);
    let path = tmp("torn.gsd");
    let step = ((three - two) / 37).max(1);
    let mut cut = two + 1;
    while cut < three {
        std::fs::write(&path, &full[..cut as usize]).unwrap();
        let r = GsdReader::open(&path).unwrap();
        assert_eq!(r.len(), 2, "cut at {cut}");
        assert_eq!(r.read_frame(1).unwrap(), frames[1]);
        assert!(matches!(
            r.read_frame(2),
            Err(TrajError::FrameOutOfRange {
                index: 2,
                frames: 2
            })
        ));
        let mut w = GsdWriter::append(&path).unwrap();
        assert_eq!(w.frames(), 2, "cut at {cut}");
        w.write_frame(&frames[3]).unwrap();
        drop(w);
        let r = GsdReader::open(&path).unwrap();
        assert_eq!(r.len(), 3, "cut at {cut}");
        assert_eq!(r.read_frame(2).unwrap(), frames[3], "cut at {cut}");
        assert_eq!(r.read_frame(0).unwrap(), frames[0], "cut at {cut}");
        cut += step;
    }
}

#[test]
fn index_entries_of_a_frame_without_its_marker_mark_it_torn() {
    // A writer killed while writing the index leaves some of a frame's
    // entries: zero the last entry (the marker may be anywhere) to mimic it.
    let path = tmp("partial_index.gsd");
    let frames = frames();
    let mut w = GsdWriter::create(&path).unwrap();
    for f in &frames[..2] {
        w.write_frame(f).unwrap();
    }
    drop(w);
    let mut bytes = std::fs::read(&path).unwrap();
    let index = u64::from_le_bytes(bytes[8..16].try_into().unwrap()) as usize;
    let used = (0..)
        .take_while(|k| bytes[index + 32 * k + 16..index + 32 * k + 24] != [0; 8])
        .count();
    bytes[index + 32 * (used - 1)..index + 32 * used].fill(0);
    std::fs::write(&path, &bytes).unwrap();
    assert_eq!(GsdReader::open(&path).unwrap().len(), 1);
    let mut w = GsdWriter::append(&path).unwrap();
    w.write_frame(&frames[2]).unwrap();
    drop(w);
    let r = GsdReader::open(&path).unwrap();
    assert_eq!(r.len(), 2);
    assert_eq!(r.read_frame(1).unwrap(), frames[2]);
}

#[test]
fn bad_files_give_typed_errors() {
    let path = tmp("bad_random.gsd");
    let mut rng = common::Rng::new(7);
    let junk: Vec<u8> = (0..1000).map(|_| rng.next_u64() as u8).collect();
    std::fs::write(&path, &junk).unwrap();
    assert!(matches!(
        GsdReader::open(&path),
        Err(TrajError::NotGsd { .. })
    ));
    std::fs::write(&path, b"").unwrap();
    assert!(matches!(
        GsdReader::open(&path),
        Err(TrajError::NotGsd { magic: 0, .. })
    ));

    let good = tmp("bad_good.gsd");
    let mut w = GsdWriter::create(&good).unwrap();
    w.write_frame(&sample_frame(4, 1, true)).unwrap();
    drop(w);
    let bytes = std::fs::read(&good).unwrap();
    std::fs::write(&path, &bytes[..100]).unwrap();
    let e = GsdReader::open(&path).unwrap_err();
    assert!(
        matches!(e, TrajError::Truncated { what: "header", .. }),
        "{e}"
    );
    std::fs::write(&path, &bytes[..1000]).unwrap();
    let e = GsdReader::open(&path).unwrap_err();
    assert!(
        matches!(e, TrajError::Truncated { what: "index", .. }),
        "{e}"
    );
    assert!(e.to_string().contains("truncated"));

    // Rename particles/N (same length) so the frame lacks it.
    let mut renamed = bytes.clone();
    let at = renamed
        .windows(12)
        .position(|w| w == b"particles/N\0")
        .unwrap();
    renamed[at + 10] = b'Q';
    std::fs::write(&path, &renamed).unwrap();
    let r = GsdReader::open(&path).unwrap();
    let e = r.read_frame(0).unwrap_err();
    assert!(
        matches!(&e, TrajError::MissingChunk { frame: 0, name } if name == "particles/N"),
        "{e}"
    );
    assert!(e.to_string().contains("particles/N"));

    let r = GsdReader::open(&good).unwrap();
    let e = r.frame_index(1).unwrap_err();
    assert!(matches!(
        e,
        TrajError::FrameOutOfRange {
            index: 1,
            frames: 1
        }
    ));
    assert!(e.to_string().contains("0..1"), "{e}");
    assert!(matches!(
        r.frame_index(-2),
        Err(TrajError::FrameOutOfRange { index: -2, .. })
    ));
    assert!(matches!(
        r.read_frame(5),
        Err(TrajError::FrameOutOfRange { index: 5, .. })
    ));
}

#[test]
fn inconsistent_frames_are_refused_before_anything_is_written() {
    let path = tmp("refuse.gsd");
    let mut w = GsdWriter::create(&path).unwrap();
    let mut f = sample_frame(4, 1, true);
    f.mass.pop();
    assert!(matches!(
        w.write_frame(&f),
        Err(TrajError::LengthMismatch {
            field: "mass",
            len: 3,
            n: 4
        })
    ));
    let mut f = sample_frame(4, 1, true);
    f.log.push(("frame/tilt".into(), 1.0));
    assert!(matches!(w.write_frame(&f), Err(TrajError::BadName { .. })));
    drop(w);
    assert_eq!(GsdReader::open(&path).unwrap().len(), 0);
}

#[test]
fn float32_hoomd_chunks_are_centred_and_inside_the_tilted_box() {
    // Read the positions through the path other writers' files take: drop
    // the float64 copy by renaming it.
    let path = tmp("centred.gsd");
    let f = sample_frame(200, 3, false);
    let mut w = GsdWriter::create(&path).unwrap();
    w.write_frame(&f).unwrap();
    drop(w);
    let mut bytes = std::fs::read(&path).unwrap();
    let name = b"log/particles/rheodisk/position\0";
    let at = bytes.windows(name.len()).position(|w| w == name).unwrap();
    bytes[at + 4] = b'X';
    std::fs::write(&path, &bytes).unwrap();
    let g = GsdReader::open(&path).unwrap().read_frame(0).unwrap();
    let (lx, ly) = f.box_lengths;
    for (k, (&p, &q)) in f.pos.iter().zip(&g.pos).enumerate() {
        let w = f.wrap_into_cell(p);
        assert!(
            (w[0] - q[0]).abs() < 1e-5 && (w[1] - q[1]).abs() < 1e-5,
            "disk {k}: {w:?} vs {q:?}"
        );
        let s = (q[0] - q[1] / ly * f.tilt) / lx;
        assert!((-1e-6..1.0 + 1e-6).contains(&s), "disk {k}: s = {s}");
    }
}

mod prop {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(32))]

        /// Any finite state, positions far outside the cell included, comes
        /// back bit for bit; the float32 chunks stay inside the centred box.
        #[test]
        fn arbitrary_frames_round_trip(
            seed in 0u64..1000,
            n in 0usize..12,
            shift in -1e3f64..1e3,
            tilt_frac in -0.5f64..0.5,
            strain in proptest::num::f64::NORMAL,
        ) {
            let mut f = sample_frame(n, seed, false);
            for p in &mut f.pos {
                p[0] += shift;
            }
            f.tilt = tilt_frac * f.box_lengths.0;
            f.log[0].1 = strain;
            let path = tmp(&format!("prop_{seed}_{n}.gsd"));
            let mut w = GsdWriter::create(&path).unwrap();
            w.write_frame(&f).unwrap();
            w.write_frame(&f).unwrap();
            drop(w);
            let r = GsdReader::open(&path).unwrap();
            prop_assert_eq!(r.len(), 2);
            prop_assert_eq!(r.read_frame(1).unwrap(), f);
        }
    }
}

/// A writer killed inside a frame that moves the index or the name list to
/// a larger block: the bytes appended so far are cut anywhere, while the
/// header and the old index still hold what they held before the frame (the
/// header is the last thing a frame rewrites). Reader and `append` must fall
/// back to the frames before it.
#[test]
fn killed_while_growing_the_index_or_name_list() {
    let path = tmp("grow_kill.gsd");
    let state = tmp("grow_kill_state.gsd");
    let mut frames = Vec::new();
    let mut w = GsdWriter::create(&path).unwrap();
    let mut moved = 0;
    for k in 0..16u64 {
        let mut f = sample_frame(6, k + 1, false);
        if k == 12 {
            for j in 0..150 {
                f.log
                    .push((format!("an_extra_logged_quantity_{j}"), j as f64));
            }
        }
        let before = std::fs::read(&path).unwrap();
        w.write_frame(&f).unwrap();
        let after = std::fs::read(&path).unwrap();
        frames.push(f);
        if before[..256] == after[..256] {
            continue;
        }
        moved += 1;
        let index = u64::from_le_bytes(before[8..16].try_into().unwrap()) as usize;
        let alloc = u64::from_le_bytes(before[16..24].try_into().unwrap()) as usize;
        let step = ((after.len() - before.len()) / 23).max(1);
        for cut in (before.len()..after.len()).step_by(step) {
            let mut s = after[..cut].to_vec();
            s[..256].copy_from_slice(&before[..256]);
            s[index..index + 32 * alloc].copy_from_slice(&before[index..index + 32 * alloc]);
            std::fs::write(&state, &s).unwrap();
            let r = GsdReader::open(&state).unwrap();
            assert_eq!(r.len(), k as usize, "frame {k}, cut at {cut}");
            let mut a = GsdWriter::append(&state).unwrap();
            a.write_frame(&frames[k as usize]).unwrap();
            drop(a);
            let r = GsdReader::open(&state).unwrap();
            assert_eq!(r.len(), k as usize + 1);
            for (i, f) in frames.iter().enumerate() {
                assert_eq!(
                    &r.read_frame(i).unwrap(),
                    f,
                    "frame {k}, cut at {cut}, read {i}"
                );
            }
        }
    }
    // The index moved at least once and the name list once.
    assert!(moved >= 2, "moved {moved}");
}
