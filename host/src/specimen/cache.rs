//! Generated specimens kept on disk, so that a run that needs the built-in
//! small specimen (or any other) generates it once.
//!
//! The cache directory is `$SHATTER_CACHE_DIR` if set, else
//! `$XDG_CACHE_HOME/shatter/specimens`, else `$HOME/.cache/shatter/specimens`.
//! A specimen is stored as `specimen-<key>.shs`, the key being the FNV-1a
//! hash of the format version and the parameters' JSON without the
//! threshold distributions: the thresholds are drawn last, per beam, from
//! the seed and the beam's id alone, so a cached packing with other
//! threshold parameters has them redrawn on load, to the bits a fresh
//! generation would give, instead of being generated again. The beams'
//! material is left out of the key for the same reason: the preparation
//! stiffens the cluster with its own beam (`Stiffening::beam`), and the
//! run's beam material is set on load. A cached file
//! is used only if it loads and then holds exactly the requested
//! parameters, else it is generated again and replaced.

use std::path::{Path, PathBuf};

use shatter_kernel::Executor;

use super::file::{self, fnv1a64};
use super::{Error, NoProgress, Specimen, SpecimenParams, generate_with};
use crate::parallel::Rayon;
use serde_json::Value;
use shatter_kernel::params::BeamMaterial;

/// The cache directory (see the module docs), if one can be named.
pub fn default_dir() -> Option<PathBuf> {
    let var = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty()).map(PathBuf::from);
    var("SHATTER_CACHE_DIR")
        .or_else(|| var("XDG_CACHE_HOME").map(|d| d.join("shatter").join("specimens")))
        .or_else(|| var("HOME").map(|d| d.join(".cache").join("shatter").join("specimens")))
}

/// The generator's revision: part of the cache key, raised whenever the
/// generation (the recipe's code or the kernel's numerics under it) changes
/// what a given set of parameters produces, so that no cache hands out a
/// specimen an older generator made. (Revision 4: the key's JSON leaves the
/// beam material out and is written with sorted keys; a specimen cached
/// under revision 3 is generated once more.)
pub const GENERATOR_REVISION: u32 = 4;

/// The file that caches `params` in `dir`: the key is the hash of the
/// parameters' JSON without the thresholds and without the beam material
/// (every key of [`BeamMaterial`], whatever fields it has: a parameter
/// added to the beams' material changes no key), keys sorted.
pub fn path_for(params: &SpecimenParams, dir: &Path) -> PathBuf {
    let mut geometry = serde_json::to_value(params).expect("parameters serialise");
    let beam = serde_json::to_value(BeamMaterial::default()).expect("the beam material serialises");
    if let (Some(g), Some(beam)) = (geometry.as_object_mut(), beam.as_object()) {
        g.remove("thresholds");
        if let Some(m) = g.get_mut("material").and_then(Value::as_object_mut) {
            m.retain(|k, _| !beam.contains_key(k));
        }
    }
    let mut key = file::VERSION.to_le_bytes().to_vec();
    key.extend(GENERATOR_REVISION.to_le_bytes());
    write_sorted(&geometry, &mut key);
    dir.join(format!("specimen-{:016x}.{}", fnv1a64(&key), file::EXTENSION))
}

/// `v` as compact JSON with every object's keys in sorted order, whatever
/// order `serde_json`'s map keeps (its `preserve_order` feature, which any
/// crate of a build may switch on, would otherwise change the key).
fn write_sorted(v: &Value, out: &mut Vec<u8>) {
    match v {
        Value::Object(map) => {
            let mut keys: Vec<&String> = map.keys().collect();
            keys.sort();
            out.push(b'{');
            for (n, k) in keys.into_iter().enumerate() {
                if n > 0 {
                    out.push(b',');
                }
                out.extend(serde_json::to_vec(k).expect("a key serialises"));
                out.push(b':');
                write_sorted(&map[k], out);
            }
            out.push(b'}');
        }
        Value::Array(items) => {
            out.push(b'[');
            for (n, x) in items.iter().enumerate() {
                if n > 0 {
                    out.push(b',');
                }
                write_sorted(x, out);
            }
            out.push(b']');
        }
        other => out.extend(serde_json::to_vec(other).expect("a value serialises")),
    }
}

/// The specimen of `params` from the cache in `dir`, generated (on all
/// cores) and stored there when missing or unusable.
pub fn load_or_generate(params: &SpecimenParams, dir: &Path) -> Result<Specimen, Error> {
    let exec = Rayon::new(0).map_err(|e| Error::Threads(e.to_string()))?;
    load_or_generate_with(params, dir, &exec)
}

/// [`load_or_generate`] with the given executor for a generation.
pub fn load_or_generate_with<E: Executor + Sync>(
    params: &SpecimenParams,
    dir: &Path,
    exec: &E,
) -> Result<Specimen, Error> {
    let path = path_for(params, dir);
    if let Ok(mut s) = file::load(&path) {
        if s.params.thresholds != params.thresholds {
            s.redraw_thresholds(params.seed, params.thresholds);
        }
        // The beam material is the run's, not the preparation's.
        s.params.material.beam = params.material.beam;
        if s.params == *params {
            return Ok(s);
        }
    }
    let specimen = generate_with(params, exec, &mut NoProgress)?;
    std::fs::create_dir_all(dir)
        .map_err(|e| Error::Io(std::io::Error::new(e.kind(), format!("cannot create {}: {e}", dir.display()))))?;
    // Written beside and renamed (`file::save`), so a concurrent reader never
    // sees half a file; the generation report goes beside it.
    file::save(&specimen, &path)?;
    Ok(specimen)
}
