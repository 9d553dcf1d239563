//! Snapshot pictures: files are written, well-formed, 1:1 aspect, bad input is an error.

use kneader::plot::snapshot::{SnapshotOptions, write_png, write_svg};
use kneader::prepare::{DiscInit, Rect};

fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "not a PNG");
    let be = |o: usize| u32::from_be_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
    (be(16), be(20))
}

#[test]
fn svg_and_png() {
    let dir = std::env::temp_dir().join(format!("kneader-snapshot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let discs = vec![
        DiscInit {
            x: 1.0,
            y: 1.0,
            r: 1.0,
        },
        DiscInit {
            x: 3.0,
            y: 1.0,
            r: 1.0,
        },
        DiscInit {
            x: 2.0,
            y: 2.7,
            r: 1.0,
        },
    ];
    let bbox = Rect {
        xmin: 0.0,
        xmax: 8.0,
        ymin: 0.0,
        ymax: 4.0,
    };
    let opts = SnapshotOptions {
        size_px: 400,
        margin_px: 10,
        title: "three <discs>".into(),
        ..Default::default()
    };
    write_svg(&dir.join("a.svg"), &discs, &bbox, &opts).unwrap();
    let svg = std::fs::read_to_string(dir.join("a.svg")).unwrap();
    assert_eq!(svg.matches("<circle").count(), 3);
    assert!(svg.contains("three &lt;discs&gt;"));
    // Scale 400 px / 8 = 50 px per unit; the first disc: centre (10 + 50, 10 + 28 + 150), r = 50.
    assert!(
        svg.contains(r#"<circle cx="60.00" cy="188.00" r="50.00"/>"#),
        "{svg}"
    );
    write_png(&dir.join("a.png"), &discs, &bbox, &opts).unwrap();
    let (w, h) = png_size(&std::fs::read(dir.join("a.png")).unwrap());
    assert_eq!((w, h), (420, 200 + 20 + 28));

    let vals = Some(vec![0.0, 0.5, 1.0]);
    let opts = SnapshotOptions {
        values: vals,
        value_label: "f".into(),
        ..opts
    };
    write_svg(&dir.join("b.svg"), &discs, &bbox, &opts).unwrap();
    let svg = std::fs::read_to_string(dir.join("b.svg")).unwrap();
    assert!(
        svg.contains(r##"fill="#440154""##) && svg.contains(r##"fill="#fde725""##),
        "viridis ends"
    );
    write_png(&dir.join("b.png"), &discs, &bbox, &opts).unwrap();
    let (w, _) = png_size(&std::fs::read(dir.join("b.png")).unwrap());
    assert!(w > 420, "colour bar adds width");

    let bad = SnapshotOptions {
        values: Some(vec![1.0]),
        ..Default::default()
    };
    assert!(write_svg(&dir.join("c.svg"), &discs, &bbox, &bad).is_err());
    let flat = Rect {
        xmin: 0.0,
        xmax: 1.0,
        ymin: 2.0,
        ymax: 2.0,
    };
    assert!(
        write_png(
            &dir.join("c.png"),
            &discs,
            &flat,
            &SnapshotOptions::default()
        )
        .is_err()
    );
    assert!(
        write_svg(
            &dir.join("no/such/dir/c.svg"),
            &discs,
            &bbox,
            &SnapshotOptions::default()
        )
        .is_err()
    );
    assert!(
        write_png(
            &dir.join("no/such/dir/c.png"),
            &discs,
            &bbox,
            &SnapshotOptions::default()
        )
        .is_err()
    );
    std::fs::remove_dir_all(&dir).ok();
}
