//! Cross-check with the reference GSD implementation: the `gsd` Python
//! package reads a file written here (and `freud`, when installed, builds
//! its box from it). Skipped when `python3 -c "import gsd.hoomd"` fails.

use crate::common;

use common::sample_frame;
use rheodisk_traj::{Frame, GsdWriter};
use std::fmt::Write as _;
use std::process::Command;

fn python_has(module: &str) -> bool {
    Command::new("python3")
        .args(["-c", &format!("import {module}")])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false)
}

fn list(v: impl IntoIterator<Item = String>) -> String {
    format!("[{}]", v.into_iter().collect::<Vec<_>>().join(", "))
}

/// Python asserts for one frame read as `f`.
fn checks(s: &mut String, i: usize, f: &Frame) {
    let (lx, ly) = f.box_lengths;
    let centred = f.pos.iter().map(|&p| {
        let [x, y] = f.wrap_into_cell(p);
        format!("[{:?}, {:?}, 0.0]", x - 0.5 * (lx + f.tilt), y - 0.5 * ly)
    });
    let lab = f.pos.iter().map(|p| format!("[{:?}, {:?}]", p[0], p[1]));
    let _ = writeln!(s, "f = t[{i}]");
    let _ = writeln!(s, "assert f.configuration.step == {}", f.step);
    let _ = writeln!(s, "assert f.configuration.dimensions == 2");
    let _ = writeln!(s, "assert f.particles.N == {}", f.len());
    let _ = writeln!(
        s,
        "assert np.allclose(f.configuration.box, [{lx:?}, {ly:?}, 1, {:?}, 0, 0], rtol=1e-6)",
        f.tilt / ly
    );
    let _ = writeln!(s, "pos = np.array({})", list(centred));
    let _ = writeln!(s, "assert f.particles.position.dtype == np.float32");
    let _ = writeln!(
        s,
        "assert np.allclose(f.particles.position, pos, rtol=0, atol=1e-5)"
    );
    let _ = writeln!(s, "L = np.array([{lx:?}, {ly:?}]) / 2");
    let _ = writeln!(
        s,
        "assert np.all(np.abs(f.particles.position[:, 1]) <= L[1])"
    );
    let _ = writeln!(
        s,
        "assert np.array_equal(f.log['particles/rheodisk/position'], np.array({}))",
        list(lab)
    );
    let d = f.diameter.iter().map(|d| format!("{d:?}"));
    let _ = writeln!(
        s,
        "assert np.allclose(f.particles.diameter, {}, rtol=1e-7)",
        list(d)
    );
    let t = f.type_id.iter().map(|t| t.to_string());
    let _ = writeln!(s, "assert list(f.particles.typeid) == {}", list(t));
    let names = f.type_names.iter().map(|n| format!("'{n}'"));
    let _ = writeln!(s, "assert list(f.particles.types) == {}", list(names));
    let ids = f.id.iter().map(|t| t.to_string());
    let _ = writeln!(
        s,
        "assert list(f.log['particles/rheodisk/id']) == {}",
        list(ids)
    );
    for (k, v) in &f.log {
        let _ = writeln!(
            s,
            "assert f.log['rheodisk/{k}'][0] == {v:?}, f.log['rheodisk/{k}']"
        );
    }
    let _ = writeln!(s, "assert f.log['rheodisk/frame/tilt'][0] == {:?}", f.tilt);
    if let Some(z) = &f.contacts {
        let z = z.iter().map(|t| t.to_string());
        let _ = writeln!(
            s,
            "assert list(f.log['particles/rheodisk/contacts']) == {}",
            list(z)
        );
    }
    if let Some(v) = &f.vel {
        let v = v.iter().map(|v| format!("[{:?}, {:?}, 0.0]", v[0], v[1]));
        let _ = writeln!(
            s,
            "assert np.allclose(f.particles.velocity, {}, atol=1e-8)",
            list(v)
        );
    }
}

#[test]
fn python_gsd_reads_our_files() {
    if !python_has("gsd.hoomd") {
        println!("skipped: python gsd package not installed");
        return;
    }
    let dir = std::env::temp_dir().join(format!("rheodisk-traj-py-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("cross.gsd");
    let mut frames: Vec<Frame> = (1..=3).map(|s| sample_frame(40, s, false)).collect();
    frames[1].contacts = None;
    let mut w = GsdWriter::create(&path).unwrap();
    for f in &frames {
        w.write_frame(f).unwrap();
    }
    drop(w);
    let mut s = String::from("import sys\nimport numpy as np\nimport gsd.hoomd\n");
    let _ = writeln!(s, "t = gsd.hoomd.open(sys.argv[1], 'r')");
    let _ = writeln!(s, "assert len(t) == {}", frames.len());
    for (i, f) in frames.iter().enumerate() {
        checks(&mut s, i, f);
    }
    if python_has("freud") {
        let _ = writeln!(
            s,
            "import freud\nf = t[0]\nb = freud.box.Box.from_box(f.configuration.box, dimensions=2)\n\
             assert b.is2D and abs(b.Lx - f.configuration.box[0]) < 1e-6 and abs(b.xy - f.configuration.box[3]) < 1e-7\n\
             p = f.particles.position.copy()\n\
             assert np.allclose(b.wrap(p), p, atol=1e-4)\n\
             nl = freud.locality.AABBQuery(b, p).query(p, dict(r_max=2.0, exclude_ii=True)).toNeighborList()\n\
             print('freud: neighbour pairs within 2.0:', len(nl))"
        );
    } else {
        let _ = writeln!(s, "print('freud not installed: box check skipped')");
    }
    let _ = writeln!(s, "print('gsd.hoomd read', len(t), 'frames: OK')");
    let script = dir.join("check.py");
    std::fs::write(&script, &s).unwrap();
    let out = Command::new("python3")
        .arg(&script)
        .arg(&path)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    println!("{stdout}{stderr}");
    assert!(
        out.status.success(),
        "python check failed:\n{stdout}\n{stderr}"
    );
}

#[test]
fn files_written_by_python_gsd_are_read_with_frame_0_fallback() {
    if !python_has("gsd.hoomd") {
        println!("skipped: python gsd package not installed");
        return;
    }
    let dir = std::env::temp_dir().join(format!("rheodisk-traj-py2-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("foreign.gsd");
    let script = "import sys\nimport gsd.hoomd\n\
        f = gsd.hoomd.Frame()\n\
        f.configuration.step = 7\n\
        f.configuration.box = [10, 8, 0, 0.25, 0, 0]\n\
        f.particles.N = 3\n\
        f.particles.types = ['A', 'B']\n\
        f.particles.typeid = [0, 1, 1]\n\
        f.particles.diameter = [1, 1.5, 1.5]\n\
        f.particles.position = [[-5, -4, 0], [0, 0, 0], [1.5, 3.5, 0]]\n\
        f.log['md/pressure'] = [0.5]\n\
        with gsd.hoomd.open(sys.argv[1], 'w') as t:\n\
        \x20   t.append(f)\n\
        \x20   f.configuration.step = 8\n\
        \x20   t.append(f)\n";
    let out = Command::new("python3")
        .args(["-c", script])
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r = rheodisk_traj::GsdReader::open(&path).unwrap();
    assert_eq!(r.len(), 2);
    let f = r.read_frame(1).unwrap();
    assert_eq!(f.step, 8);
    assert_eq!(f.box_lengths, (10.0, 8.0));
    assert_eq!(f.tilt, 2.0);
    assert_eq!(f.type_names, ["A", "B"]);
    assert_eq!(f.type_id, [0, 1, 1]);
    assert_eq!(f.diameter, [1.0, 1.5, 1.5]);
    assert_eq!(f.mass, [1.0; 3]);
    assert_eq!(f.id, [0, 1, 2]);
    // Centred positions moved to the corner origin: + (L_x + xy, L_y) / 2.
    assert_eq!(f.pos, [[1.0, 0.0], [6.0, 4.0], [7.5, 7.5]]);
    assert_eq!(f.logged("md/pressure"), Some(0.5));
}
