//! The specimen file (`.shs`, "shatter specimen"), format version 2; the
//! layout is specified in `docs/specimen-format.md`.
//!
//! Little-endian throughout: a 24-byte header (magic `SHATSPEC`, version,
//! reserved word, content length), the content (generation parameters as
//! JSON, counts, particles, beams, every float as its IEEE-754 bits), and a
//! 64-bit FNV-1a checksum over everything before it. Saving and loading
//! round-trips exactly; the same specimen gives the same bytes.
//!
//! A file that is truncated, corrupted, of another version or not a
//! specimen file at all is refused with a one-line [`Error::Format`].

use std::path::Path;

use shatter_kernel::math::{Quat, Vec3};
use shatter_kernel::sets::{BeamInit, BeamReference, ParticleInit};

use super::{Error, Specimen, SpecimenParams};
use crate::files::{Reader, Truncated, Writer};

/// The first eight bytes of every specimen file.
pub const MAGIC: [u8; 8] = *b"SHATSPEC";
/// The format version this build writes and reads.
pub const VERSION: u32 = 2;
/// Bytes before the content.
pub const HEADER_LEN: usize = 24;
/// Bytes of one particle record.
pub const PARTICLE_LEN: usize = 10 * 8;
/// Bytes of one beam record.
pub const BEAM_LEN: usize = 3 * 4 + 16 * 8;
/// The file name extension.
pub const EXTENSION: &str = "shs";

pub use crate::files::fnv1a64;

/// The file's bytes for `specimen`.
pub fn to_bytes(specimen: &Specimen) -> Vec<u8> {
    let params = serde_json::to_vec(&specimen.params).expect("parameters serialise");
    let (np, nb) = (specimen.particles.len(), specimen.beams.len());
    let content_len = 4 + params.len() + 16 + np * PARTICLE_LEN + nb * BEAM_LEN;
    let mut w = Writer::with_capacity(HEADER_LEN + content_len + 8);
    w.raw(&MAGIC);
    w.u32(VERSION);
    w.u32(0);
    w.u64(content_len as u64);
    w.u32(params.len() as u32);
    w.raw(&params);
    w.u64(np as u64);
    w.u64(nb as u64);
    for p in &specimen.particles {
        let q = &p.orientation;
        w.vec3(&p.position);
        // (w, i, j, k), as docs/specimen-format.md specifies.
        w.f64s(&[q.w, q.i, q.j, q.k, p.radius, p.mass, p.inertia]);
    }
    for (k, b) in specimen.beams.iter().enumerate() {
        let r = &b.reference;
        w.u32(b.i);
        w.u32(b.j);
        w.u32(k as u32);
        w.f64(r.l0);
        for v in [&r.b_i, &r.b_j, &r.c_i, &r.c_j] {
            w.vec3(v);
        }
        w.f64s(&[b.eps_th, b.theta_th, r.xi0]);
    }
    debug_assert_eq!(w.as_bytes().len(), HEADER_LEN + content_len);
    w.finish_with_checksum()
}

fn invalid(what: impl std::fmt::Display) -> Error {
    Error::Format(format!("specimen file is invalid: {what}"))
}

/// The specimen in `bytes`, or a one-line [`Error::Format`] saying what is
/// wrong. Checks, in order: the magic bytes, the version, the length, the
/// checksum, then the content's consistency.
pub fn from_bytes(bytes: &[u8]) -> Result<Specimen, Error> {
    let n = bytes.len().min(MAGIC.len());
    if bytes[..n] != MAGIC[..n] || bytes.is_empty() {
        return Err(Error::Format("not a shatter specimen file: bad magic bytes".into()));
    }
    if bytes.len() < HEADER_LEN {
        return Err(Error::Format(format!(
            "specimen file is truncated: {} bytes, the header alone needs {HEADER_LEN}",
            bytes.len()
        )));
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
    if version != VERSION {
        return Err(Error::Format(format!(
            "unsupported specimen file version {version}: this build reads version {VERSION}"
        )));
    }
    let content_len = u64::from_le_bytes(bytes[16..24].try_into().expect("8 bytes"));
    let expected = (HEADER_LEN as u64).saturating_add(content_len).saturating_add(8);
    let found = bytes.len() as u64;
    if found < expected {
        return Err(Error::Format(format!("specimen file is truncated: {found} of {expected} bytes")));
    }
    if found > expected {
        return Err(Error::Format(format!(
            "specimen file has {} unexpected bytes after its end at byte {expected}",
            found - expected
        )));
    }
    let body = &bytes[..bytes.len() - 8];
    let stored = u64::from_le_bytes(bytes[bytes.len() - 8..].try_into().expect("8 bytes"));
    let computed = fnv1a64(body);
    if stored != computed {
        return Err(Error::Format(format!(
            "specimen file is corrupted: checksum mismatch (stored {stored:#018x}, computed {computed:#018x})"
        )));
    }
    if bytes[12..16] != [0; 4] {
        return Err(invalid("reserved header word is not zero"));
    }
    parse_content(&body[HEADER_LEN..])
}

/// The content's fields; running past its end is an [`Error::Format`].
struct Records<'a>(Reader<'a>);

impl Records<'_> {
    fn u32(&mut self) -> Result<u32, Error> {
        self.0.u32().map_err(past_the_end)
    }
    fn u64(&mut self) -> Result<u64, Error> {
        self.0.u64().map_err(past_the_end)
    }
    fn f64(&mut self) -> Result<f64, Error> {
        self.0.f64().map_err(past_the_end)
    }
    fn vec3(&mut self) -> Result<Vec3, Error> {
        self.0.vec3().map_err(past_the_end)
    }
}

fn past_the_end(_: Truncated) -> Error {
    invalid("records run past the content")
}

fn parse_content(content: &[u8]) -> Result<Specimen, Error> {
    let mut r = Records(Reader::new(content, 0));
    let params_len = r.u32()? as usize;
    let json = r.0.take(params_len).map_err(|_| invalid("parameters run past the content"))?;
    let params: SpecimenParams = serde_json::from_slice(json).map_err(|e| invalid(format_args!("parameters: {e}")))?;
    let np = r.u64()?;
    let nb = r.u64()?;
    let rest = r.0.remaining() as u64;
    let want =
        np.checked_mul(PARTICLE_LEN as u64).zip(nb.checked_mul(BEAM_LEN as u64)).and_then(|(a, b)| a.checked_add(b));
    if want != Some(rest) {
        return Err(invalid(format_args!("{np} particles and {nb} beams do not fill the {rest} bytes of records")));
    }
    let (np, nb) = (np as usize, nb as usize);
    let mut particles = Vec::with_capacity(np);
    for k in 0..np {
        let position = r.vec3()?;
        let (w, i, j, kk) = (r.f64()?, r.f64()?, r.f64()?, r.f64()?);
        let (radius, mass, inertia) = (r.f64()?, r.f64()?, r.f64()?);
        let orientation = Quat::new(w, i, j, kk);
        let finite = position.iter().chain(orientation.coords.iter()).all(|c| c.is_finite());
        if !finite || (orientation.coords.norm() - 1.0).abs() > 1e-9 {
            return Err(invalid(format_args!("particle {k} has a non-finite position or a non-unit orientation")));
        }
        if !(radius > 0.0
            && mass > 0.0
            && inertia > 0.0
            && radius.is_finite()
            && mass.is_finite()
            && inertia.is_finite())
        {
            return Err(invalid(format_args!("particle {k} has a non-positive radius, mass or inertia")));
        }
        particles.push(ParticleInit {
            position,
            velocity: Vec3::zeros(),
            orientation,
            angular_velocity: Vec3::zeros(),
            radius,
            mass,
            inertia,
            group: 0,
        });
    }
    let mut beams = Vec::with_capacity(nb);
    let mut last = None;
    for k in 0..nb {
        let (i, j, id) = (r.u32()?, r.u32()?, r.u32()?);
        let l0 = r.f64()?;
        let (b_i, b_j, c_i, c_j) = (r.vec3()?, r.vec3()?, r.vec3()?, r.vec3()?);
        let (eps_th, theta_th, xi0) = (r.f64()?, r.f64()?, r.f64()?);
        if id as usize != k {
            return Err(invalid(format_args!("beam {k} has id {id}")));
        }
        if i >= j || j as usize >= np {
            return Err(invalid(format_args!("beam {k} joins particles {i} and {j} of {np}")));
        }
        if last.is_some_and(|p| p >= (i, j)) {
            return Err(invalid(format_args!("beam {k} ({i}, {j}) is out of order")));
        }
        last = Some((i, j));
        let positive = [l0, eps_th, theta_th].iter().all(|v| v.is_finite() && *v > 0.0);
        let units = [b_i, b_j, c_i, c_j].iter().all(|v| (v.norm() - 1.0).abs() < 1e-9);
        if !(positive && units && xi0.is_finite() && xi0 >= 0.0) {
            return Err(invalid(format_args!("beam {k} has an out-of-range reference state or threshold")));
        }
        beams.push(BeamInit { i, j, reference: BeamReference { l0, b_i, b_j, c_i, c_j, xi0 }, eps_th, theta_th });
    }
    Ok(Specimen { params, particles, beams, report: None })
}

/// Writes `specimen` to `path`.
///
/// A specimen generated in this process also gets its generation report
/// (the phases' wall times, steps and simulated times, the thread count,
/// how the compaction and stiffening ended) and its metrics beside it, in
/// [`metadata_path`] as JSON: what the file format leaves out, for the
/// record of how long a specimen took to make.
pub fn save(specimen: &Specimen, path: &Path) -> Result<(), Error> {
    let io = |p: &Path| {
        let p = p.to_path_buf();
        move |e: std::io::Error| Error::Io(std::io::Error::new(e.kind(), format!("cannot write {}: {e}", p.display())))
    };
    crate::files::write_atomic(path, &to_bytes(specimen)).map_err(io(path))?;
    if let Some(report) = &specimen.report {
        let meta = Metadata { report, metrics: specimen.metrics() };
        let text = serde_json::to_string_pretty(&meta).expect("the report serialises");
        let mp = metadata_path(path);
        crate::files::write_atomic(&mp, text.as_bytes()).map_err(io(&mp))?;
    }
    Ok(())
}

/// Where [`save`] puts a generated specimen's report: `NAME.generation.json`
/// beside `NAME.shs`.
pub fn metadata_path(path: &Path) -> std::path::PathBuf {
    path.with_extension("generation.json")
}

/// The JSON of [`metadata_path`].
#[derive(serde::Serialize)]
struct Metadata<'a> {
    report: &'a super::GenerationReport,
    metrics: super::Metrics,
}

/// Reads the specimen in `path`.
pub fn load(path: &Path) -> Result<Specimen, Error> {
    let bytes = std::fs::read(path)
        .map_err(|e| Error::Io(std::io::Error::new(e.kind(), format!("cannot read {}: {e}", path.display()))))?;
    from_bytes(&bytes)
}

impl Specimen {
    /// Writes the specimen to `path` (format of [`to_bytes`]).
    pub fn save(&self, path: &Path) -> Result<(), Error> {
        save(self, path)
    }

    /// Reads a specimen from `path`.
    pub fn load(path: &Path) -> Result<Self, Error> {
        load(path)
    }
}
