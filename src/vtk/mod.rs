//! # VTK output (ParaView)
//!
//! A [`Frame`] becomes three VTK XML PolyData files (`.vtp`, written with the `vtkio` crate:
//! binary, base64 inline, uncompressed, 64-bit headers, little-endian, `Float64` for every real
//! number so values read back bit for bit). Uncompressed because vtkio's zlib (level 1) made a
//! frame of an N = 1000 kneading step about 5× slower to write for a file half the size
//! (`examples/vtk_frame_cost.rs`, `notes/paraview.md`); ParaView reads either.
//!
//! - `discs_K.vtp`: one point per disc at `(x, y, 0)` with one vertex cell each; point data
//!   `id` (Int64), `radius`, `velocity` (3 components, z = 0), `angular_velocity` (about z),
//!   `angle`, `coordination` (Int32, force-carrying disc–disc contacts), and with a box
//!   `stress_contribution` (9-component tensor, z row and column 0: `s_p / A` of
//!   [`crate::knead::frame`], in units of F_c / r when the material is cohesive, so that the sum over
//!   the discs is the reduced Love–Weber stress `lw_*` of `series.csv`) and
//!   `stress_contribution_raw` (force per length);
//! - `contacts_K.vtp`: one line cell per contact of the step, from the centre of disc i to the
//!   centre of its partner disc or to the contact point on the wall; **two points per contact**
//!   (not shared), so that point data can carry the contact's own values. Cell data:
//!   `normal_force`, `tangential_force` (units of F_c), `rolling_torque` (units of F_c r),
//!   the same with `_raw` (raw units), `state` (Int32 code of [`crate::knead::frame::ContactState`]:
//!   0 open, 1 stick, 2 slide, 3 roll, 4 cohesive-tension), `gap`, `normal` (3 components),
//!   `disc_i` and `partner` (Int64; the partner is the disc index, or −1 − w for wall w). Point
//!   data: `normal_force`, `abs_normal_force` and their `_raw` forms repeated on both ends (the
//!   Tube filter scales by point scalars, and VTK 9.1's tube skips lines with negative scalars
//!   even "by absolute scalar"). Without cohesion (F_c = 0) the F_c-unit arrays are left out;
//! - `walls_K.vtp`: the box as one closed polyline (4 points), or, without a box, each wall as
//!   a line across the discs' bounding box.
//!
//! [`VtkSeries`] writes these every K steps into a folder and collects them in one `.pvd`
//! (ParaView's collection: each file with its time and `part` 0/1/2 for discs/contacts/walls),
//! written at the end. Every file is written atomically (temporary name + rename).

pub mod series;

pub use series::{PVD_NAME, VtkSeries, Written};

use crate::engine::contacts::Partner;
use crate::knead::frame::{Frame, FrameWalls};
use std::path::{Path, PathBuf};
use thiserror::Error;
use vtkio::model::{
    Attribute, Attributes, ByteOrder, DataSet, IOBuffer, PolyDataPiece, Version, VertexNumbers, Vtk,
};
use vtkio::xml::Compressor;

/// Compression of the binary arrays (see the module docs).
pub const COMPRESSOR: Compressor = Compressor::None;

/// VTK output that could not be written.
#[derive(Debug, Error)]
pub enum VtkError {
    /// Bad settings (e.g. `every` = 0).
    #[error("{0}")]
    Settings(String),
    /// Encoding or writing a file failed.
    #[error("{path}: cannot write: {what}")]
    Write {
        /// The file.
        path: PathBuf,
        /// Cause.
        what: String,
    },
}

/// The three file names of frame `index`.
pub fn file_names(index: usize) -> [String; 3] {
    [
        format!("discs_{index:06}.vtp"),
        format!("contacts_{index:06}.vtp"),
        format!("walls_{index:06}.vtp"),
    ]
}

fn f64s(n: usize, f: impl Fn(usize) -> f64) -> IOBuffer {
    IOBuffer::F64((0..n).map(f).collect())
}

fn vec3(n: usize, f: impl Fn(usize) -> [f64; 2]) -> IOBuffer {
    let mut v = Vec::with_capacity(3 * n);
    for k in 0..n {
        let a = f(k);
        v.extend_from_slice(&[a[0], a[1], 0.0]);
    }
    IOBuffer::F64(v)
}

fn polydata(
    points: Vec<f64>,
    verts: Option<VertexNumbers>,
    lines: Option<VertexNumbers>,
    data: Attributes,
) -> Vtk {
    Vtk {
        version: Version::new_xml(1, 0),
        byte_order: ByteOrder::LittleEndian,
        title: String::new(),
        file_path: None,
        data: DataSet::inline(PolyDataPiece {
            points: IOBuffer::F64(points),
            verts,
            lines,
            polys: None,
            strips: None,
            data,
        }),
    }
}

/// Cells of `n` consecutive groups of `k` points (vertices k = 1, segments k = 2).
fn groups(n: usize, k: usize) -> VertexNumbers {
    VertexNumbers::XML {
        connectivity: (0..(n * k) as u64).collect(),
        offsets: (1..=n as u64).map(|c| c * k as u64).collect(),
    }
}

/// The discs file of a frame.
pub fn discs_vtk(f: &Frame) -> Vtk {
    let d = &f.discs;
    let n = d.len();
    let mut pts = Vec::with_capacity(3 * n);
    for p in d {
        pts.extend_from_slice(&[p.x, p.y, 0.0]);
    }
    let z = f.coordination();
    let mut point = vec![
        Attribute::scalars("id", 1).with_data(IOBuffer::I64((0..n as i64).collect())),
        Attribute::scalars("radius", 1).with_data(f64s(n, |i| d[i].r)),
        Attribute::vectors("velocity").with_data(vec3(n, |i| [d[i].vx, d[i].vy])),
        Attribute::scalars("angular_velocity", 1).with_data(f64s(n, |i| d[i].omega)),
        Attribute::scalars("angle", 1).with_data(f64s(n, |i| d[i].theta)),
        Attribute::scalars("coordination", 1)
            .with_data(IOBuffer::I32(z.iter().map(|&c| c as i32).collect())),
    ];
    if let Some(b) = f.bbox() {
        let area = b.area();
        let s = f.stress_moments();
        let tensor = |scale: f64| {
            let mut v = Vec::with_capacity(9 * n);
            for m in &s {
                v.extend_from_slice(&[
                    m[0] / area * scale,
                    m[1] / area * scale,
                    0.0,
                    m[2] / area * scale,
                    m[3] / area * scale,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                ]);
            }
            IOBuffer::F64(v)
        };
        if f.fc > 0.0 {
            // Reduced like series.csv: sigma r / F_c with r = 1.
            point.push(Attribute::tensors("stress_contribution").with_data(tensor(1.0 / f.fc)));
        }
        point.push(Attribute::tensors("stress_contribution_raw").with_data(tensor(1.0)));
    }
    polydata(
        pts,
        Some(groups(n, 1)),
        None,
        Attributes {
            point,
            cell: Vec::new(),
        },
    )
}

/// The contacts file of a frame.
pub fn contacts_vtk(f: &Frame) -> Vtk {
    let c = &f.contacts;
    let n = c.len();
    let mut pts = Vec::with_capacity(6 * n);
    for k in c {
        let a = &f.discs[k.i as usize];
        let b = f.contact_end(k);
        pts.extend_from_slice(&[a.x, a.y, 0.0, b[0], b[1], 0.0]);
    }
    let fc = f.fc;
    let mut cell = Vec::new();
    let mut point = Vec::new();
    let twice = |g: &dyn Fn(usize) -> f64| IOBuffer::F64((0..2 * n).map(|p| g(p / 2)).collect());
    if fc > 0.0 {
        cell.push(Attribute::scalars("normal_force", 1).with_data(f64s(n, |k| c[k].f_n / fc)));
        cell.push(Attribute::scalars("tangential_force", 1).with_data(f64s(n, |k| c[k].f_t / fc)));
        cell.push(Attribute::scalars("rolling_torque", 1).with_data(f64s(n, |k| c[k].torque / fc)));
        point.push(Attribute::scalars("normal_force", 1).with_data(twice(&|k| c[k].f_n / fc)));
        point.push(
            Attribute::scalars("abs_normal_force", 1).with_data(twice(&|k| c[k].f_n.abs() / fc)),
        );
    }
    cell.push(Attribute::scalars("normal_force_raw", 1).with_data(f64s(n, |k| c[k].f_n)));
    cell.push(Attribute::scalars("tangential_force_raw", 1).with_data(f64s(n, |k| c[k].f_t)));
    cell.push(Attribute::scalars("rolling_torque_raw", 1).with_data(f64s(n, |k| c[k].torque)));
    cell.push(
        Attribute::scalars("state", 1)
            .with_data(IOBuffer::I32(c.iter().map(|k| k.state.code()).collect())),
    );
    cell.push(Attribute::scalars("gap", 1).with_data(f64s(n, |k| c[k].gap)));
    cell.push(Attribute::vectors("normal").with_data(vec3(n, |k| c[k].normal)));
    cell.push(
        Attribute::scalars("disc_i", 1)
            .with_data(IOBuffer::I64(c.iter().map(|k| k.i as i64).collect())),
    );
    cell.push(
        Attribute::scalars("partner", 1).with_data(IOBuffer::I64(
            c.iter()
                .map(|k| match k.partner {
                    Partner::Disc(j) => j as i64,
                    Partner::Wall(w) => -1 - w as i64,
                })
                .collect(),
        )),
    );
    point.push(Attribute::scalars("normal_force_raw", 1).with_data(twice(&|k| c[k].f_n)));
    point.push(Attribute::scalars("abs_normal_force_raw", 1).with_data(twice(&|k| c[k].f_n.abs())));
    polydata(pts, None, Some(groups(n, 2)), Attributes { point, cell })
}

/// The walls file of a frame.
pub fn walls_vtk(f: &Frame) -> Vtk {
    match &f.walls {
        FrameWalls::Box(b) => polydata(
            vec![
                b.xmin, b.ymin, 0.0, b.xmax, b.ymin, 0.0, b.xmax, b.ymax, 0.0, b.xmin, b.ymax, 0.0,
            ],
            None,
            Some(VertexNumbers::XML {
                connectivity: vec![0, 1, 2, 3, 0],
                offsets: vec![5],
            }),
            Attributes::new(),
        ),
        FrameWalls::Planes(planes) => {
            // Each wall as a segment across the discs' bounding box (plus two radii).
            let (mut x0, mut x1, mut y0, mut y1, mut rmax) = (
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
                0.0f64,
            );
            for d in &f.discs {
                x0 = x0.min(d.x);
                x1 = x1.max(d.x);
                y0 = y0.min(d.y);
                y1 = y1.max(d.y);
                rmax = rmax.max(d.r);
            }
            if !x0.is_finite() {
                (x0, x1, y0, y1) = (-1.0, 1.0, -1.0, 1.0);
            }
            let half = 0.5 * ((x1 - x0).hypot(y1 - y0)) + 2.0 * rmax;
            let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
            let mut pts = Vec::with_capacity(6 * planes.len());
            for (p, n) in planes {
                // Foot of the perpendicular from the box centre, then ± half along the wall.
                let s = (cx - p[0]) * n[0] + (cy - p[1]) * n[1];
                let (fx, fy) = (cx - s * n[0], cy - s * n[1]);
                let t = [-n[1], n[0]];
                pts.extend_from_slice(&[
                    fx - half * t[0],
                    fy - half * t[1],
                    0.0,
                    fx + half * t[0],
                    fy + half * t[1],
                    0.0,
                ]);
            }
            polydata(pts, None, Some(groups(planes.len(), 2)), Attributes::new())
        }
    }
}

/// Encode a VTK model as XML bytes (compression [`COMPRESSOR`]).
pub fn encode(vtk: Vtk, path: &Path) -> Result<Vec<u8>, VtkError> {
    let empty = match &vtk.data {
        DataSet::PolyData { pieces, .. } => pieces.iter().any(|p| match p {
            vtkio::model::Piece::Inline(p) => p.num_points() == 0,
            _ => false,
        }),
        _ => false,
    };
    let err = |e: &dyn std::fmt::Display| VtkError::Write {
        path: path.to_path_buf(),
        what: e.to_string(),
    };
    let xml = vtk
        .try_into_xml_format(COMPRESSOR, 0)
        .map_err(|e| err(&e))?;
    let mut buf = Vec::new();
    xml.write(&mut buf).map_err(|e| err(&e))?;
    if empty {
        // vtkio leaves out zero counts (`NumberOfPoints="0"`), which VTK's reader requires: a
        // frame without contacts would be unreadable.
        let text = String::from_utf8(buf).map_err(|e| err(&e))?;
        buf = text
            .replacen("<Piece", "<Piece NumberOfPoints=\"0\"", 1)
            .into_bytes();
    }
    Ok(buf)
}

/// Write `bytes` to `path` atomically (temporary sibling + rename).
pub(crate) fn write_file(path: &Path, bytes: &[u8]) -> Result<(), VtkError> {
    crate::output::write_atomic(path, bytes).map_err(|e| VtkError::Write {
        path: path.to_path_buf(),
        what: format!("{e:#}"),
    })
}

/// Write the three files of frame `index` into `dir`; returns their names.
pub fn write_frame(dir: &Path, index: usize, f: &Frame) -> Result<[String; 3], VtkError> {
    let names = file_names(index);
    for (name, vtk) in names
        .iter()
        .zip([discs_vtk(f), contacts_vtk(f), walls_vtk(f)])
    {
        let p = dir.join(name);
        let bytes = encode(vtk, &p)?;
        write_file(&p, &bytes)?;
    }
    Ok(names)
}
