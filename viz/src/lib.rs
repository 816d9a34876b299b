//! Streams shatter runs to Rerun.
//!
//! A [`Recorder`] wraps a [`rerun::RecordingStream`] (made from the standard
//! [`RerunArgs`]: `--spawn`, `--connect`, `--save FILE.rrd`). It logs the
//! static data once ([`Recorder::new`]: radii, plate, the meridional cut's
//! selection, the default layout) and then, per [`Frame`], only what changed:
//! positions, colours when they changed, the beams broken since the last
//! frame and the time series. It knows nothing of the host: a frame is plain
//! slices of the kernel's state.
//!
//! Entity paths ([`paths`]): `world/particles`, `world/broken_beams/<frame>`,
//! `world/beams`, `world/plate`, `cut/particles`, `cut/broken_beams/<frame>`,
//! `cut/plate`, `series/broken_beams`, `series/fragments`,
//! `series/largest_fraction`, `series/energy/<term>`. Timelines: `sim_time`
//! (a duration, nanosecond resolution; the viewer shows microseconds) and
//! `step` (the step counter).

mod blueprint;
mod colour;
mod recorder;

pub use colour::{Colouring, FragmentLabels, Palette};
pub use recorder::{Frame, Options, Recorder, Scene};
pub use rerun;
pub use rerun::clap::RerunArgs;

/// The application id recordings are made under (the viewer matches the
/// default layout to it).
pub const APP_ID: &str = "shatter";

/// A failed recording: one line, for the user.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Error(pub String);

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Error {}

impl Error {
    /// An error from anything displayable, its lines joined into one.
    pub fn of(context: &str, e: impl std::fmt::Display) -> Self {
        let text = format!("{e:#}");
        let one_line: Vec<&str> = text.lines().map(str::trim).filter(|l| !l.is_empty()).collect();
        Self(format!("{context}: {}", one_line.join("; ")))
    }
}

impl From<rerun::RecordingStreamError> for Error {
    fn from(e: rerun::RecordingStreamError) -> Self {
        Self::of("rerun", e)
    }
}

/// Opens the recording that `args` ask for (spawned viewer, connection or
/// file). The returned guard must live as long as the recording.
pub fn open(args: &RerunArgs) -> Result<(rerun::RecordingStream, rerun::clap::ServeGuard), Error> {
    args.init(APP_ID).map_err(|e| {
        let text = format!("{e:#}");
        let first = text.lines().next().unwrap_or("").trim_end_matches('.');
        let hint = if first.contains("Viewer executable") {
            " (scripts/install-viewer installs rerun 0.36.3; put the folder of the `rerun` it prints on PATH)"
        } else {
            ""
        };
        Error(format!("cannot start the Rerun recording: {first}{hint}"))
    })
}

/// The entity paths of a recording.
pub mod paths {
    /// The particles, 3D points with their radii \[m\].
    pub const PARTICLES: &str = "world/particles";
    /// Broken beams' midpoints \[m\]; one child entity per logging frame
    /// with the beams broken since the frame before.
    pub const BROKEN_BEAMS: &str = "world/broken_beams";
    /// The intact beam network (decimated), line segments \[m\].
    pub const BEAMS: &str = "world/beams";
    /// The rigid plate at z = 0.
    pub const PLATE: &str = "world/plate";
    /// The meridional cut's particles, 2D points (x, -z) \[m\].
    pub const CUT_PARTICLES: &str = "cut/particles";
    /// The meridional cut's broken beams, one child per logging frame.
    pub const CUT_BROKEN_BEAMS: &str = "cut/broken_beams";
    /// The plate's trace in the cut.
    pub const CUT_PLATE: &str = "cut/plate";
    /// Number of broken beams.
    pub const SERIES_BROKEN_BEAMS: &str = "series/broken_beams";
    /// Number of fragments.
    pub const SERIES_FRAGMENTS: &str = "series/fragments";
    /// Mass of the largest fragment over the specimen's mass.
    pub const SERIES_LARGEST_FRACTION: &str = "series/largest_fraction";
    /// The energy terms \[J\], one child per term.
    pub const SERIES_ENERGY: &str = "series/energy";
}
