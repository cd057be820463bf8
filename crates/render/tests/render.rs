//! Pictures of a small configuration placed by hand: sizes, colours of
//! disks, background and contact lines at known pixels, periodic images
//! across both edges, caption, errors.

use rheodisk_render::{
    ColorMode, ContactKind, Frame, Image, Layout, RenderError, RenderOptions, find_contacts,
    palette, render, render_svg, write_png,
};

const LX: f64 = 8.0;
const LY: f64 = 6.0;
const TILT: f64 = 1.0;
const RANGE: f64 = 0.1;

/// Seven disks in an 8 x 6 box with tilt 1:
/// 0, 1: small, overlapping (r = 0.8): a repulsive contact;
/// 2, 3: large, at x = r/d = 1 + RANGE/2: an attractive contact;
/// 4: small, crossing the right edge;
/// 5: a wall disk;
/// 6: small, crossing the top edge.
fn frame() -> Frame {
    let large_gap = 1.4 * (1.0 + RANGE / 2.0);
    Frame {
        step: 1234,
        box_lengths: (LX, LY),
        tilt: TILT,
        pos: vec![
            [2.0, 3.0],
            [2.8, 3.0],
            [5.0, 3.0],
            [5.0 + large_gap, 3.0],
            [7.8, 1.5],
            [1.0, 0.8],
            [4.0, 5.8],
        ],
        vel: None,
        diameter: vec![1.0, 1.0, 1.4, 1.4, 1.0, 1.0, 1.0],
        mass: vec![1.0; 7],
        type_id: vec![0, 0, 1, 1, 0, 2, 0],
        type_names: vec!["small".into(), "large".into(), "wall".into()],
        id: (0..7).collect(),
        contacts: None,
        log: vec![
            ("strain".into(), 0.25),
            ("phi".into(), 0.84),
            ("u".into(), RANGE / 2.0),
            ("attraction_range".into(), RANGE),
        ],
        vectors: Vec::new(),
    }
}

fn options() -> RenderOptions {
    RenderOptions {
        width: 800,
        ..RenderOptions::default()
    }
}

/// The colour of the pixel under the box point `p`.
fn at(img: &Image, layout: &Layout, p: [f64; 2]) -> [u8; 3] {
    let q = layout.to_pixel(p);
    img.pixel(q[0].floor() as u32, q[1].floor() as u32)
}

#[test]
fn contacts_of_the_fixed_configuration() {
    let c = find_contacts(&frame(), RANGE);
    let pairs: Vec<_> = c.iter().map(|c| (c.i, c.j, c.kind)).collect();
    assert_eq!(
        pairs,
        [
            (0, 1, ContactKind::Repulsive),
            (2, 3, ContactKind::Attractive)
        ]
    );
    assert!((c[1].x - (1.0 + RANGE / 2.0)).abs() < 1e-12);
    // Without attraction range only the overlap is a contact.
    assert_eq!(find_contacts(&frame(), 0.0).len(), 1);
}

#[test]
fn image_has_the_layout_size() {
    let f = frame();
    let img = render(&f, &options()).unwrap();
    let layout = Layout::new(f.box_lengths, &options()).unwrap();
    assert_eq!((img.width(), img.height()), (layout.width, layout.height));
    assert_eq!(img.width(), 800);
    // Box aspect 6/8 plus caption and legend strips.
    assert!(layout.box_height > 0.74 * layout.box_width);
    assert!(img.height() as f64 > layout.box_height + 2.0 * layout.font_size);
    assert_eq!(img.as_raw().len(), 3 * 800 * img.height() as usize);
}

#[test]
fn disks_background_and_contact_lines_have_their_colours() {
    let f = frame();
    let img = render(&f, &options()).unwrap();
    let l = Layout::new(f.box_lengths, &options()).unwrap();
    // Inside the disks, away from the lines.
    assert_eq!(at(&img, &l, [2.0, 2.7]), palette::SMALL);
    assert_eq!(at(&img, &l, [5.0, 3.35]), palette::LARGE);
    assert_eq!(at(&img, &l, [1.0, 0.8]), palette::WALL);
    // Empty space inside the box, and outside it.
    assert_eq!(at(&img, &l, [4.0, 4.5]), palette::BACKGROUND);
    assert_eq!(
        img.pixel(1, (l.box_top + 0.5 * l.box_height) as u32),
        palette::BACKGROUND
    );
    // Midpoints of the contact lines.
    assert_eq!(at(&img, &l, [2.4, 3.0]), palette::REPULSIVE);
    let mid = 5.0 + 0.5 * 1.4 * (1.0 + RANGE / 2.0);
    assert_eq!(at(&img, &l, [mid, 3.0]), palette::ATTRACTIVE);
}

#[test]
fn disks_crossing_an_edge_show_up_at_the_other_side() {
    let f = frame();
    let img = render(&f, &options()).unwrap();
    let l = Layout::new(f.box_lengths, &options()).unwrap();
    // Disk 4 at x = 7.8 reaches 0.3 past the right edge: its image is at -0.2.
    assert_eq!(at(&img, &l, [0.15, 1.5]), palette::SMALL);
    assert_eq!(at(&img, &l, [7.9, 1.5]), palette::SMALL);
    // Disk 6 at y = 5.8 crosses the top edge: its image below the box sits
    // at (4 - tilt, -0.2), not at x = 4.
    assert_eq!(at(&img, &l, [4.0 - TILT, 0.15]), palette::SMALL);
    assert_eq!(at(&img, &l, [4.0, 0.15]), palette::BACKGROUND);
    // Without the images the left edge is empty.
    let mut g = f.clone();
    g.pos[4] = [7.0, 1.5];
    let img = render(&g, &options()).unwrap();
    assert_eq!(at(&img, &l, [0.15, 1.5]), palette::BACKGROUND);
}

#[test]
fn contacts_can_be_hidden() {
    let f = frame();
    let o = RenderOptions {
        show_contacts: false,
        ..options()
    };
    let img = render(&f, &o).unwrap();
    let l = Layout::new(f.box_lengths, &o).unwrap();
    assert_eq!(at(&img, &l, [2.4, 3.0]), palette::SMALL);
    let mid = 5.0 + 0.5 * 1.4 * (1.0 + RANGE / 2.0);
    assert_eq!(at(&img, &l, [mid, 3.0]), palette::BACKGROUND);
}

#[test]
fn attraction_range_option_overrides_the_logged_one() {
    let f = frame();
    let o = RenderOptions {
        attraction_range: Some(0.0),
        ..options()
    };
    let img = render(&f, &o).unwrap();
    let l = Layout::new(f.box_lengths, &o).unwrap();
    let mid = 5.0 + 0.5 * 1.4 * (1.0 + RANGE / 2.0);
    assert_eq!(at(&img, &l, [mid, 3.0]), palette::BACKGROUND);
    assert_eq!(at(&img, &l, [2.4, 3.0]), palette::REPULSIVE);
}

#[test]
fn speed_mode_colours_the_fastest_disk_yellow() {
    let mut f = frame();
    let mut v = vec![[0.0, 0.0]; f.len()];
    v[2] = [3.0, 4.0];
    f.vel = Some(v);
    let o = RenderOptions {
        color_mode: ColorMode::Speed,
        show_contacts: false,
        ..options()
    };
    let img = render(&f, &o).unwrap();
    let l = Layout::new(f.box_lengths, &o).unwrap();
    let c = at(&img, &l, [5.0, 3.0]);
    assert!(c[0] > 200 && c[1] > 200 && c[2] < 80, "{c:?}");
    let slow = at(&img, &l, [2.0, 3.0]);
    assert!(slow[0] < 100 && slow[2] > 60, "{slow:?}");
    assert!(render_svg(&f, &o).unwrap().contains("speed |v|"));
}

#[test]
fn nonaffine_mode_subtracts_the_shear_profile() {
    let mut f = frame();
    let rate = 0.5;
    f.log.push(("shear_rate".into(), rate));
    // Every disk moves with the affine profile except disk 2, 1 faster.
    let mut v: Vec<[f64; 2]> = f.pos.iter().map(|p| [rate * p[1], 0.0]).collect();
    v[2][0] += 1.0;
    f.vel = Some(v);
    let o = RenderOptions {
        color_mode: ColorMode::Nonaffine,
        show_contacts: false,
        ..options()
    };
    let img = render(&f, &o).unwrap();
    let l = Layout::new(f.box_lengths, &o).unwrap();
    // Zero non-affine velocity is the white middle of the diverging map.
    assert_eq!(at(&img, &l, [2.0, 3.0]), [247, 247, 247]);
    let c = at(&img, &l, [5.0, 3.0]);
    assert!(c[0] > 150 && c[2] < 80, "{c:?}");
}

#[test]
fn caption_shows_strain_n_phi_and_u() {
    let svg = render_svg(&frame(), &options()).unwrap();
    assert!(svg.starts_with("<svg"));
    assert!(svg.contains("strain γ = 0.25"), "{svg}");
    assert!(svg.contains("N = 7"));
    assert!(svg.contains("φ = 0.84"));
    assert!(svg.contains("u = 0.05"));
    assert!(svg.contains("repulsive") && svg.contains("attractive"));
    // Seven disks plus the two images of disks crossing an edge.
    assert_eq!(svg.matches("<circle").count(), 9);
    assert!(svg.contains("clip-path"));
}

#[test]
fn png_file_decodes_to_the_image() {
    let f = frame();
    let path = std::env::temp_dir().join(format!("rheodisk-render-{}.png", std::process::id()));
    write_png(&f, &options(), &path).unwrap();
    let img = render(&f, &options()).unwrap();
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    std::fs::remove_file(&path).unwrap();
    assert_eq!((info.width, info.height), (img.width(), img.height()));
    assert_eq!(&buf[..info.buffer_size()], img.as_raw());
}

#[test]
fn colour_mode_names_round_trip() {
    for &name in ColorMode::NAMES {
        let m: ColorMode = name.parse().unwrap();
        assert_eq!(m.to_string(), name);
    }
    assert_eq!(
        "Non-Affine".parse::<ColorMode>().unwrap(),
        ColorMode::Nonaffine
    );
}

#[test]
fn unknown_colour_mode_names_the_value_and_the_allowed_ones() {
    let err = "rainbow".parse::<ColorMode>().unwrap_err();
    assert!(matches!(err, RenderError::UnknownColorMode { ref given, .. } if given == "rainbow"));
    let msg = err.to_string();
    assert!(msg.contains("rainbow"), "{msg}");
    assert!(msg.contains("species, contacts, speed, nonaffine"), "{msg}");
}

#[test]
fn velocity_modes_without_velocities_fail() {
    for mode in [ColorMode::Nonaffine, ColorMode::Speed] {
        let o = RenderOptions {
            color_mode: mode,
            ..options()
        };
        let err = render(&frame(), &o).unwrap_err();
        assert!(
            matches!(err, RenderError::MissingVelocities { mode: m } if m == mode),
            "{err}"
        );
    }
    let mut f = frame();
    f.vel = Some(vec![[0.0, 0.0]; f.len()]);
    let o = RenderOptions {
        color_mode: ColorMode::Nonaffine,
        ..options()
    };
    assert!(matches!(render(&f, &o), Err(RenderError::MissingShearRate)));
    let o = RenderOptions {
        shear_rate: Some(1e-3),
        ..o
    };
    assert!(render(&f, &o).is_ok());
}

#[test]
fn bad_frames_and_sizes_fail() {
    let empty = Frame {
        box_lengths: (LX, LY),
        ..Frame::default()
    };
    assert!(matches!(
        render(&empty, &options()),
        Err(RenderError::EmptyFrame)
    ));
    let o = RenderOptions {
        width: 0,
        ..options()
    };
    assert!(matches!(
        render(&frame(), &o),
        Err(RenderError::TooSmall { width: 0, .. })
    ));
    let mut f = frame();
    f.diameter.pop();
    assert!(matches!(
        render(&f, &options()),
        Err(RenderError::LengthMismatch {
            field: "diameter",
            expected: 7,
            found: 6
        })
    ));
    let mut f = frame();
    f.box_lengths = (0.0, LY);
    assert!(matches!(
        render(&f, &options()),
        Err(RenderError::BadBox { .. })
    ));
    let mut f = frame();
    f.pos[3][0] = f64::NAN;
    assert!(matches!(
        render(&f, &options()),
        Err(RenderError::NonFinite { index: 3 })
    ));
}

#[test]
fn contact_mode_uses_recorded_contact_numbers() {
    let mut f = frame();
    let o = RenderOptions {
        color_mode: ColorMode::Contacts,
        show_contacts: false,
        ..options()
    };
    let l = Layout::new(f.box_lengths, &o).unwrap();
    let counted = render(&f, &o).unwrap();
    // Disks 0 and 1 have one contact each, disk 4 none.
    assert_eq!(at(&counted, &l, [2.0, 2.7]), at(&counted, &l, [2.8, 2.7]));
    assert_ne!(at(&counted, &l, [2.0, 2.7]), at(&counted, &l, [7.8, 1.5]));
    // Recorded numbers win: give disk 4 one contact too.
    let mut z = vec![0; f.len()];
    z[0] = 1;
    z[1] = 1;
    z[4] = 1;
    f.contacts = Some(z);
    let recorded = render(&f, &o).unwrap();
    assert_eq!(at(&recorded, &l, [2.0, 2.7]), at(&recorded, &l, [7.8, 1.5]));
    assert!(render_svg(&f, &o).unwrap().contains(">6+<"));
}

#[test]
fn rendering_twice_gives_the_same_bits() {
    let f = frame();
    assert_eq!(
        render(&f, &options()).unwrap(),
        render(&f, &options()).unwrap()
    );
}
