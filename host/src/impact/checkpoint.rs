//! Checkpoints: the complete persistent state of an [`ImpactRun`] in one
//! binary file, `DIR/checkpoint/checkpoint.bin`, so that `--resume DIR`
//! continues a killed run bit-identically.
//!
//! What is saved: the exact [`Model`] and the kernel's [`State`] (every
//! column of both arenas up to its length, the Nordsieck vectors as raw
//! `f64` bits, the lengths, `dt`, the `primed` flag, the clock and the
//! energy ledger), both in the kernel's own encoding
//! ([`shatter_kernel::codec`]: the field lists live in the kernel, declared
//! once), then this driver's records (break events, energy series, contact
//! and break times, initial positions, configuration), each in the same
//! encoding from its field list (`codec_struct!` beside the record's type). The stepper is scratch: a fresh one reproduces the run
//! (the kernel rebuilds its neighbour list and beam tables canonically).
//!
//! Layout: the magic `SHATCKPT`, a little-endian `u32` version, the payload
//! (fixed-width little-endian fields, lengths as `u64`), and a trailing
//! FNV-1a 64 hash of everything before it. A file is written beside its
//! place and renamed.

use std::path::{Path, PathBuf};

use shatter_kernel::codec::Codec;
use shatter_kernel::math::Vec3;
use shatter_kernel::sets::{BeamArena, HistoryArena, ParticleArena};
use shatter_kernel::state::StateHeader;
use shatter_kernel::{BreakEvent, Capacity, Model, State, Stepper};

use super::observe::Observer;
use super::record::{EnergySample, ImpactRun, SpecimenInfo};
use super::termination::Termination;
use super::{ImpactConfig, ImpactError};
use crate::files::{self, Writer, fnv1a64};
use crate::simulation::Simulation;
use crate::storage::VecStorage;

/// The checkpoint folder inside a run's output folder.
pub const DIR: &str = "checkpoint";
/// The checkpoint file inside [`DIR`].
pub const FILE: &str = "checkpoint.bin";
const MAGIC: &[u8; 8] = b"SHATCKPT";
/// Format version; a file of another version is refused.
pub const VERSION: u32 = 6;

/// The fingerprint of the records' fields ([`Codec::LAYOUT`]: the names and
/// types of the [`Model`]'s parameter structs and of this driver's
/// records), written after the version: a parameter added to the kernel's
/// types changes it, and a checkpoint of before is refused by that reason
/// instead of decoding shifted bytes, without a version to raise by hand.
pub const LAYOUT: u64 = shatter_kernel::codec::layout(
    "checkpoint",
    &[Model::LAYOUT, SpecimenInfo::LAYOUT, BreakEvent::LAYOUT, EnergySample::LAYOUT, Termination::LAYOUT],
);

/// The checkpoint file of the run whose output folder is `out_dir`.
pub fn path_in(out_dir: &Path) -> PathBuf {
    out_dir.join(DIR).join(FILE)
}

/// The observer that writes the checkpoints of a run: every
/// [`ImpactConfig::checkpoint_every`] steps, into `OUT/checkpoint/`. The
/// first frame (the start, or the step a resumed run was saved at) is not
/// written again. A checkpoint that cannot be written ends the run
/// ([`Observer::take_failure`]): a run that can no longer be resumed
/// should not go on for hours unnoticed.
pub struct Checkpoints {
    every: Option<u64>,
    dir: PathBuf,
    last_step: Option<u64>,
    failure: Option<ImpactError>,
}

impl Checkpoints {
    /// The checkpoints `config` asks for (none without `checkpoint_every`).
    pub fn of(config: &ImpactConfig) -> Self {
        Self { every: config.checkpoint_every, dir: config.out_dir.join(DIR), last_step: None, failure: None }
    }
}

impl Observer for Checkpoints {
    fn frame(&mut self, run: &ImpactRun) {
        let Some(every) = self.every else { return };
        let step = run.sim.state.clock.step;
        let first = self.last_step.replace(step).is_none();
        if !first && self.failure.is_none() && step.is_multiple_of(every) {
            self.failure = save(run, &self.dir).err();
        }
    }

    fn finish(&mut self, _: &ImpactRun) {}

    fn take_failure(&mut self) -> Option<ImpactError> {
        self.failure.take()
    }
}

/// Writes `run` into `dir` (created if missing) as [`FILE`].
pub fn save(run: &ImpactRun, dir: &Path) -> Result<(), ImpactError> {
    std::fs::create_dir_all(dir).map_err(|e| ImpactError::io(dir, e))?;
    super::write_atomic(&dir.join(FILE), &to_bytes(run))
}

/// Reads the checkpoint of the run in `out_dir`; the restored run writes
/// its outputs there.
pub fn load(out_dir: &Path) -> Result<ImpactRun, ImpactError> {
    let path = path_in(out_dir);
    let bytes = std::fs::read(&path).map_err(|e| {
        ImpactError::Checkpoint(format!(
            "cannot read {}: {e} (was the run started with --checkpoint-every?)",
            path.display()
        ))
    })?;
    let mut run = from_bytes(&bytes).map_err(|m| ImpactError::Checkpoint(format!("{}: {m}", path.display())))?;
    run.config.out_dir = out_dir.to_path_buf();
    Ok(run)
}

/// The bytes of a checkpoint of `run`.
pub fn to_bytes(run: &ImpactRun) -> Vec<u8> {
    let mut w = Writer::default();
    w.raw(MAGIC);
    w.u32(VERSION);
    w.u64(LAYOUT);
    w.blob(&serde_json::to_vec(&run.config).expect("the configuration serialises"));
    w.put(&run.sim.model);
    run.sim.state.encode(&mut w);

    let c = run.sim.stepper.capacity();
    for v in [c.particles, c.beams, c.contacts, c.neighbours, c.events, c.grid_buckets] {
        w.u64(v as u64);
    }

    w.put(&run.specimen);
    w.u64(run.initial_positions.len() as u64);
    run.initial_positions.iter().for_each(|v| w.vec3(v));
    w.u64(run.events.len() as u64);
    run.events.iter().for_each(|e| w.put(e));
    w.u64(run.events_lost);
    w.u64(run.energy_series.len() as u64);
    run.energy_series.iter().for_each(|r| w.put(r));
    w.put(&run.termination);
    w.f64(run.wall_seconds());

    w.finish_with_checksum()
}

/// The run saved in `bytes`; the error says what is wrong, in one line.
pub fn from_bytes(bytes: &[u8]) -> Result<ImpactRun, String> {
    if bytes.len() < MAGIC.len() + 20 || &bytes[..MAGIC.len()] != MAGIC {
        return Err("not a shatter checkpoint (bad magic)".into());
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
    if version != VERSION {
        return Err(format!("checkpoint version {version}, this build reads version {VERSION}"));
    }
    let (body, tail) = bytes.split_at(bytes.len() - 8);
    if fnv1a64(body) != u64::from_le_bytes(tail.try_into().expect("8 bytes")) {
        return Err("checksum mismatch (truncated or corrupted file)".into());
    }
    let layout = u64::from_le_bytes(bytes[12..20].try_into().expect("8 bytes"));
    if layout != LAYOUT {
        return Err(format!(
            "written with other model parameters (layout {layout:016x}, this build's {LAYOUT:016x}: a parameter was \
             added or removed since)"
        ));
    }
    let mut r = Reader(files::Reader::new(body, 20));
    // Checkpoints of before the readings were one struct nested the bond
    // readings (crate::material::readings::lift_nested_bond).
    let config: ImpactConfig = serde_json::from_slice(r.blob()?)
        .and_then(|mut v| {
            crate::material::readings::lift_nested_bond(&mut v);
            serde_json::from_value(v)
        })
        .map_err(|e| format!("bad configuration in checkpoint: {e}"))?;
    let model = Model::decode(r.0.source()).map_err(|e| format!("bad model in checkpoint: {e}"))?;
    model.validate().map_err(|e| format!("bad model in checkpoint: {e}"))?;
    let header = StateHeader::decode(r.0.source()).map_err(|e| format!("bad state: {e}"))?;
    // Every allocation is bounded by what the file holds: the lengths by
    // its size (each entry takes bytes), the capacities by the lengths (a
    // run allocates its arenas at the specimen's size).
    let (n, nb) = (header.particles, header.beams);
    let roomy = |cap: usize, len: usize| cap <= 2 * len + 1024;
    if n > bytes.len() || nb > bytes.len() {
        return Err(format!("implausible length {n} / {nb}"));
    }
    if !roomy(header.particle_capacity, n) || !roomy(header.beam_capacity, nb) {
        return Err(format!("implausible capacity {} / {}", header.particle_capacity, header.beam_capacity));
    }
    if let Some(springs) = header.spring_capacity
        && springs > 4 * Capacity::for_sets(n, nb).contacts + 4096
    {
        return Err(format!("implausible contact-history capacity {springs}"));
    }
    let arenas = (ParticleArena::allocate(header.particle_capacity), BeamArena::allocate(header.beam_capacity));
    let history = header.spring_capacity.map(HistoryArena::allocate);
    let state = State::<VecStorage>::decode(header, arenas.0, arenas.1, history, r.0.source())
        .map_err(|e| format!("bad state: {e}"))?;
    let mut c = [0usize; 6];
    for v in &mut c {
        *v = r.len()?;
    }
    let cap =
        Capacity { particles: c[0], beams: c[1], contacts: c[2], neighbours: c[3], events: c[4], grid_buckets: c[5] };
    let usual = Capacity::for_sets(n, nb);
    let sizes = [
        (cap.particles, usual.particles),
        (cap.beams, usual.beams),
        (cap.contacts, usual.contacts),
        (cap.neighbours, usual.neighbours),
        (cap.events, usual.events),
        (cap.grid_buckets, usual.grid_buckets),
    ];
    let plausible = sizes.iter().all(|&(c, u)| c <= 4 * u + 4096);
    if cap.particles < n || cap.beams < nb || !cap.grid_buckets.is_power_of_two() || !plausible {
        return Err("bad stepper capacity".into());
    }

    let info: SpecimenInfo = r.0.get().map_err(truncated)?;
    let n0 = r.len()?;
    if n0 != n {
        return Err(format!("{n0} initial positions for {n} particles"));
    }
    let initial_positions = (0..n0).map(|_| r.vec3()).collect::<Result<Vec<_>, _>>()?;
    let ne = r.len()?;
    let mut events = Vec::with_capacity(ne.min(nb));
    for _ in 0..ne {
        let e: BreakEvent = r.0.get().map_err(|_| "bad break event (truncated or an unknown mode)".to_string())?;
        if e.beam as usize >= nb {
            return Err(format!("break event of missing beam {}", e.beam));
        }
        events.push(e);
    }
    let events_lost = r.u64()?;
    let ns = r.len()?;
    let mut energy_series = Vec::with_capacity(ns.min(1 << 24));
    for _ in 0..ns {
        energy_series.push(r.0.get::<EnergySample>().map_err(truncated)?);
    }
    let termination: Termination = r.0.get().map_err(truncated)?;
    let wall = r.f64()?;
    if r.0.remaining() != 0 {
        return Err(format!("{} unexpected bytes at the end", r.0.remaining()));
    }

    let mut sim = Simulation::with_capacity(model, &[], &[], Capacity::for_sets(0, 0)).map_err(|e| e.to_string())?;
    sim.state = state;
    sim.stepper = Stepper::allocate(cap);
    let mut run = ImpactRun::assemble(config, sim, initial_positions, info);
    run.events = events;
    run.events_lost = events_lost;
    run.energy_series = energy_series;
    run.termination = termination;
    run.wall_before_s = wall;
    Ok(run)
}

/// The checkpoint's fields: [`files::Reader`] with the format's messages,
/// and counts bounded by the file's size.
struct Reader<'a>(files::Reader<'a>);

fn truncated(_: files::Truncated) -> String {
    "truncated file".into()
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        self.0.take(n).map_err(truncated)
    }
    fn u64(&mut self) -> Result<u64, String> {
        self.0.u64().map_err(truncated)
    }
    /// A length or count, bounded by the file's size (so a corrupt length
    /// cannot ask for a huge allocation; capacities may exceed what the
    /// file holds, hence 8 per byte rather than the bytes left).
    fn len(&mut self) -> Result<usize, String> {
        let v = self.u64()?;
        let limit = (self.0.position() + self.0.remaining()) as u64 * 8;
        if v > limit {
            return Err(format!("implausible length {v}"));
        }
        Ok(v as usize)
    }
    fn f64(&mut self) -> Result<f64, String> {
        self.0.f64().map_err(truncated)
    }
    fn vec3(&mut self) -> Result<Vec3, String> {
        self.0.vec3().map_err(truncated)
    }
    fn blob(&mut self) -> Result<&'a [u8], String> {
        let n = self.len()?;
        self.take(n)
    }
}
