//! Checkpoints: the complete persistent state of an [`ImpactRun`] in one
//! binary file, `DIR/checkpoint/checkpoint.bin`, so that `--resume DIR`
//! continues a killed run bit-identically.
//!
//! What is saved: every buffer of the particle and beam arenas up to their
//! length (the Nordsieck vectors as raw `f64` bits), the beam set's length
//! and live count, the particle set's `dt` and `primed` flag, the clock, the
//! energy ledger, the exact [`Model`], and the driver's trackers (break
//! events, energy series, contact and break times, initial positions,
//! configuration). The stepper is scratch: a fresh one reproduces the run
//! (the kernel rebuilds its neighbour list and beam tables canonically).
//!
//! Layout: the magic `SHATCKPT`, a little-endian `u32` version, the payload
//! (fixed-width little-endian fields, lengths as `u64`), and a trailing
//! FNV-1a 64 hash of everything before it. A file is written beside its
//! place and renamed.

use std::path::{Path, PathBuf};

use shatter_kernel::math::{Quat, Vec3};
use shatter_kernel::params::{
    AngleRule, Attraction, BeamLaw, BeamParams, BreakingParams, ContactParams, Damping, FieldParams, GROUPS,
    GroupMotion, HertzPrefactor, PlateParams, StrainRule,
};
use shatter_kernel::sets::{BeamArena, ParticleArena};
use shatter_kernel::state::Clock;
use shatter_kernel::{BeamSet, BreakEvent, BreakMode, Capacity, EnergyLedger, Model, ParticleSet, State, Stepper};

use super::observe::Observer;
use super::run::{EnergySample, ImpactRun, SpecimenInfo};
use super::termination::{Outcome, Termination};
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
pub const VERSION: u32 = 2;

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
    super::output::write_atomic(&dir.join(FILE), &to_bytes(run))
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
    w.blob(&serde_json::to_vec(&run.config).expect("the configuration serialises"));
    write_model(&mut w, &run.sim.model);

    let ps = &run.sim.state.particles;
    let (n, pa) = (ps.len(), ps.arena());
    w.u64(n as u64);
    w.u64(ps.capacity() as u64);
    w.f64(ps.dt());
    w.u8(ps.is_primed() as u8);
    for k in 0..6 {
        pa.x[k][..n].iter().for_each(|v| w.vec3(v));
        pa.q[k][..n].iter().for_each(|q| w.quat(q));
    }
    pa.radius[..n].iter().for_each(|&v| w.f64(v));
    pa.mass[..n].iter().for_each(|&v| w.f64(v));
    pa.inertia[..n].iter().for_each(|&v| w.f64(v));
    w.raw(&pa.group[..n]);

    let bs = &run.sim.state.beams;
    let (nb, ba) = (bs.len(), bs.arena());
    w.u64(nb as u64);
    w.u64(bs.live() as u64);
    w.u64(bs.capacity() as u64);
    for buf in [&ba.i, &ba.j, &ba.id] {
        buf[..nb].iter().for_each(|&v| w.u32(v));
    }
    for buf in [&ba.l0, &ba.eps_th, &ba.theta_th, &ba.xi0, &ba.energy] {
        buf[..nb].iter().for_each(|&v| w.f64(v));
    }
    for buf in [&ba.b_i, &ba.b_j, &ba.c_i, &ba.c_j] {
        buf[..nb].iter().for_each(|v| w.vec3(v));
    }
    w.raw(&ba.broken[..nb]);

    let clock = run.sim.state.clock;
    w.u64(clock.step);
    w.f64(clock.time);
    write_ledger(&mut w, &run.sim.state.energy);

    let c = run.sim.stepper.capacity();
    for v in [c.particles, c.beams, c.contacts, c.neighbours, c.events, c.grid_buckets] {
        w.u64(v as u64);
    }

    let s = &run.specimen;
    w.u64(s.seed);
    w.f64(s.volume_m3);
    w.f64(s.mass_kg);
    s.centre_m.iter().for_each(|&v| w.f64(v));
    w.u64(run.initial_positions.len() as u64);
    run.initial_positions.iter().for_each(|v| w.vec3(v));

    w.u64(run.events.len() as u64);
    for e in &run.events {
        w.u32(e.beam);
        w.u64(e.step);
        w.f64(e.time);
        w.vec3(&e.midpoint);
        w.u8(e.mode as u8);
        w.f64(e.energy);
    }
    w.u64(run.events_lost);
    w.u64(run.energy_series.len() as u64);
    for r in &run.energy_series {
        w.u64(r.step);
        w.f64(r.time_s);
        write_ledger(&mut w, &r.energy);
        w.u64(r.broken_beams);
        w.u64(r.plate_contacts);
        w.f64(r.plate_force_n);
    }
    let t = &run.termination;
    for v in [t.contact_start_s, t.contact_end_s, t.released_s] {
        w.opt_f64(v);
    }
    w.f64(t.peak_force_n);
    w.opt_f64(t.last_break_s);
    w.u64(t.broken);
    w.u8(t.reference.is_some() as u8);
    let o = t.reference.unwrap_or_default();
    w.f64(o.largest_kg);
    w.f64(o.second_kg);
    w.u64(o.resolved);
    w.opt_f64(t.settled_since_s);
    w.u64(t.broken_at_settle);
    w.opt_f64(t.last_check_s);
    w.f64(run.wall_seconds());

    w.finish_with_checksum()
}

/// The run saved in `bytes`; the error says what is wrong, in one line.
pub fn from_bytes(bytes: &[u8]) -> Result<ImpactRun, String> {
    if bytes.len() < MAGIC.len() + 12 || &bytes[..MAGIC.len()] != MAGIC {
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
    let mut r = Reader(files::Reader::new(body, 12));
    let config: ImpactConfig =
        serde_json::from_slice(r.blob()?).map_err(|e| format!("bad configuration in checkpoint: {e}"))?;
    let model = read_model(&mut r)?;
    model.validate().map_err(|e| format!("bad model in checkpoint: {e}"))?;

    let n = r.len()?;
    let cap = r.len()?;
    if n > cap {
        return Err(format!("{n} particles exceed the capacity {cap}"));
    }
    let dt = r.f64()?;
    let primed = r.u8()? != 0;
    let mut pa = ParticleArena::<VecStorage>::allocate(cap);
    for k in 0..6 {
        for v in &mut pa.x[k][..n] {
            *v = r.vec3()?;
        }
        for q in &mut pa.q[k][..n] {
            *q = r.quat()?;
        }
    }
    for buf in [&mut pa.radius, &mut pa.mass, &mut pa.inertia] {
        for v in &mut buf[..n] {
            *v = r.f64()?;
        }
    }
    pa.group[..n].copy_from_slice(r.take(n)?);
    let particles = ParticleSet::from_raw(pa, n, dt, primed).map_err(|e| format!("bad particles: {e}"))?;

    let nb = r.len()?;
    let live = r.len()?;
    let bcap = r.len()?;
    if nb > bcap {
        return Err(format!("{nb} beams exceed the capacity {bcap}"));
    }
    let mut ba = BeamArena::<VecStorage>::allocate(bcap);
    for buf in [&mut ba.i, &mut ba.j, &mut ba.id] {
        for v in &mut buf[..nb] {
            *v = r.u32()?;
        }
    }
    for buf in [&mut ba.l0, &mut ba.eps_th, &mut ba.theta_th, &mut ba.xi0, &mut ba.energy] {
        for v in &mut buf[..nb] {
            *v = r.f64()?;
        }
    }
    for buf in [&mut ba.b_i, &mut ba.b_j, &mut ba.c_i, &mut ba.c_j] {
        for v in &mut buf[..nb] {
            *v = r.vec3()?;
        }
    }
    ba.broken[..nb].copy_from_slice(r.take(nb)?);
    if let Some(k) = (0..nb).find(|&k| ba.i[k] as usize >= n || ba.j[k] as usize >= n || ba.id[k] as usize >= nb) {
        return Err(format!("beam at position {k} refers to a missing particle or id"));
    }
    let beams = BeamSet::from_raw(ba, nb, live).map_err(|e| format!("bad beams: {e}"))?;

    let clock = Clock { step: r.u64()?, time: r.f64()? };
    let energy = read_ledger(&mut r)?;
    let mut c = [0usize; 6];
    for v in &mut c {
        *v = r.len()?;
    }
    let cap =
        Capacity { particles: c[0], beams: c[1], contacts: c[2], neighbours: c[3], events: c[4], grid_buckets: c[5] };
    if cap.particles < n || cap.beams < nb || !cap.grid_buckets.is_power_of_two() || cap.events > 1 << 40 {
        return Err("bad stepper capacity".into());
    }

    let seed = r.u64()?;
    let volume_m3 = r.f64()?;
    let mass_kg = r.f64()?;
    let centre_m = [r.f64()?, r.f64()?, r.f64()?];
    let n0 = r.len()?;
    if n0 != n {
        return Err(format!("{n0} initial positions for {n} particles"));
    }
    let initial_positions = (0..n0).map(|_| r.vec3()).collect::<Result<Vec<_>, _>>()?;

    let ne = r.len()?;
    let mut events = Vec::with_capacity(ne.min(nb));
    for _ in 0..ne {
        let beam = r.u32()?;
        let step = r.u64()?;
        let time = r.f64()?;
        let midpoint = r.vec3()?;
        let mode = match r.u8()? {
            1 => BreakMode::Stretch,
            2 => BreakMode::Bend,
            3 => BreakMode::Both,
            m => return Err(format!("unknown break mode {m}")),
        };
        let energy = r.f64()?;
        if beam as usize >= nb {
            return Err(format!("break event of missing beam {beam}"));
        }
        events.push(BreakEvent { beam, step, time, midpoint, mode, energy });
    }
    let events_lost = r.u64()?;
    let ns = r.len()?;
    let mut energy_series = Vec::with_capacity(ns.min(1 << 24));
    for _ in 0..ns {
        energy_series.push(EnergySample {
            step: r.u64()?,
            time_s: r.f64()?,
            energy: read_ledger(&mut r)?,
            broken_beams: r.u64()?,
            plate_contacts: r.u64()?,
            plate_force_n: r.f64()?,
        });
    }
    let termination = Termination {
        contact_start_s: r.opt_f64()?,
        contact_end_s: r.opt_f64()?,
        released_s: r.opt_f64()?,
        peak_force_n: r.f64()?,
        last_break_s: r.opt_f64()?,
        broken: r.u64()?,
        reference: {
            let some = r.bool()?;
            let o = Outcome { largest_kg: r.f64()?, second_kg: r.f64()?, resolved: r.u64()? };
            some.then_some(o)
        },
        settled_since_s: r.opt_f64()?,
        broken_at_settle: r.u64()?,
        last_check_s: r.opt_f64()?,
    };
    let wall = r.f64()?;
    if r.0.remaining() != 0 {
        return Err(format!("{} unexpected bytes at the end", r.0.remaining()));
    }

    let mut state = State::new(particles, beams);
    state.clock = clock;
    state.energy = energy;
    let mut sim = Simulation::with_capacity(model, &[], &[], Capacity::for_sets(0, 0)).map_err(|e| e.to_string())?;
    sim.state = state;
    sim.stepper = Stepper::allocate(cap);
    let info = SpecimenInfo { seed, volume_m3, mass_kg, centre_m };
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
    fn u8(&mut self) -> Result<u8, String> {
        self.0.u8().map_err(truncated)
    }
    fn u32(&mut self) -> Result<u32, String> {
        self.0.u32().map_err(truncated)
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
    fn opt_f64(&mut self) -> Result<Option<f64>, String> {
        self.0.opt_f64().map_err(truncated)
    }
    fn vec3(&mut self) -> Result<Vec3, String> {
        self.0.vec3().map_err(truncated)
    }
    fn quat(&mut self) -> Result<Quat, String> {
        self.0.quat().map_err(truncated)
    }
    fn blob(&mut self) -> Result<&'a [u8], String> {
        let n = self.len()?;
        self.take(n)
    }
    fn bool(&mut self) -> Result<bool, String> {
        Ok(self.u8()? != 0)
    }
}

fn write_ledger(w: &mut Writer, e: &EnergyLedger) {
    for v in [
        e.kinetic_translational,
        e.kinetic_rotational,
        e.beam_elastic,
        e.contact_elastic,
        e.plate_elastic,
        e.field_potential,
        e.dissipated_contacts,
        e.dissipated_global,
        e.released_breaking,
        e.boundary_work,
        e.last_dissipation_power,
        e.last_global_power,
        e.last_boundary_power,
    ] {
        w.f64(v);
    }
}

fn read_ledger(r: &mut Reader<'_>) -> Result<EnergyLedger, String> {
    Ok(EnergyLedger {
        kinetic_translational: r.f64()?,
        kinetic_rotational: r.f64()?,
        beam_elastic: r.f64()?,
        contact_elastic: r.f64()?,
        plate_elastic: r.f64()?,
        field_potential: r.f64()?,
        dissipated_contacts: r.f64()?,
        dissipated_global: r.f64()?,
        released_breaking: r.f64()?,
        boundary_work: r.f64()?,
        last_dissipation_power: r.f64()?,
        last_global_power: r.f64()?,
        last_boundary_power: r.f64()?,
    })
}

fn write_model(w: &mut Writer, m: &Model) {
    w.f64(m.dt);
    let b = &m.beam;
    for v in [b.youngs_modulus, b.poisson_ratio, b.diameter, b.stiffness_scale] {
        w.f64(v);
    }
    w.u8(match b.law {
        BeamLaw::EulerBernoulli => 0,
        BeamLaw::Timoshenko => 1,
    });
    w.u8(m.breaking.enabled as u8);
    w.u8(match m.breaking.strain_rule {
        StrainRule::TensionOnly => 0,
        StrainRule::Squared => 1,
    });
    w.u8(match m.breaking.angle_rule {
        AngleRule::EndBending => 0,
        AngleRule::BendingAndTwist => 1,
        AngleRule::Curvature => 2,
        AngleRule::Moment => 3,
    });
    let c = &m.contact;
    for v in [c.youngs_modulus, c.poisson_ratio, c.friction] {
        w.f64(v);
    }
    let (tag, a, b) = match c.damping {
        Damping::Rate { gamma_n, gamma_t } => (0, gamma_n, gamma_t),
        Damping::Ratio { zeta_n, zeta_t } => (1, zeta_n, zeta_t),
        Damping::Viscoelastic { a, gamma_t } => (2, a, gamma_t),
    };
    w.u8(tag);
    w.f64(a);
    w.f64(b);
    w.u8(match c.prefactor {
        HertzPrefactor::Standard => 0,
        HertzPrefactor::Literal => 1,
    });
    w.u8(m.plate.is_some() as u8);
    let p = m.plate.unwrap_or_default();
    for v in [p.height, p.youngs_modulus, p.poisson_ratio] {
        w.f64(v);
    }
    w.vec3(&m.field.center);
    let (tag, a) = match m.field.attraction {
        Attraction::None => (0, 0.0),
        Attraction::Constant(g) => (1, g),
        Attraction::Harmonic(k) => (2, k),
    };
    w.u8(tag);
    w.f64(a);
    w.f64(m.field.damping);
    for g in &m.groups {
        w.vec3(&g.velocity);
        g.axes.iter().for_each(|&a| w.u8(a as u8));
        w.u8(g.fix_rotation as u8);
        w.vec3(&g.force);
        w.vec3(&g.torque);
    }
    w.f64(m.gear_c0);
    w.f64(m.skin);
}

fn read_model(r: &mut Reader<'_>) -> Result<Model, String> {
    let tag = |what: &str, t: u8| format!("unknown {what} tag {t}");
    let dt = r.f64()?;
    let (youngs_modulus, poisson_ratio, diameter, stiffness_scale) = (r.f64()?, r.f64()?, r.f64()?, r.f64()?);
    let law = match r.u8()? {
        0 => BeamLaw::EulerBernoulli,
        1 => BeamLaw::Timoshenko,
        t => return Err(tag("beam law", t)),
    };
    let beam = BeamParams { youngs_modulus, poisson_ratio, diameter, law, stiffness_scale };
    let enabled = r.bool()?;
    let strain_rule = match r.u8()? {
        0 => StrainRule::TensionOnly,
        1 => StrainRule::Squared,
        t => return Err(tag("strain rule", t)),
    };
    let angle_rule = match r.u8()? {
        0 => AngleRule::EndBending,
        1 => AngleRule::BendingAndTwist,
        2 => AngleRule::Curvature,
        3 => AngleRule::Moment,
        t => return Err(tag("angle rule", t)),
    };
    let breaking = BreakingParams { enabled, strain_rule, angle_rule };
    let (youngs_modulus, poisson_ratio, friction) = (r.f64()?, r.f64()?, r.f64()?);
    let t = r.u8()?;
    let (a, b) = (r.f64()?, r.f64()?);
    let damping = match t {
        0 => Damping::Rate { gamma_n: a, gamma_t: b },
        1 => Damping::Ratio { zeta_n: a, zeta_t: b },
        2 => Damping::Viscoelastic { a, gamma_t: b },
        t => return Err(tag("damping", t)),
    };
    let prefactor = match r.u8()? {
        0 => HertzPrefactor::Standard,
        1 => HertzPrefactor::Literal,
        t => return Err(tag("Hertz prefactor", t)),
    };
    let contact = ContactParams { youngs_modulus, poisson_ratio, friction, damping, prefactor };
    let has_plate = r.bool()?;
    let p = PlateParams { height: r.f64()?, youngs_modulus: r.f64()?, poisson_ratio: r.f64()? };
    let plate = has_plate.then_some(p);
    let center = r.vec3()?;
    let t = r.u8()?;
    let a = r.f64()?;
    let attraction = match t {
        0 => Attraction::None,
        1 => Attraction::Constant(a),
        2 => Attraction::Harmonic(a),
        t => return Err(tag("attraction", t)),
    };
    let field = FieldParams { center, attraction, damping: r.f64()? };
    let mut groups = [GroupMotion::FREE; GROUPS];
    for g in &mut groups {
        g.velocity = r.vec3()?;
        for a in &mut g.axes {
            *a = r.bool()?;
        }
        g.fix_rotation = r.bool()?;
        g.force = r.vec3()?;
        g.torque = r.vec3()?;
    }
    let gear_c0 = r.f64()?;
    let skin = r.f64()?;
    Ok(Model { dt, beam, breaking, contact, plate, field, groups, gear_c0, skin })
}
