//! A time series of an impact for OVITO and ParaView (`shatter impact
//! --frames-every 1us`), written into `OUT/frames/` as the run goes:
//!
//! * `frames.xyz`: extended XYZ, one frame after another (OVITO and ASE read
//!   it as a trajectory). Per particle `species` (`P`), `pos` \[m\], `velo`
//!   \[m/s\], `radius` \[m\], `fragment` and `broken_beams`; the comment line of
//!   each frame carries `Time` \[s\] and `Step`.
//! * `frame_NNNNN.vtu`: VTK unstructured grid of each frame: the particle
//!   centres as points with a vertex cell each, then a line cell per intact
//!   beam. Point data `id`, `velocity` \[m/s\], `radius` \[m\], `diameter`
//!   \[m\] (for ParaView's Glyph scale), `fragment`, `broken_beams`.
//! * `frames.pvd`: the ParaView collection of the `.vtu` files with each
//!   frame's time \[s\]; rewritten after every frame, so a killed run leaves a
//!   series that opens.
//!
//! `fragment` is the rank by mass of the particle's fragment in that frame
//! (0 the largest; [`crate::analysis::find_fragments`] on the frame's intact
//! beams); `broken_beams` counts the particle's beams broken by then.
//! Frames fall on the first step at or after each multiple of the interval
//! (the time written is the step's own), plus the last step of the run.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use vtkio::model::{
    Attribute, Attributes, ByteOrder, CellType, Cells, DataArray, DataSet, ElementType, UnstructuredGridPiece, Version,
    VertexNumbers, Vtk,
};

use super::ImpactError;
use super::observe::Observer;
use super::record::ImpactRun;

/// The folder of the series inside a run's output folder.
pub const FRAMES_DIR: &str = "frames";
/// The extended XYZ trajectory.
pub const XYZ_FILE: &str = "frames.xyz";
/// The ParaView collection.
pub const PVD_FILE: &str = "frames.pvd";

/// The file name of frame `k`'s grid.
pub fn vtu_name(k: usize) -> String {
    format!("frame_{k:05}.vtu")
}

/// One frame as written: the particles and the intact beams of the state
/// at one step.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Step counter.
    pub step: u64,
    /// Simulated time \[s\].
    pub time_s: f64,
    /// Particle centres \[m\].
    pub positions: Vec<[f64; 3]>,
    /// Particle velocities \[m/s\].
    pub velocities: Vec<[f64; 3]>,
    /// Particle radii \[m\].
    pub radii: Vec<f64>,
    /// Rank by mass of each particle's fragment (0 the largest).
    pub fragment: Vec<u32>,
    /// Broken beams of each particle.
    pub broken_beams: Vec<u32>,
    /// Particle pairs of the intact beams.
    pub intact_beams: Vec<(u32, u32)>,
}

impl Frame {
    /// The frame of `run`'s current state.
    pub fn of(run: &ImpactRun) -> Result<Self, ImpactError> {
        let ps = &run.sim.state.particles;
        let beams = &run.sim.state.beams;
        let n = ps.len();
        let mut broken_beams = vec![0u32; n];
        let mut intact_beams = Vec::with_capacity(beams.len());
        for k in 0..beams.len() {
            let (i, j) = beams.ends(k);
            if beams.is_broken(k) {
                broken_beams[i as usize] += 1;
                broken_beams[j as usize] += 1;
            } else {
                intact_beams.push((i, j));
            }
        }
        let fragmentation = run.fragmentation()?;
        let clock = &run.sim.state.clock;
        Ok(Self {
            step: clock.step,
            time_s: clock.time,
            positions: ps.positions().iter().map(|p| [p.x, p.y, p.z]).collect(),
            velocities: (0..n).map(|i| ps.velocity(i)).map(|v| [v.x, v.y, v.z]).collect(),
            radii: ps.radii().to_vec(),
            fragment: fragmentation.particle_fragment,
            broken_beams,
            intact_beams,
        })
    }

    /// The frame as extended XYZ (one frame of `frames.xyz`).
    pub fn xyz(&self) -> String {
        let mut s = String::with_capacity(160 * (self.positions.len() + 2));
        let _ = writeln!(s, "{}", self.positions.len());
        let _ = writeln!(
            s,
            "Properties=species:S:1:pos:R:3:velo:R:3:radius:R:1:fragment:I:1:broken_beams:I:1 \
             Time={:e} Step={} pbc=\"F F F\"",
            self.time_s, self.step
        );
        for i in 0..self.positions.len() {
            let (p, v) = (self.positions[i], self.velocities[i]);
            let _ = writeln!(
                s,
                "P {:e} {:e} {:e} {:e} {:e} {:e} {:e} {} {}",
                p[0], p[1], p[2], v[0], v[1], v[2], self.radii[i], self.fragment[i], self.broken_beams[i]
            );
        }
        s
    }

    /// The frame as a VTK unstructured grid (vertex cells, then beam lines).
    pub fn vtk(&self) -> Vtk {
        let n = self.positions.len() as u64;
        let m = self.intact_beams.len() as u64;
        let connectivity: Vec<u64> =
            (0..n).chain(self.intact_beams.iter().flat_map(|&(i, j)| [u64::from(i), u64::from(j)])).collect();
        let offsets: Vec<u64> = (1..=n).chain((1..=m).map(|k| n + 2 * k)).collect();
        let types: Vec<CellType> = std::iter::repeat_n(CellType::Vertex, n as usize)
            .chain(std::iter::repeat_n(CellType::Line, m as usize))
            .collect();
        let array = |name: &str, num_comp: u32, data: vtkio::IOBuffer| {
            let elem = if num_comp == 3 {
                ElementType::Vectors
            } else {
                ElementType::Scalars { num_comp, lookup_table: None }
            };
            Attribute::DataArray(DataArray { name: name.into(), elem, data })
        };
        let ints = |v: &[u32]| v.iter().map(|&x| x as i32).collect::<Vec<i32>>().into();
        let point = vec![
            array("id", 1, (0..n as i32).collect::<Vec<i32>>().into()),
            array("velocity", 3, self.velocities.iter().flatten().copied().collect::<Vec<f64>>().into()),
            array("radius", 1, self.radii.clone().into()),
            array("diameter", 1, self.radii.iter().map(|r| 2.0 * r).collect::<Vec<f64>>().into()),
            array("fragment", 1, ints(&self.fragment)),
            array("broken_beams", 1, ints(&self.broken_beams)),
        ];
        Vtk {
            version: Version::new((1, 0)),
            title: format!("shatter impact, step {}, t = {:e} s", self.step, self.time_s),
            byte_order: ByteOrder::LittleEndian,
            file_path: None,
            data: DataSet::inline(UnstructuredGridPiece {
                points: self.positions.iter().flatten().copied().collect::<Vec<f64>>().into(),
                cells: Cells { cell_verts: VertexNumbers::XML { connectivity, offsets }, types },
                data: Attributes { point, cell: Vec::new() },
            }),
        }
    }
}

/// The ParaView collection of `frames` (file name, time \[s\]).
pub fn pvd(frames: &[(String, f64)]) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for (file, t) in frames {
        let _ = writeln!(s, "    <DataSet timestep=\"{t:e}\" group=\"\" part=\"0\" file=\"{file}\"/>");
    }
    s.push_str("  </Collection>\n</VTKFile>\n");
    s
}

/// The observer that writes the series: a frame every [`Self::every_s`] of
/// simulated time (the first before the first step) and one at the end. A
/// file that cannot be written stops the run with the error (the run's
/// other outputs are written as on any failure).
pub struct FrameSeries {
    dir: PathBuf,
    every_s: f64,
    next_s: f64,
    written: Vec<(String, f64)>,
    last_step: Option<u64>,
    xyz: Option<std::io::BufWriter<std::fs::File>>,
    failure: Option<ImpactError>,
}

impl FrameSeries {
    /// A series into `out_dir/frames/` (created, `frames.xyz` emptied), a
    /// frame every `every_s` \[s\] of simulated time from the run's time now.
    pub fn create(out_dir: &Path, every_s: f64, run: &ImpactRun) -> Result<Self, ImpactError> {
        if !(every_s.is_finite() && every_s > 0.0) {
            return Err(ImpactError::Config(format!("--frames-every must be a positive time, got {every_s} s")));
        }
        let dir = out_dir.join(FRAMES_DIR);
        std::fs::create_dir_all(&dir).map_err(|e| ImpactError::io(&dir, e))?;
        let path = dir.join(XYZ_FILE);
        let file = std::fs::File::create(&path).map_err(|e| ImpactError::io(&path, e))?;
        Ok(Self {
            dir,
            every_s,
            next_s: run.sim.state.clock.time,
            written: Vec::new(),
            last_step: None,
            xyz: Some(std::io::BufWriter::new(file)),
            failure: None,
        })
    }

    /// Simulated time between two frames \[s\].
    pub fn every_s(&self) -> f64 {
        self.every_s
    }

    /// The frames written so far: file name of the grid and time \[s\].
    pub fn written(&self) -> &[(String, f64)] {
        &self.written
    }

    /// The folder of the series.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    fn write(&mut self, run: &ImpactRun) -> Result<(), ImpactError> {
        let frame = Frame::of(run)?;
        let xyz_path = self.dir.join(XYZ_FILE);
        if let Some(out) = self.xyz.as_mut() {
            out.write_all(frame.xyz().as_bytes())
                .and_then(|()| out.flush())
                .map_err(|e| ImpactError::io(&xyz_path, e))?;
        }
        let name = vtu_name(self.written.len());
        let path = self.dir.join(&name);
        let mut bytes = Vec::new();
        frame
            .vtk()
            .write_xml(&mut bytes)
            .map_err(|e| ImpactError::io(&path, std::io::Error::other(e.to_string().replace('\n', " "))))?;
        super::write_atomic(&path, &bytes)?;
        self.written.push((name, frame.time_s));
        super::write_atomic(&self.dir.join(PVD_FILE), pvd(&self.written).as_bytes())?;
        self.last_step = Some(frame.step);
        Ok(())
    }

    fn try_write(&mut self, run: &ImpactRun) {
        if self.failure.is_none()
            && let Err(e) = self.write(run)
        {
            self.failure = Some(e);
        }
    }
}

impl Observer for FrameSeries {
    fn frame(&mut self, run: &ImpactRun) {
        let time = run.sim.state.clock.time;
        // Half a step of slack: sums of dt do not hit multiples of `every`.
        let slack = 0.5 * run.dt_s();
        if time + slack < self.next_s {
            return;
        }
        while self.next_s <= time + slack {
            self.next_s += self.every_s;
        }
        self.try_write(run);
    }

    fn finish(&mut self, run: &ImpactRun) {
        if self.last_step != Some(run.sim.state.clock.step) {
            self.try_write(run);
        }
        self.xyz = None;
    }

    fn take_failure(&mut self) -> Option<ImpactError> {
        self.failure.take()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_particles() -> Frame {
        Frame {
            step: 7,
            time_s: 1.5e-6,
            positions: vec![[0.0, 0.0, 1e-3], [2e-4, 0.0, 1e-3]],
            velocities: vec![[0.0, 0.0, -100.0], [1.0, 0.0, -99.0]],
            radii: vec![1e-4, 1e-4],
            fragment: vec![0, 1],
            broken_beams: vec![1, 1],
            intact_beams: vec![],
        }
    }

    #[test]
    fn an_xyz_frame_has_a_count_a_comment_and_a_line_per_particle() {
        let text = two_particles().xyz();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 4);
        assert_eq!(lines[0], "2");
        assert!(lines[1].contains("Time=1.5e-6") && lines[1].contains("Step=7"), "{}", lines[1]);
        assert_eq!(lines[3].split_whitespace().collect::<Vec<_>>()[8..], ["1", "1"]);
    }

    #[test]
    fn the_collection_lists_every_frame_with_its_time() {
        let s = pvd(&[("frame_00000.vtu".into(), 0.0), ("frame_00001.vtu".into(), 1e-6)]);
        assert_eq!(s.matches("<DataSet ").count(), 2);
        assert!(s.contains("timestep=\"1e-6\" group=\"\" part=\"0\" file=\"frame_00001.vtu\""), "{s}");
    }
}
