//! Time of writing one VTK frame (three `.vtp` files) of a saved state, median of R writes,
//! and for comparison the encoding with vtkio's zlib at level 1:
//! `cargo run --release --example vtk_frame_cost -- STATE_DIR [R]` (notes/paraview.md).

use kneader::knead::frame::Frame;
use kneader::vtk::{contacts_vtk, discs_vtk, encode, walls_vtk, write_frame};
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = std::path::PathBuf::from(args.get(1).expect("usage: vtk_frame_cost STATE_DIR [R]"));
    let reps: usize = args.get(2).map_or(30, |s| s.parse().expect("R"));
    let f = Frame::read(&dir, 0.0).expect("a saved state");
    let out = std::env::temp_dir().join(format!("kneader-vtk-cost-{}", std::process::id()));
    std::fs::create_dir_all(&out).unwrap();
    let (mut total, mut build, mut enc, mut zlib) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut bytes, mut zbytes) = (0, 0);
    for k in 0..reps {
        let t = Instant::now();
        write_frame(&out, k, &f).unwrap();
        total.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        let v = [discs_vtk(&f), contacts_vtk(&f), walls_vtk(&f)];
        build.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        bytes = v
            .into_iter()
            .map(|v| encode(v, &out).unwrap().len())
            .sum::<usize>();
        enc.push(t.elapsed().as_secs_f64());
        let v = [discs_vtk(&f), contacts_vtk(&f), walls_vtk(&f)];
        let t = Instant::now();
        zbytes = v
            .into_iter()
            .map(|v| {
                let x = v
                    .try_into_xml_format(vtkio::xml::Compressor::ZLib, 1)
                    .unwrap();
                let mut b = Vec::new();
                x.write(&mut b).unwrap();
                b.len()
            })
            .sum::<usize>();
        zlib.push(t.elapsed().as_secs_f64());
    }
    std::fs::remove_dir_all(&out).ok();
    println!(
        "{} discs, {} contacts: {:.2} ms per frame (median of {reps}; building the arrays {:.2} ms, encoding {:.2} ms), {:.0} kB per frame; with zlib level 1: encoding {:.2} ms, {:.0} kB",
        f.discs.len(),
        f.contacts.len(),
        1e3 * median(total),
        1e3 * median(build),
        1e3 * median(enc),
        bytes as f64 / 1e3,
        1e3 * median(zlib),
        zbytes as f64 / 1e3
    );
}
