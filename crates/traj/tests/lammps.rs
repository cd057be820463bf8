//! LAMMPS data files: the golden fixture, exact round trips, typed errors.

use crate::common;

use common::sample_frame;
use rheodisk_traj::{
    TrajError, format_lammps_data, parse_lammps_data, read_lammps_data, write_lammps_data,
};

/// Copy of `shared/data/lammps-golden/config.data`, LAMMPS `write_data`
/// output of the ICH2014 golden fixture (see that folder's README.md and
/// `generate.py`), with velocities added by `generate.py`.
const GOLDEN: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/data/lammps-golden-config.data"
);

#[test]
fn golden_fixture_reads_as_documented() {
    let d = read_lammps_data(GOLDEN).unwrap();
    let f = &d.frame;
    let l = 18.601439558821635;
    assert_eq!(f.len(), 256);
    assert_eq!(f.box_lengths, (l, l));
    assert_eq!(f.tilt, 5.580431867646491);
    assert_eq!(f.type_names, ["small", "large"]);
    for k in 0..256 {
        let small = k < 128;
        assert_eq!(f.id[k], k as u32);
        assert_eq!(f.type_id[k], if small { 0 } else { 1 });
        assert_eq!(f.diameter[k], if small { 1.0 } else { 1.4 });
        assert!((f.mass[k] - 1.0).abs() <= 2e-16, "mass {}", f.mass[k]);
        assert!((0.0..l).contains(&f.pos[k][1]));
        let s = (f.pos[k][0] - f.pos[k][1] / l * f.tilt) / l;
        assert!((0.0..1.0).contains(&s));
    }
    assert_eq!(d.images, vec![[0, 0]; 256]);
    // First atom line, copied: 1 1 1 1.909... 4.1630650100939945 3.119191530362965 0 0 0 0
    assert_eq!(f.pos[0], [4.1630650100939945, 3.119191530362965]);
    assert_eq!(f.pos[4], [20.43239038575037, 14.839100367646944]);
    let v = f.vel.as_ref().expect("velocities");
    assert_eq!(v.len(), 256);
    // Lab-frame velocities: noise within +-0.05 plus 0.01 y in x.
    for k in 0..256 {
        assert!((v[k][0] - 0.01 * f.pos[k][1]).abs() <= 0.05 + 1e-12);
        assert!(v[k][1].abs() <= 0.05);
    }
    assert_eq!(f.contacts, None);
}

#[test]
fn golden_fixture_round_trips_through_the_writer() {
    let d = read_lammps_data(GOLDEN).unwrap();
    let again = parse_lammps_data(&format_lammps_data(&d.frame).unwrap()).unwrap();
    assert_eq!(again.frame, d.frame);
}

#[test]
fn round_trip_is_exact() {
    let dir = std::env::temp_dir().join(format!("rheodisk-traj-lmp-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for seed in 1..6 {
        let mut f = sample_frame(50, seed, true);
        f.contacts = None;
        if seed == 2 {
            f.vel = None;
        }
        let path = dir.join(format!("f{seed}.data"));
        write_lammps_data(&path, &f).unwrap();
        let mut d = read_lammps_data(&path).unwrap();
        // Masses go through the density column: exact when some density
        // times the sphere volume gives the mass back, else within an ulp.
        for (k, (&a, &b)) in f.mass.iter().zip(&d.frame.mass).enumerate() {
            assert!(
                (a - b).abs() <= 2.0 * f64::EPSILON * a,
                "seed {seed} disk {k}: {a} vs {b}"
            );
            if a == 1.0 {
                assert_eq!(b, 1.0);
            }
        }
        d.frame.mass.clone_from(&f.mass);
        assert_eq!(d.frame, f, "seed {seed}");
        assert!(d.title.starts_with("rheodisk frame"));
    }
}

#[test]
fn positions_outside_the_cell_are_wrapped_and_tilt_moved_into_range() {
    let mut f = sample_frame(30, 4, false);
    f.tilt += f.box_lengths.0;
    let d = parse_lammps_data(&format_lammps_data(&f).unwrap()).unwrap();
    let (lx, ly) = f.box_lengths;
    assert!(d.frame.tilt.abs() <= 0.5 * lx);
    for (p, q) in f.pos.iter().zip(&d.frame.pos) {
        // Same point modulo the lattice.
        let dy = ((p[1] - q[1]) / ly).round();
        let dx = p[0] - q[0] - dy * d.frame.tilt;
        assert!((dx / lx - (dx / lx).round()).abs() < 1e-9, "{p:?} {q:?}");
    }
}

#[test]
fn image_flags_unwrap_and_y_is_brought_back_into_the_box() {
    let text = "title\n\n2 atoms\n2 atom types\n0 10 xlo xhi\n0 8 ylo yhi\n-0.5 0.5 zlo zhi\n2 0 0 xy xz yz\n\n\
                Atoms # sphere\n\n1 1 1 1 1.0 1.0 0 1 0 0\n2 2 1.4 1 5.0 2.0 0 0 1 0\n";
    let d = parse_lammps_data(text).unwrap();
    assert_eq!(d.images, [[1, 0], [0, 1]]);
    // Atom 1: x + Lx. Atom 2: image above (x + xy, y + Ly), back down by b.
    assert_eq!(d.frame.pos, [[11.0, 1.0], [5.0, 2.0]]);
    assert_eq!(d.frame.vel, None);
    assert_eq!(d.frame.type_names, ["small", "large"]);
}

fn golden_text() -> String {
    std::fs::read_to_string(GOLDEN).unwrap()
}

#[test]
fn bad_files_give_typed_errors_with_line_numbers() {
    let g = golden_text();
    let e = parse_lammps_data(&g.replace("Atoms # sphere", "Atoms # atomic")).unwrap_err();
    assert!(
        matches!(&e, TrajError::WrongAtomStyle { line: 11, style } if style == "atomic"),
        "{e}"
    );

    let e = parse_lammps_data(&g.replace("-0.5 0.5 zlo zhi", "0 18.6 zlo zhi")).unwrap_err();
    assert!(
        matches!(e, TrajError::NotTwoDimensional { line: 8, .. }),
        "{e}"
    );
    let e = parse_lammps_data(&g.replace("5.580431867646491 0 0 xy", "5.580431867646491 0.5 0 xy"))
        .unwrap_err();
    assert!(
        matches!(e, TrajError::NotTwoDimensional { line: 9, .. }),
        "{e}"
    );
    let bad_z = g.replacen(
        "3.119191530362965 0 0 0 0",
        "3.119191530362965 0.25 0 0 0",
        1,
    );
    let e = parse_lammps_data(&bad_z).unwrap_err();
    assert!(
        matches!(e, TrajError::NotTwoDimensional { line: 13, .. }),
        "{e}"
    );

    let e = parse_lammps_data(&g.replace("256 atoms", "257 atoms")).unwrap_err();
    assert!(
        matches!(
            e,
            TrajError::CountMismatch {
                what: "Atoms section",
                expected: 257,
                found: 256
            }
        ),
        "{e}"
    );
    let t = g.trim_end();
    let short_vel = format!("{}\n", &t[..t.rfind('\n').unwrap()]);
    let e = parse_lammps_data(&short_vel).unwrap_err();
    assert!(
        matches!(
            e,
            TrajError::CountMismatch {
                what: "Velocities section",
                ..
            }
        ),
        "{e}"
    );
    let no_atoms = g[..g.find("Atoms").unwrap()].to_string();
    let e = parse_lammps_data(&no_atoms).unwrap_err();
    assert!(
        matches!(
            e,
            TrajError::Missing {
                what: "Atoms section"
            }
        ),
        "{e}"
    );
    let e = parse_lammps_data(&g.replace("256 atoms\n", "")).unwrap_err();
    assert!(matches!(e, TrajError::Missing { .. }), "{e}");
    let e = parse_lammps_data(&g.replacen("4.1630650100939945", "4.16x", 1)).unwrap_err();
    assert!(
        matches!(&e, TrajError::Parse { line: 13, found, .. } if found == "4.16x"),
        "{e}"
    );
    assert!(e.to_string().contains("line 13"));
    let e = parse_lammps_data(&g.replacen(
        "1 1 1 1.9098593171027443 4.16",
        "1 3 1 1.9098593171027443 4.16",
        1,
    ))
    .unwrap_err();
    assert!(matches!(e, TrajError::Parse { line: 13, .. }), "{e}");
}
