//! Limits checked before the work starts (docs/refusals.md, "Limits"):
//! the memory a specimen needs against the machine's, and a folder's
//! writability before minutes are spent on what goes into it. Each refusal
//! names the flag that asked for it.

use std::path::Path;

/// Memory a generated specimen's run needs per lattice site at its peak
/// \[bytes\]: the packing's and the run's arenas (positions, orientations
/// and their Gear-6 derivatives, beams and their blocks, contacts,
/// neighbour list) and the Delaunay tetrahedralisation of the beams.
/// Measured peak resident sizes (`/usr/bin/time -v`, release build of
/// 377eb0a, 2026-12-24): 28.1 MiB for an impact of the 8 mm sphere
/// (3,375 sites, 8.7 kB per site), 146.3 MiB for an impact of the paper's
/// 16 mm sphere (27,000 sites, 5.7 kB), 179.7 MiB generating the paper's
/// sphere (7.0 kB); 1.5 times the largest per-site figure.
pub const BYTES_PER_SITE: u64 = 13_000;

/// The machine's memory from `/proc/meminfo` \[bytes\]: `MemTotal`, and
/// `MemAvailable` (free plus reclaimable); `None` where it cannot be read
/// (not Linux).
pub fn machine_memory() -> Option<(u64, u64)> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let field = |name: &str| -> Option<u64> {
        let line = text.lines().find(|l| l.starts_with(name))?;
        let kb: u64 = line[name.len()..].trim().trim_end_matches("kB").trim().parse().ok()?;
        Some(kb * 1024)
    };
    Some((field("MemTotal:")?, field("MemAvailable:")?))
}

/// Refuses a specimen of `sites` lattice sites whose estimated memory
/// ([`BYTES_PER_SITE`]) exceeds the machine's total memory; warns above
/// the memory available now. `flag` names what asked for it.
pub fn check_memory(sites: u64, flag: &str) -> Result<(), String> {
    let needed = sites.saturating_mul(BYTES_PER_SITE);
    let Some((total, available)) = machine_memory() else {
        return Ok(());
    };
    let gb = |b: u64| b as f64 / 1e9;
    if needed > total {
        return Err(format!(
            "{flag}: the specimen has {sites} lattice sites and needs about {:.1} GB, more than this machine's {:.1} GB \
             (/proc/meminfo); choose a smaller specimen",
            gb(needed),
            gb(total)
        ));
    }
    if needed > available {
        eprintln!(
            "warning: {flag}: the specimen needs about {:.1} GB, more than the {:.1} GB available now",
            gb(needed),
            gb(available)
        );
    }
    Ok(())
}

/// Checks that files can be written into the folder `dir` (created if
/// missing) before anything is generated for it; `what` names it in the
/// message (e.g. "the specimen cache (SHATTER_CACHE_DIR)").
pub fn check_writable(dir: &Path, what: &str) -> Result<(), String> {
    let fail = |e: std::io::Error| format!("{what} {} is not writable: {e}", dir.display());
    std::fs::create_dir_all(dir).map_err(fail)?;
    let probe = dir.join(format!(".write-test{}", std::process::id()));
    std::fs::write(&probe, b"").map_err(fail)?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sphere_of_140_mm_is_refused_with_its_figure() {
        let Some((total, _)) = machine_memory() else { return };
        // 262 sites per side: the paper's 30 per 16 mm scaled to 140 mm.
        let sites: u64 = 262 * 262 * 262;
        let need = sites * BYTES_PER_SITE;
        let e = check_memory(sites, "--diameter 140mm");
        if need > total {
            let e = e.unwrap_err();
            assert!(e.starts_with("--diameter 140mm") && e.contains("GB"), "{e}");
        } else {
            assert!(e.is_ok());
        }
        assert!(check_memory(27_000, "--preset paper").is_ok());
    }

    #[test]
    fn an_unwritable_folder_is_named() {
        let e = check_writable(Path::new("/proc/shatter-cache"), "the specimen cache").unwrap_err();
        assert!(e.starts_with("the specimen cache /proc/shatter-cache is not writable"), "{e}");
    }
}
