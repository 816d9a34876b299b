//! Export for ParaView through `vtkio`: one poly-data set whose points are
//! the particle centres \[m\], with a vertex cell per particle and a line
//! cell per beam.
//!
//! Point data: `radius` \[m\], `diameter` \[m\] (for the Glyph filter's
//! sphere scale), `mass` \[kg\]. Cell data (vertex cells first, then line
//! cells, 0 on the vertex cells): `beam` (1 on beams), `rest_length` \[m\],
//! `eps_th` \[-\], `theta_th` \[rad\].
//!
//! The extension chooses the format: `.vtp` XML poly data (ParaView's
//! native format), `.vtk` legacy binary.

use std::path::Path;

/// The `vtkio` this module writes with, for readers of its files.
pub use vtkio;

use vtkio::model::{
    Attribute, Attributes, ByteOrder, DataArray, DataSet, ElementType, PolyDataPiece, Version, VertexNumbers, Vtk,
};

use super::{Error, Specimen};

/// The poly-data model of `specimen`.
pub fn model(specimen: &Specimen) -> Vtk {
    let ps = &specimen.particles;
    let bs = &specimen.beams;
    let points: Vec<f64> = ps.iter().flat_map(|p| [p.position.x, p.position.y, p.position.z]).collect();
    let verts =
        VertexNumbers::XML { connectivity: (0..ps.len() as u64).collect(), offsets: (1..=ps.len() as u64).collect() };
    let lines = VertexNumbers::XML {
        connectivity: bs.iter().flat_map(|b| [u64::from(b.i), u64::from(b.j)]).collect(),
        offsets: (1..=bs.len() as u64).map(|k| 2 * k).collect(),
    };
    let scalars = |name: &str, data: Vec<f64>| {
        Attribute::DataArray(DataArray {
            name: name.into(),
            elem: ElementType::Scalars { num_comp: 1, lookup_table: None },
            data: data.into(),
        })
    };
    let per_cell = |f: &dyn Fn(usize) -> f64| -> Vec<f64> {
        std::iter::repeat_n(0.0, ps.len()).chain((0..bs.len()).map(f)).collect()
    };
    let data = Attributes {
        point: vec![
            scalars("radius", ps.iter().map(|p| p.radius).collect()),
            scalars("diameter", ps.iter().map(|p| 2.0 * p.radius).collect()),
            scalars("mass", ps.iter().map(|p| p.mass).collect()),
        ],
        cell: vec![
            scalars("beam", per_cell(&|_| 1.0)),
            scalars("rest_length", per_cell(&|k| bs[k].reference.l0)),
            scalars("eps_th", per_cell(&|k| bs[k].eps_th)),
            scalars("theta_th", per_cell(&|k| bs[k].theta_th)),
        ],
    };
    Vtk {
        version: Version::new((1, 0)),
        title: format!("shatter specimen (seed {})", specimen.params.seed),
        byte_order: ByteOrder::LittleEndian,
        file_path: None,
        data: DataSet::inline(PolyDataPiece {
            points: points.into(),
            verts: Some(verts),
            lines: Some(lines),
            polys: None,
            strips: None,
            data,
        }),
    }
}

/// Writes `specimen` to `path` (`.vtp` or `.vtk`).
pub fn export(specimen: &Specimen, path: &Path) -> Result<(), Error> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    let mut vtk = model(specimen);
    match ext {
        "vtp" => {}
        "vtk" => {
            vtk.version = Version::new((4, 2));
            if let DataSet::PolyData { pieces, .. } = &mut vtk.data {
                for piece in pieces {
                    if let vtkio::model::Piece::Inline(p) = piece {
                        legacy_cells(p);
                    }
                }
            }
        }
        _ => {
            return Err(Error::Parameter(format!(
                "VTK output `{}` needs the extension .vtp (XML poly data) or .vtk (legacy)",
                path.display()
            )));
        }
    }
    vtk.export(path).map_err(|e| {
        Error::Io(std::io::Error::other(format!(
            "cannot write {}: {}",
            path.display(),
            e.to_string().replace('\n', " ")
        )))
    })
}

/// Converts XML-style cell lists to the legacy layout `n i_1 .. i_n`.
fn legacy_cells(p: &mut PolyDataPiece) {
    for cells in [&mut p.verts, &mut p.lines].into_iter().flatten() {
        if let VertexNumbers::XML { connectivity, offsets } = cells {
            let mut vertices = Vec::with_capacity(connectivity.len() + offsets.len());
            let mut start = 0;
            for &end in offsets.iter() {
                vertices.push((end - start) as u32);
                vertices.extend(connectivity[start as usize..end as usize].iter().map(|&v| v as u32));
                start = end;
            }
            *cells = VertexNumbers::Legacy { num_cells: offsets.len() as u32, vertices };
        }
    }
}
