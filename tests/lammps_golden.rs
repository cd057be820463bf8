//! Against an outside engine: per-atom forces, energy, virial and pair counts
//! of a sheared configuration as LAMMPS computed them
//! (`tests/data/lammps-golden/`, a copy of `shared/data/lammps-golden/`; its
//! README gives the provenance and conventions).
//!
//! The fixture's box is LAMMPS's tilted cell with tilt `xy = 0.3 L_y`: the
//! Lees-Edwards box at strain `xy / L_y`. Positions are inside the tilted cell,
//! so they are wrapped into `[0, L_x) x [0, L_y)` by the boundary first.
//! Velocities are lab-frame: the peculiar velocity is
//! `c = v - gammadot (y - ylo) x_hat`. `zero_velocities` has no image velocity
//! either, so it is reproduced with zero velocities *and* rate 0 (the offset
//! stays that of strain 0.3).

use std::collections::{BTreeMap, HashMap};
use std::path::PathBuf;

use rheodisk::integrate::forces::pair_forces;
use rheodisk::{
    Boundary, HarmonicAttractive, LeesEdwards, NeighbourList, OverlapDamping, PairPotential,
    Particles, Vec2,
};
use serde_json::Value;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/lammps-golden")
        .join(name)
}

// ---------------------------------------------------------------------------
// A small reader for the LAMMPS data file (atom_style sphere, triclinic).

#[derive(Debug, Clone)]
struct Atom {
    id: u32,
    kind: u32,
    diameter: f64,
    pos: Vec2,
    /// Lab-frame velocity.
    vel: Vec2,
}

#[derive(Debug, Clone)]
struct DataFile {
    xlo: f64,
    xhi: f64,
    ylo: f64,
    yhi: f64,
    xy: f64,
    /// In file order.
    atoms: Vec<Atom>,
}

fn numbers(words: &[&str]) -> Vec<f64> {
    words
        .iter()
        .map(|w| {
            w.parse::<f64>()
                .unwrap_or_else(|_| panic!("not a number: {w}"))
        })
        .collect()
}

/// Reads the header (`N atoms`, `xlo xhi`, `ylo yhi`, `xy xz yz`) and the
/// `Atoms # sphere` (`id type diameter density x y z ix iy iz`) and
/// `Velocities` (`id vx vy vz wx wy wz`) sections.
fn read_data(text: &str) -> DataFile {
    let mut n_atoms = None;
    let (mut xlo, mut xhi, mut ylo, mut yhi, mut xy) = (None, None, None, None, None);
    let mut atoms: BTreeMap<u32, (u32, f64, Vec2)> = BTreeMap::new();
    let mut order: Vec<u32> = Vec::new();
    let mut velocities: HashMap<u32, Vec2> = HashMap::new();
    #[derive(PartialEq)]
    enum Section {
        Header,
        Atoms,
        Velocities,
        Other,
    }
    let mut section = Section::Header;
    // The first line is a comment by definition.
    for line in text.lines().skip(1) {
        let content = line.split('#').next().unwrap().trim();
        if content.is_empty() {
            continue;
        }
        let words: Vec<&str> = content.split_whitespace().collect();
        if words[0].chars().next().unwrap().is_ascii_alphabetic() {
            section = match words[0] {
                "Atoms" => {
                    assert!(
                        line.contains("sphere"),
                        "expected atom_style sphere: {line}"
                    );
                    Section::Atoms
                }
                "Velocities" => Section::Velocities,
                _ => Section::Other,
            };
            continue;
        }
        match section {
            Section::Header => {
                let keyword = words[words.len().saturating_sub(2)..].join(" ");
                let last = *words.last().unwrap();
                if last == "atoms" {
                    n_atoms = Some(words[0].parse::<usize>().unwrap());
                } else if keyword == "xlo xhi" {
                    let v = numbers(&words[..2]);
                    (xlo, xhi) = (Some(v[0]), Some(v[1]));
                } else if keyword == "ylo yhi" {
                    let v = numbers(&words[..2]);
                    (ylo, yhi) = (Some(v[0]), Some(v[1]));
                } else if words[words.len() - 3..] == ["xy", "xz", "yz"] {
                    let v = numbers(&words[..3]);
                    assert_eq!((v[1], v[2]), (0.0, 0.0), "2D: xz = yz = 0");
                    xy = Some(v[0]);
                }
            }
            Section::Atoms => {
                assert!(words.len() == 7 || words.len() == 10, "atom line: {line}");
                let id: u32 = words[0].parse().unwrap();
                let kind: u32 = words[1].parse().unwrap();
                let v = numbers(&words[2..7]);
                assert_eq!(v[4], 0.0, "2D: z = 0 for atom {id}");
                if words.len() == 10 {
                    assert_eq!(words[7..], ["0", "0", "0"], "image flags of atom {id}");
                }
                let old = atoms.insert(id, (kind, v[0], Vec2::new(v[2], v[3])));
                assert!(old.is_none(), "atom {id} twice");
                order.push(id);
            }
            Section::Velocities => {
                let id: u32 = words[0].parse().unwrap();
                let v = numbers(&words[1..]);
                let old = velocities.insert(id, Vec2::new(v[0], v[1]));
                assert!(old.is_none(), "velocity of atom {id} twice");
            }
            Section::Other => {}
        }
    }
    let n = n_atoms.expect("no 'atoms' line");
    assert_eq!(atoms.len(), n, "Atoms section");
    assert_eq!(velocities.len(), n, "Velocities section");
    DataFile {
        xlo: xlo.unwrap(),
        xhi: xhi.unwrap(),
        ylo: ylo.unwrap(),
        yhi: yhi.unwrap(),
        xy: xy.expect("triclinic box expected"),
        atoms: order
            .iter()
            .map(|&id| {
                let (kind, diameter, pos) = atoms[&id];
                Atom {
                    id,
                    kind,
                    diameter,
                    pos,
                    vel: velocities[&id],
                }
            })
            .collect(),
    }
}

// ---------------------------------------------------------------------------
// Reference values and our evaluation.

/// One evaluation: what LAMMPS wrote, or what we computed, keyed by atom id.
#[derive(Debug, Clone, PartialEq)]
struct Evaluation {
    forces: BTreeMap<u32, Vec2>,
    energy: f64,
    /// `[xx, yy, xy]`.
    virial: [f64; 3],
    interacting: u64,
    overlapping: u64,
}

fn reference(expected: &Value, case: &Value, which: &str) -> Evaluation {
    let e = &case[which];
    let counts = &case["pair_counts"];
    let forces = e["forces"]
        .as_object()
        .unwrap()
        .iter()
        .map(|(id, f)| {
            let f = f.as_array().unwrap();
            (
                id.parse::<u32>().unwrap(),
                Vec2::new(f[0].as_f64().unwrap(), f[1].as_f64().unwrap()),
            )
        })
        .collect::<BTreeMap<_, _>>();
    assert_eq!(forces.len() as u64, expected["N"].as_u64().unwrap());
    let w = &e["virial_sum"];
    Evaluation {
        forces,
        energy: e["energy"].as_f64().unwrap(),
        virial: ["xx", "yy", "xy"].map(|k| w[k].as_f64().unwrap()),
        interacting: counts["pairs_in_range"].as_u64().unwrap(),
        overlapping: counts["overlapping"].as_u64().unwrap(),
    }
}

/// Tolerances of the fixture's README for an exact implementation.
const FORCE_ABS: f64 = 1e-11;
const FORCE_REL: f64 = 1e-9;
const ENERGY_REL: f64 = 1e-8;
const VIRIAL_REL: f64 = 1e-10;

/// Every disagreement between `got` and the reference `want`, described.
/// Empty when they agree within the fixture's tolerances: per atom
/// `|dF_i| <= max(1e-11, 1e-9 max(|F_i|, F_rms))`, energy 1e-8 relative,
/// each W_ab 1e-10 relative, pair counts exact.
fn compare(want: &Evaluation, got: &Evaluation) -> Vec<String> {
    let mut bad = Vec::new();
    let f_rms = (want.forces.values().map(|f| f.norm_squared()).sum::<f64>()
        / want.forces.len() as f64)
        .sqrt();
    if want.forces.len() != got.forces.len() {
        bad.push(format!(
            "{} atoms expected, {} computed",
            want.forces.len(),
            got.forces.len()
        ));
    }
    for (id, fw) in &want.forces {
        let Some(fg) = got.forces.get(id) else {
            bad.push(format!("atom {id}: no force computed"));
            continue;
        };
        let df = (fg - fw).norm();
        let tol = FORCE_ABS.max(FORCE_REL * fw.norm().max(f_rms));
        if !(df <= tol) {
            bad.push(format!(
                "atom {id}: force {fg:?} vs LAMMPS {fw:?}: |dF| = {df:.3e} > {tol:.3e}"
            ));
        }
    }
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    if !(rel(got.energy, want.energy) <= ENERGY_REL) {
        bad.push(format!(
            "energy {} vs LAMMPS {}: relative {:.3e}",
            got.energy,
            want.energy,
            rel(got.energy, want.energy)
        ));
    }
    for (k, name) in ["W_xx", "W_yy", "W_xy"].iter().enumerate() {
        let r = rel(got.virial[k], want.virial[k]);
        if !(r <= VIRIAL_REL) {
            bad.push(format!(
                "{name} {} vs LAMMPS {}: relative {r:.3e}",
                got.virial[k], want.virial[k]
            ));
        }
    }
    if got.interacting != want.interacting {
        bad.push(format!(
            "{} interacting pairs, expected {}",
            got.interacting, want.interacting
        ));
    }
    if got.overlapping != want.overlapping {
        bad.push(format!(
            "{} overlapping pairs, expected {}",
            got.overlapping, want.overlapping
        ));
    }
    bad
}

struct Setup {
    data: DataFile,
    expected: Value,
}

fn load() -> Setup {
    let text = std::fs::read_to_string(fixture("config.data")).expect("config.data");
    let expected: Value =
        serde_json::from_str(&std::fs::read_to_string(fixture("expected.json")).unwrap())
            .expect("expected.json");
    let data = read_data(&text);
    assert_eq!(data.atoms.len() as u64, expected["N"].as_u64().unwrap());
    Setup { data, expected }
}

/// Which positions the forces are computed from.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Positions {
    /// Wrapped into the box by the boundary (the normal case).
    Wrapped,
    /// As in the file (in the tilted cell, some beyond `L_x`); the list is
    /// built from the wrapped ones.
    Unwrapped,
    /// Each atom first moved to another image, `r + m (L_x, 0) + n (xy, L_y)`
    /// with `n` in -1..=1 and `m` in -1..=2 by atom, then wrapped: the wrap
    /// must bring it back across the sheared boundary with the offset.
    Displaced,
}

/// Our evaluation of the fixture. The particles are stored in *reverse* file
/// order, so that atom ids and indices differ and only the explicit map
/// `index -> id` connects our forces to LAMMPS's.
fn evaluate(s: &Setup, u: f64, with_velocities: bool, positions: Positions) -> Evaluation {
    let d = &s.data;
    let ex = &s.expected;
    let (lx, ly) = (d.xhi - d.xlo, d.yhi - d.ylo);
    assert_eq!(lx, ex["Lx"].as_f64().unwrap());
    assert_eq!(ly, ex["Ly"].as_f64().unwrap());
    assert_eq!(d.xy, ex["xy"].as_f64().unwrap());
    let gammadot = ex["gammadot"].as_f64().unwrap();
    let rate = if with_velocities { gammadot } else { 0.0 };
    let boundary = LeesEdwards::at_strain(lx, ly, rate, d.xy / ly).unwrap();
    assert!(
        (boundary.offset() - d.xy).abs() <= 4.0 * f64::EPSILON * lx,
        "offset {} vs tilt {}",
        boundary.offset(),
        d.xy
    );
    let diameters = [
        (1, ex["d_small"].as_f64().unwrap()),
        (2, ex["d_large"].as_f64().unwrap()),
    ];

    let index_to_id: Vec<u32> = d.atoms.iter().rev().map(|a| a.id).collect();
    let by_id: HashMap<u32, &Atom> = d.atoms.iter().map(|a| (a.id, a)).collect();
    let mut raw = Vec::new();
    let mut pos = Vec::new();
    let mut vel = Vec::new();
    let mut diam = Vec::new();
    for id in &index_to_id {
        let a = by_id[id];
        let want_d = diameters.iter().find(|(k, _)| *k == a.kind).unwrap().1;
        assert_eq!(
            a.diameter, want_d,
            "diameter of atom {id} (type {})",
            a.kind
        );
        let r = Vec2::new(a.pos.x - d.xlo, a.pos.y - d.ylo);
        let mut w = r;
        boundary.wrap(&mut w);
        // Inside the tilted cell 0 <= y < L_y: wrapping moves x only, so the
        // streaming profile (origin ylo) is the same before and after.
        assert_eq!(w.y, r.y, "atom {id} inside the tilted cell");
        assert!((0.0..lx).contains(&w.x));
        if positions == Positions::Displaced {
            let (m, n) = ((*id % 4) as f64 - 1.0, (*id / 4 % 3) as f64 - 1.0);
            let mut image = r + Vec2::new(m * lx + n * d.xy, n * ly);
            boundary.wrap(&mut image);
            assert!(
                (image - w).norm() <= 1e-13,
                "atom {id}: image ({m}, {n}) wraps to {image:?}, not {w:?}"
            );
            w = image;
        }
        raw.push(r);
        pos.push(w);
        vel.push(if with_velocities {
            // Peculiar velocity c = v - gammadot (y - ylo) x_hat.
            Vec2::new(a.vel.x - gammadot * r.y, a.vel.y)
        } else {
            Vec2::zeros()
        });
        diam.push(a.diameter);
    }
    let pot = HarmonicAttractive::new(u).unwrap();
    let mut particles = Particles::at_rest(pos, diam);
    particles.vel = vel;
    let mut nlist = NeighbourList::new(pot.range(1.4), 0.3).unwrap();
    nlist
        .build(&particles.pos, &particles.diameter, &boundary, |d_ij| {
            pot.range(d_ij)
        })
        .unwrap();
    if positions == Positions::Unwrapped {
        particles.pos = raw;
    }
    let mut force = vec![Vec2::zeros(); particles.len()];
    let sums = pair_forces(
        &particles,
        &nlist,
        &pot,
        &OverlapDamping {
            b: ex["b"].as_f64().unwrap(),
        },
        &boundary,
        &mut force,
    );
    let wc = sums.virial_conservative;
    let wd = sums.virial_dissipative;
    Evaluation {
        forces: index_to_id.iter().copied().zip(force).collect(),
        energy: sums.energy,
        virial: [wc[0] + wd[0], wc[1] + wd[1], wc[2] + wd[2]],
        interacting: sums.interacting,
        overlapping: sums.overlapping,
    }
}

fn case(expected: &Value, u: f64) -> &Value {
    expected["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["u"].as_f64().unwrap() == u)
        .unwrap_or_else(|| panic!("no case u = {u}"))
}

fn reproduce(u: f64, which: &str) {
    let s = load();
    let c = case(&s.expected, u);
    let want = reference(&s.expected, c, which);
    let got = evaluate(&s, u, which == "with_velocities", Positions::Wrapped);
    let bad = compare(&want, &got);
    let worst_force = want
        .forces
        .iter()
        .map(|(id, f)| (got.forces[id] - f).norm())
        .fold(0.0, f64::max);
    let worst_w = (0..3)
        .map(|k| ((got.virial[k] - want.virial[k]) / want.virial[k]).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "u = {u}, {which}: max |dF| = {worst_force:.2e}, energy rel {:.2e}, W rel {worst_w:.2e}",
        ((got.energy - want.energy) / want.energy).abs()
    );
    assert!(
        bad.is_empty(),
        "u = {u}, {which}: {} disagreements:\n{}",
        bad.len(),
        bad.join("\n")
    );
}

#[test]
fn u_2e_4_with_velocities() {
    reproduce(2e-4, "with_velocities");
}

#[test]
fn u_2e_4_conservative_only() {
    reproduce(2e-4, "zero_velocities");
}

#[test]
fn u_5e_3_with_velocities() {
    reproduce(5e-3, "with_velocities");
}

#[test]
fn u_5e_3_conservative_only() {
    reproduce(5e-3, "zero_velocities");
}

/// The damping part alone (with minus without velocities) against LAMMPS's:
/// this isolates the Lees-Edwards image velocities `+- gammadot L_y`, which
/// LAMMPS applied (its README: without them forces differ by up to 0.375).
#[test]
fn damping_part_alone_matches() {
    let s = load();
    for u in [2e-4, 5e-3] {
        let c = case(&s.expected, u);
        let (wv, zv) = (
            reference(&s.expected, c, "with_velocities"),
            reference(&s.expected, c, "zero_velocities"),
        );
        let (gv, gz) = (
            evaluate(&s, u, true, Positions::Wrapped),
            evaluate(&s, u, false, Positions::Wrapped),
        );
        let mut worst: f64 = 0.0;
        for id in wv.forces.keys() {
            let want = wv.forces[id] - zv.forces[id];
            let got = gv.forces[id] - gz.forces[id];
            worst = worst.max((want - got).norm());
        }
        assert!(
            worst <= FORCE_ABS,
            "u = {u}: damping force off by {worst:e}"
        );
    }
}

/// Wrapping positions into the box changes nothing: forces from the
/// unwrapped tilted-cell positions equal those from the wrapped ones to
/// round-off (same neighbour pairs, one minimum-image routine), and atoms
/// moved to other images and wrapped back still reproduce LAMMPS.
#[test]
fn wrapping_does_not_change_forces() {
    let s = load();
    for u in [2e-4, 5e-3] {
        for which in ["with_velocities", "zero_velocities"] {
            let want = reference(&s.expected, case(&s.expected, u), which);
            let got = evaluate(&s, u, which == "with_velocities", Positions::Displaced);
            let bad = compare(&want, &got);
            assert!(
                bad.is_empty(),
                "displaced, u = {u}, {which}:\n{}",
                bad.join("\n")
            );
        }
        let a = evaluate(&s, u, true, Positions::Wrapped);
        let b = evaluate(&s, u, true, Positions::Unwrapped);
        for (id, fa) in &a.forces {
            let fb = b.forces[id];
            assert!((fa - fb).norm() <= 1e-13, "atom {id}: {fa:?} vs {fb:?}");
        }
        assert!((a.energy - b.energy).abs() <= 1e-14 * a.energy.abs());
        assert_eq!(
            (a.interacting, a.overlapping),
            (b.interacting, b.overlapping)
        );
    }
}

/// The reader and the fixture agree on what is in the file.
#[test]
fn data_file_reader() {
    let s = load();
    let d = &s.data;
    assert_eq!(d.atoms.len(), 256);
    assert_eq!((d.xlo, d.ylo), (0.0, 0.0));
    assert_eq!(d.xhi, 18.601439558821635);
    assert_eq!(d.xy, 5.580431867646491);
    let first = &d.atoms[0];
    assert_eq!((first.id, first.kind, first.diameter), (1, 1, 1.0));
    assert_eq!(first.pos, Vec2::new(4.1630650100939945, 3.119191530362965));
    assert_eq!(
        first.vel,
        Vec2::new(0.07089946056074604, 0.026853278726585383)
    );
    let large = d.atoms.iter().filter(|a| a.kind == 2).count();
    assert_eq!(large, 128);
    assert!(d.atoms.iter().all(|a| (a.kind == 2) == (a.id > 128)));
    // Positions are in the tilted cell, not in the rectangle: some x > L_x.
    assert!(d.atoms.iter().any(|a| a.pos.x > d.xhi));
}

/// The comparison helper fails on perturbed data: each perturbation just
/// beyond a tolerance, or a mix-up of atom ids, gives exactly one complaint.
#[test]
fn comparison_helper_can_fail() {
    let s = load();
    for which in ["with_velocities", "zero_velocities"] {
        let c = case(&s.expected, 5e-3);
        let want = reference(&s.expected, c, which);
        assert!(compare(&want, &want).is_empty());
        let f_rms = (want.forces.values().map(|f| f.norm_squared()).sum::<f64>()
            / want.forces.len() as f64)
            .sqrt();

        let complaints = |f: &dyn Fn(&mut Evaluation)| {
            let mut got = want.clone();
            f(&mut got);
            compare(&want, &got)
        };
        // A force component off by 2x the tolerance of that atom.
        let id = 17;
        let tol = FORCE_ABS.max(FORCE_REL * want.forces[&id].norm().max(f_rms));
        assert_eq!(
            complaints(&|g| g.forces.get_mut(&id).unwrap().y += 2.0 * tol).len(),
            1
        );
        // ... but within it, fine.
        assert!(complaints(&|g| g.forces.get_mut(&id).unwrap().y += 0.5 * tol).is_empty());
        // Two atoms' forces swapped (an id-to-index mix-up).
        assert_eq!(
            complaints(&|g| {
                let (a, b) = (g.forces[&3], g.forces[&200]);
                g.forces.insert(3, b);
                g.forces.insert(200, a);
            })
            .len(),
            2
        );
        // A missing atom.
        assert!(
            !complaints(&|g| {
                g.forces.remove(&256);
            })
            .is_empty()
        );
        // Energy off by 2e-8 relative, each virial component by 2e-10.
        assert_eq!(complaints(&|g| g.energy *= 1.0 + 2.0 * ENERGY_REL).len(), 1);
        for k in 0..3 {
            assert_eq!(
                complaints(&|g| g.virial[k] *= 1.0 + 2.0 * VIRIAL_REL).len(),
                1
            );
        }
        // The sign of W_xy (sigma = -P_xy).
        assert_eq!(complaints(&|g| g.virial[2] = -g.virial[2]).len(), 1);
        // Pair counts.
        assert_eq!(complaints(&|g| g.interacting += 1).len(), 1);
        assert_eq!(complaints(&|g| g.overlapping -= 1).len(), 1);
        // A NaN anywhere.
        assert_eq!(complaints(&|g| g.energy = f64::NAN).len(), 1);
        assert_eq!(
            complaints(&|g| g.forces.get_mut(&1).unwrap().x = f64::NAN).len(),
            1
        );
    }
}
