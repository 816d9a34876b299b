//! Fragment analysis of impacts and velocity sweeps (docs/model.md, "Analysis"): what
//! `shatter analyze` computes and plots.
//!
//! The impact pipeline turns each finished run into a [`Realization`]: its
//! fragments ([`fragments::find_fragments`] over the intact beams) and its
//! broken beams. [`analyze`] groups realizations by impact velocity and
//! computes, averaging over the realizations of each velocity:
//!
//! 1. the largest, second-largest and average fragment mass `M_2/M_1`
//!    against velocity ([`moments`]) and the transition velocity
//!    ([`transition`]);
//! 2. `F(m)` on logarithmic bins ([`distribution`]);
//! 3. `tau` by least squares and by discrete maximum likelihood, with
//!    bootstrap intervals ([`powerlaw`]);
//! 4. the fits of Eq. 7 and Eq. 8 to `F(m)` ([`fits`]);
//! 5. `Q3(s)` with its Weibull fits, linearised and mass-weighted maximum
//!    likelihood ([`distribution`], [`fits`]);
//! 6. `g(theta)` of the broken-beam azimuths ([`angular`]);
//! 7. the mass in single particles, in the power-law range and in large
//!    fragments, and how many large fragments ([`classes`]): what tells a
//!    damaged whole sphere from a fragmented one.
//!
//! The result serialises to `analysis.json`; [`plots`] draws it. Masses in
//! the analysis are fractions of the specimen mass, sizes are equivalent
//! diameters over the specimen diameter; everything else is SI.

pub mod angular;
pub mod classes;
pub mod damage;
pub mod distribution;
pub mod fits;
pub mod folder;
pub mod fragments;
pub mod moments;
pub mod montage;
pub mod plots;
pub mod powerlaw;
pub mod stress;
pub mod transition;

use serde::{Deserialize, Serialize};

pub use angular::{AngularConfig, AngularDistribution, AngularZone, MidpointAt};
pub use classes::{ClassBounds, FragmentClasses};
pub use distribution::{MassBins, MassDistribution, SizeDistribution, SizeSample};
pub use fits::{BumpFit, SizeWeibull, TwoTermFit};
pub use fragments::{Fragment, FragmentInput, Fragmentation, find_fragments};
pub use moments::MassMoments;
pub use powerlaw::BootstrapOver;
pub use transition::TransitionEstimate;

use powerlaw::{BootstrapUnit, CountStats};

/// Why an analysis input was refused.
#[derive(Clone, Debug, PartialEq)]
pub enum AnalysisError {
    /// Two arrays that must match in length do not.
    LengthMismatch {
        /// The array that is off.
        what: &'static str,
        /// Length it must have.
        expected: usize,
        /// Length it has.
        found: usize,
    },
    /// A beam names a particle that does not exist.
    BeamOutOfRange {
        /// Index of the beam in the list.
        beam: usize,
        /// The particle index it names.
        particle: u32,
        /// Number of particles.
        particles: usize,
    },
    /// A quantity that must be finite and positive is not.
    InvalidValue {
        /// The quantity, with its unit.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// A realization without fragments.
    NoFragments {
        /// Its index in the input.
        realization: usize,
    },
    /// Nothing to analyse.
    NoRealizations,
}

impl std::fmt::Display for AnalysisError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::LengthMismatch { what, expected, found } => {
                write!(f, "{what}: expected {expected} entries, found {found}")
            }
            Self::BeamOutOfRange { beam, particle, particles } => {
                write!(f, "beam {beam} names particle {particle}, but there are only {particles} particles")
            }
            Self::InvalidValue { what, value } => write!(f, "{what} must be finite and positive, got {value}"),
            Self::NoFragments { realization } => write!(f, "realization {realization} has no fragments"),
            Self::NoRealizations => write!(f, "no realizations to analyse"),
        }
    }
}

impl std::error::Error for AnalysisError {}

/// A beam that broke during a run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BrokenBeam {
    /// Beam index.
    pub beam: u32,
    /// Time of breaking \[s\].
    pub time_s: f64,
    /// Beam midpoint at breaking \[m\].
    pub midpoint_m: [f64; 3],
    /// Beam midpoint in the initial configuration \[m\].
    pub initial_midpoint_m: [f64; 3],
}

/// One finished impact, as the analysis needs it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Realization {
    /// Impact speed \[m/s\] (positive).
    pub velocity_m_s: f64,
    /// Seed of the run, for reference.
    pub seed: Option<u64>,
    /// Particles in the specimen.
    pub particles: u64,
    /// Specimen mass `M_tot` \[kg\].
    pub total_mass_kg: f64,
    /// Specimen diameter `D` \[m\]: fragment sizes are
    /// `s_f = equivalent_diameter_m / D`.
    pub specimen_diameter_m: f64,
    /// Specimen centre in the initial configuration \[m\]: the vertical axis
    /// through it is the axis of the azimuths.
    pub specimen_centre_m: [f64; 3],
    /// The fragments at the end of the run.
    pub fragments: Vec<Fragment>,
    /// The broken beams.
    pub broken_beams: Vec<BrokenBeam>,
}

impl Realization {
    /// Largest masses and moments of its fragments.
    pub fn mass_moments(&self) -> MassMoments {
        let masses: Vec<f64> = self.fragments.iter().map(|f| f.mass_kg).collect();
        moments::mass_moments(&masses, self.total_mass_kg)
    }

    /// Its fragments by class, with the bounds of `cfg`.
    pub fn classes(&self, cfg: &AnalysisConfig) -> FragmentClasses {
        classes::classify(&self.fragments, self.total_mass_kg, cfg.class_bounds())
    }

    fn validate(&self, index: usize) -> Result<(), AnalysisError> {
        let positive = |what, value: f64| {
            if value.is_finite() && value > 0.0 { Ok(()) } else { Err(AnalysisError::InvalidValue { what, value }) }
        };
        positive("impact velocity [m/s]", self.velocity_m_s)?;
        positive("particle count", self.particles as f64)?;
        positive("specimen mass [kg]", self.total_mass_kg)?;
        positive("specimen diameter [m]", self.specimen_diameter_m)?;
        if self.fragments.is_empty() {
            return Err(AnalysisError::NoFragments { realization: index });
        }
        for f in &self.fragments {
            positive("fragment mass [kg]", f.mass_kg)?;
            positive("fragment particle count", f.particle_count as f64)?;
            positive("fragment equivalent diameter [m]", f.equivalent_diameter_m)?;
        }
        Ok(())
    }
}

/// Settings of [`analyze`]; the defaults follow docs/model.md, "Analysis".
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AnalysisConfig {
    /// Logarithmic bins per decade of `F(m)` (5-10).
    pub bins_per_decade: usize,
    /// Lower end of the power-law range, in particle masses.
    pub power_law_min_particles: f64,
    /// Upper end of the power-law range, as a mass fraction.
    pub power_law_max_mass_fraction: f64,
    /// Eq. 7 is fitted on the non-empty bins up to this mass fraction (by
    /// default all: its exponential term takes the large fragments).
    pub two_term_max_mass_fraction: f64,
    /// Eq. 8 is fitted on the bins from this mass fraction up.
    pub bump_min_mass_fraction: f64,
    /// Bootstrap resamples for the `tau` intervals (0: none).
    pub bootstrap_resamples: usize,
    /// Seed of the bootstrap generator (mixed with the velocity's bits).
    pub bootstrap_seed: u64,
    /// `Q3` range of the points of the linearised Weibull fit.
    pub q3_fit_range: [f64; 2],
    /// `Q3` points kept in the result, about (0: all; the fits always use
    /// all fragments). See [`SizeDistribution::thinned`].
    pub q3_stored_points: usize,
    /// `g(theta)`.
    pub angular: AngularConfig,
    /// Velocities closer than this are one group \[m/s\].
    pub velocity_tolerance_m_s: f64,
    /// A fragment above this fraction of the specimen mass is large
    /// ([`classes`]) \[-\].
    pub large_fragment_mass_fraction: f64,
}

impl AnalysisConfig {
    /// The settings in the JSON file at `path` (keys of this struct;
    /// missing keys keep their defaults); the message names the file.
    pub fn load(path: &std::path::Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// The bounds of the fragment classes: the power-law range's and the
    /// large fragments'.
    pub fn class_bounds(&self) -> ClassBounds {
        ClassBounds {
            min_particles: self.power_law_min_particles.max(1.0).ceil() as u64,
            max_mass_fraction: self.power_law_max_mass_fraction,
            large_mass_fraction: self.large_fragment_mass_fraction,
        }
    }
}

impl Default for AnalysisConfig {
    fn default() -> Self {
        Self {
            bins_per_decade: 8,
            power_law_min_particles: 5.0,
            power_law_max_mass_fraction: 1.0 / 40.0,
            two_term_max_mass_fraction: 1.0,
            bump_min_mass_fraction: 1.0 / 40.0,
            bootstrap_resamples: 200,
            bootstrap_seed: 2009,
            q3_fit_range: [0.05, 0.95],
            q3_stored_points: 2000,
            angular: AngularConfig::default(),
            velocity_tolerance_m_s: 1e-6,
            large_fragment_mass_fraction: 0.05,
        }
    }
}

/// Mean and sample standard deviation over realizations.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MeanStd {
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (`None` for a single realization).
    pub std_dev: Option<f64>,
    /// The smallest and the largest value: the plots clip the
    /// `mean +- std_dev` bars to them, so that no bar claims a value no
    /// realization had (`None` in analyses written before they were kept).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range: Option<[f64; 2]>,
}

impl MeanStd {
    /// Of `values` (at least one).
    pub fn of(values: &[f64]) -> Self {
        use statrs::statistics::Statistics;
        let mean = values.iter().mean();
        let range = values
            .iter()
            .fold(None, |r: Option<[f64; 2]>, &v| Some(r.map_or([v, v], |[lo, hi]| [lo.min(v), hi.max(v)])));
        Self { mean, std_dev: (values.len() > 1).then(|| values.iter().std_dev()), range }
    }

    /// The error bar `mean +- std_dev`, clipped to [`Self::range`] and to
    /// `floor` (the least value the quantity can take); `None` without a
    /// standard deviation.
    pub fn bar(&self, floor: f64) -> Option<(f64, f64)> {
        let sd = self.std_dev?;
        let [lo, hi] = self.range.unwrap_or([f64::NEG_INFINITY, f64::INFINITY]);
        Some(((self.mean - sd).max(lo).max(floor), (self.mean + sd).min(hi)))
    }
}

/// Largest masses at one velocity, over its realizations (mass fractions).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LargestMasses {
    /// Impact speed \[m/s\].
    pub velocity_m_s: f64,
    /// Realizations at this speed.
    pub realizations: u64,
    /// Fragments per realization.
    pub fragments: MeanStd,
    /// `M_max / M_tot`.
    pub largest_mass_fraction: MeanStd,
    /// `M_2nd / M_tot`.
    pub second_largest_mass_fraction: MeanStd,
    /// `M_2 / M_1` of each realization (largest excluded).
    pub mean_fragment_mass_m2_m1: MeanStd,
    /// `<M_2> / <M_1>`: the ratio of the averaged moments.
    pub m2_over_m1_of_means: f64,
    /// Mass in single particles over `M_tot` ([`FragmentClasses`]).
    #[serde(default)]
    pub single_particle_mass_fraction: MeanStd,
    /// Mass in the power-law range over `M_tot`.
    #[serde(default)]
    pub intermediate_mass_fraction: MeanStd,
    /// Fragments above `large_fragment_mass_fraction` of `M_tot`.
    #[serde(default)]
    pub large_fragments: MeanStd,
}

/// `tau` by both estimators, with bootstrap intervals.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PowerLaw {
    /// Lower end of the range (mass fraction).
    pub min_mass_fraction: f64,
    /// Upper end of the range (mass fraction).
    pub max_mass_fraction: f64,
    /// Lower end in particles (maximum likelihood).
    pub min_particles: u64,
    /// Upper end in particles (maximum likelihood).
    pub max_particles: u64,
    /// Least-squares `tau` on `ln F`.
    pub tau_least_squares: Option<f64>,
    /// Its regression standard error.
    pub tau_least_squares_std_error: Option<f64>,
    /// `A` of the least-squares `F = A m^-tau`.
    pub least_squares_amplitude: Option<f64>,
    /// Bins of the least-squares fit.
    pub least_squares_bins: usize,
    /// Discrete maximum-likelihood `tau`.
    pub tau_mle: Option<f64>,
    /// Its standard error from the Fisher information.
    pub tau_mle_std_error: Option<f64>,
    /// Fragments inside the range.
    pub mle_fragments: u64,
    /// Bootstrap 95 % interval of `tau_least_squares`.
    pub tau_least_squares_ci95: Option<[f64; 2]>,
    /// Bootstrap 95 % interval of `tau_mle`.
    pub tau_mle_ci95: Option<[f64; 2]>,
    /// What the bootstrap resampled.
    pub bootstrap_over: BootstrapOver,
    /// Resamples drawn.
    pub bootstrap_resamples: usize,
}

/// Distributions and fits at one velocity, realizations pooled.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VelocityAnalysis {
    /// Impact speed \[m/s\].
    pub velocity_m_s: f64,
    /// Realizations pooled.
    pub realizations: u64,
    /// Fragments of all of them.
    pub fragments: u64,
    /// `F(m)`.
    pub mass_distribution: MassDistribution,
    /// `tau`.
    pub power_law: PowerLaw,
    /// Eq. 7 fitted to `F(m)`.
    pub two_term_fit: Option<TwoTermFit>,
    /// Eq. 8 fitted to the large-mass bump of `F(m)`.
    pub bump_fit: Option<BumpFit>,
    /// `Q3(s)`, thinned to about `q3_stored_points` points.
    pub size_distribution: SizeDistribution,
    /// Weibull `Q3` by linearisation.
    pub size_weibull_linearised: Option<SizeWeibull>,
    /// Weibull `Q3` by mass-weighted maximum likelihood.
    pub size_weibull_mle: Option<SizeWeibull>,
    /// `g(theta)` of all broken beams, then of those broken by each
    /// configured time.
    pub angular: Vec<AngularDistribution>,
}

/// Largest masses and moments of one realization.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RealizationSummary {
    /// Impact speed \[m/s\].
    pub velocity_m_s: f64,
    /// Its seed, if given.
    pub seed: Option<u64>,
    /// Its masses and moments.
    pub moments: MassMoments,
    /// Its fragments by class.
    #[serde(default)]
    pub classes: FragmentClasses,
}

/// Everything `shatter analyze` reports.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Analysis {
    /// The settings used.
    pub config: AnalysisConfig,
    /// Realizations analysed.
    pub realizations: u64,
    /// Largest masses against velocity (increasing).
    pub largest_masses: Vec<LargestMasses>,
    /// The transition velocity.
    pub transition: TransitionEstimate,
    /// Distributions and fits per velocity (increasing).
    pub velocities: Vec<VelocityAnalysis>,
    /// Each realization, in input order.
    pub per_realization: Vec<RealizationSummary>,
}

/// Indices of `realizations` grouped by velocity, groups by increasing
/// velocity, members in input order.
fn velocity_groups(realizations: &[Realization], tolerance: f64) -> Vec<Vec<usize>> {
    let mut order: Vec<usize> = (0..realizations.len()).collect();
    order.sort_by(|&a, &b| realizations[a].velocity_m_s.total_cmp(&realizations[b].velocity_m_s));
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for i in order {
        let v = realizations[i].velocity_m_s;
        match groups.last_mut() {
            Some(g) if (v - realizations[g[0]].velocity_m_s).abs() <= tolerance => g.push(i),
            _ => groups.push(vec![i]),
        }
    }
    for g in &mut groups {
        g.sort_unstable();
    }
    groups
}

/// Largest masses over a group.
fn largest_masses(group: &[&Realization], cfg: &AnalysisConfig) -> LargestMasses {
    let m: Vec<MassMoments> = group.iter().map(|r| r.mass_moments()).collect();
    let field = |f: fn(&MassMoments) -> f64| MeanStd::of(&m.iter().map(f).collect::<Vec<f64>>());
    let c: Vec<FragmentClasses> = group.iter().map(|r| r.classes(cfg)).collect();
    let class = |f: fn(&FragmentClasses) -> f64| MeanStd::of(&c.iter().map(f).collect::<Vec<f64>>());
    let (m1, m2) = (field(|x| x.m1).mean, field(|x| x.m2).mean);
    LargestMasses {
        velocity_m_s: group_velocity(group),
        realizations: group.len() as u64,
        fragments: field(|x| x.fragments as f64),
        largest_mass_fraction: field(|x| x.largest_mass_fraction),
        second_largest_mass_fraction: field(|x| x.second_largest_mass_fraction),
        mean_fragment_mass_m2_m1: field(|x| x.mean_fragment_mass_m2_m1),
        m2_over_m1_of_means: if m1 > 0.0 { m2 / m1 } else { 0.0 },
        single_particle_mass_fraction: class(|x| x.single_particle_mass_fraction),
        intermediate_mass_fraction: class(|x| x.intermediate_mass_fraction),
        large_fragments: class(|x| x.large_fragments as f64),
    }
}

fn group_velocity(group: &[&Realization]) -> f64 {
    group.iter().map(|r| r.velocity_m_s).sum::<f64>() / group.len() as f64
}

/// Distributions and fits of one velocity group.
fn analyze_velocity(group: &[&Realization], cfg: &AnalysisConfig) -> VelocityAnalysis {
    let velocity_m_s = group_velocity(group);
    let fractions = |r: &Realization| -> Vec<f64> { r.fragments.iter().map(|f| f.mass_kg / r.total_mass_kg).collect() };
    let particle_mass = group.iter().map(|r| 1.0 / r.particles as f64).sum::<f64>() / group.len() as f64;
    let largest = group.iter().flat_map(|r| fractions(r)).fold(1.0, f64::max);
    let bins = MassBins::new(particle_mass, cfg.bins_per_decade, largest);

    let k_min = cfg.power_law_min_particles.max(1.0).ceil() as u64;
    let k_max = (cfg.power_law_max_mass_fraction / particle_mass).floor() as u64;
    let range = (k_min as f64 * particle_mass, cfg.power_law_max_mass_fraction);
    let ln_k = powerlaw::ln_counts(k_min, k_max);

    // Bootstrap units: realizations, or the fragments of a single one.
    let (units, bootstrap_over): (Vec<BootstrapUnit>, BootstrapOver) = if group.len() > 1 {
        let units = group
            .iter()
            .map(|r| BootstrapUnit {
                fragments_per_bin: bins
                    .histogram(fractions(r))
                    .into_iter()
                    .enumerate()
                    .filter(|&(_, n)| n > 0)
                    .collect(),
                stats: CountStats::new(r.fragments.iter().map(|f| f.particle_count), k_min, k_max),
            })
            .collect();
        (units, BootstrapOver::Realizations)
    } else {
        let r = group[0];
        let units = r
            .fragments
            .iter()
            .map(|f| BootstrapUnit {
                fragments_per_bin: vec![(bins.bin_of(f.mass_kg / r.total_mass_kg), 1)],
                stats: CountStats::new([f.particle_count], k_min, k_max),
            })
            .collect();
        (units, BootstrapOver::Fragments)
    };
    let mut counts = vec![0u64; bins.len()];
    let mut stats = CountStats::default();
    for u in &units {
        u.fragments_per_bin.iter().for_each(|&(b, n)| counts[b] += n);
        stats.add(&u.stats);
    }
    let mass_distribution = MassDistribution::from_counts(bins.clone(), counts);

    let ls = powerlaw::least_squares_tau(&mass_distribution, range.0, range.1);
    let mle = powerlaw::mle_tau(stats, &ln_k);
    let seed = cfg.bootstrap_seed ^ velocity_m_s.to_bits();
    let ci = powerlaw::bootstrap(&units, &bins, range, &ln_k, cfg.bootstrap_resamples, seed);
    let power_law = PowerLaw {
        min_mass_fraction: range.0,
        max_mass_fraction: range.1,
        min_particles: k_min,
        max_particles: k_max,
        tau_least_squares: ls.map(|f| f.tau),
        tau_least_squares_std_error: ls.map(|f| f.tau_std_error),
        least_squares_amplitude: ls.map(|f| f.amplitude),
        least_squares_bins: ls.map_or(0, |f| f.bins),
        tau_mle: mle.map(|f| f.tau),
        tau_mle_std_error: mle.map(|f| f.tau_std_error),
        mle_fragments: stats.n,
        tau_least_squares_ci95: ci.tau_least_squares_ci95,
        tau_mle_ci95: ci.tau_mle_ci95,
        bootstrap_over,
        bootstrap_resamples: cfg.bootstrap_resamples,
    };

    let tau_guess = ls.map(|f| f.tau).or(mle.map(|f| f.tau)).unwrap_or(2.0);
    let two_term_fit = fits::fit_two_term(&mass_distribution.points_in(0.0, cfg.two_term_max_mass_fraction), tau_guess);
    let bump_fit = fits::fit_bump(&mass_distribution.points_in(cfg.bump_min_mass_fraction, f64::INFINITY));

    let samples: Vec<SizeSample> = group
        .iter()
        .flat_map(|r| {
            r.fragments.iter().map(move |f| SizeSample {
                size: f.equivalent_diameter_m / r.specimen_diameter_m,
                weight: f.mass_kg / r.total_mass_kg / group.len() as f64,
            })
        })
        .collect();
    let size_distribution = SizeDistribution::new(&samples);
    let [lo, hi] = cfg.q3_fit_range;

    let beams = || group.iter().map(|r| (r.broken_beams.as_slice(), r.specimen_centre_m));
    let angular = std::iter::once(None)
        .chain(cfg.angular.times_s.iter().map(|&t| Some(t)))
        .map(|t| angular::angular_distribution(beams(), &cfg.angular, t))
        .collect();

    VelocityAnalysis {
        velocity_m_s,
        realizations: group.len() as u64,
        fragments: mass_distribution.fragments,
        size_weibull_linearised: fits::fit_q3_linearised(&size_distribution, lo, hi),
        size_weibull_mle: fits::fit_q3_mle(&samples),
        size_distribution: size_distribution.thinned(cfg.q3_stored_points),
        mass_distribution,
        power_law,
        two_term_fit,
        bump_fit,
        angular,
    }
}

/// The full analysis of `realizations` (any order, any mix of velocities).
pub fn analyze(realizations: &[Realization], cfg: &AnalysisConfig) -> Result<Analysis, AnalysisError> {
    if realizations.is_empty() {
        return Err(AnalysisError::NoRealizations);
    }
    for (i, r) in realizations.iter().enumerate() {
        r.validate(i)?;
    }
    let groups: Vec<Vec<&Realization>> = velocity_groups(realizations, cfg.velocity_tolerance_m_s)
        .into_iter()
        .map(|g| g.into_iter().map(|i| &realizations[i]).collect())
        .collect();
    let largest: Vec<LargestMasses> = groups.iter().map(|g| largest_masses(g, cfg)).collect();
    let column = |f: fn(&LargestMasses) -> f64| largest.iter().map(f).collect::<Vec<f64>>();
    let transition = transition::estimate_transition(
        &column(|p| p.velocity_m_s),
        &column(|p| p.largest_mass_fraction.mean),
        &column(|p| p.second_largest_mass_fraction.mean),
        &column(|p| p.mean_fragment_mass_m2_m1.mean),
    );
    Ok(Analysis {
        config: cfg.clone(),
        realizations: realizations.len() as u64,
        velocities: groups.iter().map(|g| analyze_velocity(g, cfg)).collect(),
        largest_masses: largest,
        transition,
        per_realization: realizations
            .iter()
            .map(|r| RealizationSummary {
                velocity_m_s: r.velocity_m_s,
                seed: r.seed,
                moments: r.mass_moments(),
                classes: r.classes(cfg),
            })
            .collect(),
    })
}
