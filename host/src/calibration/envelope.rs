//! The failure envelope (docs/envelope.md): the triaxial peaks
//! ([`super::triaxial`]) against their confinement with the Mohr-Coulomb
//! fit, and the Brazilian disc's tensile strength ([`super::brazilian`]),
//! as one record with its table (CSV) and JSON.
//!
//! The Mohr-Coulomb criterion in principal stresses (compression positive)
//! is the straight line sigma_1 = sigma_c + q sigma_3 with
//! q = (1 + sin phi)/(1 - sin phi) and sigma_c = 2 c cos phi/(1 - sin phi):
//! a least-squares line through the peaks gives the friction angle
//! phi = asin((q - 1)/(q + 1)) and the cohesion c = sigma_c/(2 sqrt q).

use serde::Serialize;

use super::brazilian::BrazilianResult;
use super::linear_fit;
use super::triaxial::TriaxialResult;

/// A Mohr-Coulomb envelope fitted to triaxial peaks.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MohrCoulomb {
    /// Slope q of sigma_1 against sigma_3 \[-\].
    pub slope: f64,
    /// Intercept sigma_c: the unconfined strength of the line \[Pa\].
    pub unconfined_strength_pa: f64,
    /// Friction angle phi \[deg\].
    pub friction_angle_deg: f64,
    /// Cohesion c \[Pa\].
    pub cohesion_pa: f64,
    /// Peaks the line was fitted to.
    pub points: usize,
    /// Largest |sigma_1 - line| over the peaks \[Pa\].
    pub max_residual_pa: f64,
}

impl MohrCoulomb {
    /// The least-squares line through `peaks`, (sigma_3, sigma_1) \[Pa\];
    /// `None` with fewer than two distinct confinements or a slope that is
    /// no friction (q <= 0).
    pub fn fit(peaks: &[(f64, f64)]) -> Option<Self> {
        let (q, sc) = linear_fit(peaks.iter().copied())?;
        if q.is_nan() || q <= 0.0 {
            return None;
        }
        let sin_phi = (q - 1.0) / (q + 1.0);
        let max_residual_pa = peaks.iter().map(|&(s3, s1)| (s1 - (sc + q * s3)).abs()).fold(0.0, f64::max);
        Some(Self {
            slope: q,
            unconfined_strength_pa: sc,
            friction_angle_deg: sin_phi.asin().to_degrees(),
            cohesion_pa: sc / (2.0 * q.sqrt()),
            points: peaks.len(),
            max_residual_pa,
        })
    }

    /// sigma_1 on the line at `sigma_3` \[Pa\].
    pub fn sigma_1(&self, sigma_3: f64) -> f64 {
        self.unconfined_strength_pa + self.slope * sigma_3
    }

    /// The envelope's shear stress tau = c + sigma_n tan phi at normal
    /// stress `sigma_n` \[Pa\].
    pub fn shear(&self, sigma_n: f64) -> f64 {
        self.cohesion_pa + sigma_n * self.friction_angle_deg.to_radians().tan()
    }
}

/// One row of the envelope's table.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct EnvelopeRow {
    /// Requested confining pressure sigma_3 \[Pa\].
    pub confinement_pa: f64,
    /// Lateral stress measured back at the end of the confinement \[Pa\].
    pub lateral_stress_confined_pa: f64,
    /// Lateral stress measured back at the peak \[Pa\].
    pub lateral_stress_at_peak_pa: f64,
    /// Peak sigma_1 \[Pa\].
    pub peak_stress_pa: f64,
    /// Axial strain at the peak \[-\].
    pub strain_at_peak: f64,
    /// sigma_1 at the end of the test \[Pa\].
    pub final_stress_pa: f64,
    /// Axial strain at the end \[-\].
    pub final_strain: f64,
    /// Whether sigma_1 fell by more than 5 % after the peak.
    pub softened: bool,
    /// Beams broken in the confinement stage \[-\] (fraction of the bar's).
    pub broken_in_confinement: f64,
    /// Beams broken from the axial loading's start to the peak, as
    /// fractions of the bar's beams: stretch, bend, both \[-\].
    pub broken_to_peak: [f64; 3],
    /// The term that broke most beams up to the peak.
    pub dominant_term: &'static str,
    /// Whether the bar failed already under the confinement: its sigma_1
    /// never rose above sigma_3 (left out of the Mohr-Coulomb fit).
    pub failed_in_confinement: bool,
}

impl EnvelopeRow {
    fn of(r: &TriaxialResult) -> Self {
        let n = r.beams.max(1) as f64;
        let b = r.broken_to_peak;
        Self {
            confinement_pa: r.confinement_pa,
            lateral_stress_confined_pa: r.lateral_stress_confined_pa,
            lateral_stress_at_peak_pa: r.lateral_stress_at_peak_pa,
            peak_stress_pa: r.peak_stress_pa,
            strain_at_peak: r.strain_at_peak,
            final_stress_pa: r.final_stress_pa,
            final_strain: r.final_strain,
            softened: r.softened,
            broken_in_confinement: r.broken_in_confinement.total() as f64 / n,
            broken_to_peak: [b.stretch as f64 / n, b.bend as f64 / n, b.both as f64 / n],
            dominant_term: b.dominant(),
            failed_in_confinement: r.confinement_pa > 0.0 && r.peak_stress_pa <= r.confinement_pa,
        }
    }
}

/// The envelope: one row per confinement, the fit, the Brazilian strength.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Envelope {
    /// The triaxial tests' rows, by confinement.
    pub rows: Vec<EnvelopeRow>,
    /// The Mohr-Coulomb line through the peaks (requested sigma_3) of the
    /// tests that did not fail in their confinement.
    pub mohr_coulomb: Option<MohrCoulomb>,
    /// The Brazilian disc's indirect tensile strength \[Pa\].
    pub brazilian_tensile_strength_pa: Option<f64>,
    /// The Brazilian disc's peak load \[N\].
    pub brazilian_peak_load_n: Option<f64>,
    /// The Brazilian disc's broken beams at its peak, by term.
    pub brazilian_broken_to_peak: Option<super::triaxial::BreakTally>,
}

impl Envelope {
    /// The envelope of `triaxial` and `brazilian`.
    pub fn of(triaxial: &[TriaxialResult], brazilian: Option<&BrazilianResult>) -> Self {
        let rows: Vec<EnvelopeRow> = triaxial.iter().map(EnvelopeRow::of).collect();
        let peaks: Vec<(f64, f64)> =
            rows.iter().filter(|r| !r.failed_in_confinement).map(|r| (r.confinement_pa, r.peak_stress_pa)).collect();
        Self {
            mohr_coulomb: MohrCoulomb::fit(&peaks),
            rows,
            brazilian_tensile_strength_pa: brazilian.map(|b| b.tensile_strength_pa),
            brazilian_peak_load_n: brazilian.map(|b| b.peak_load_n),
            brazilian_broken_to_peak: brazilian.map(|b| b.broken_to_peak),
        }
    }

    /// The table as CSV: one row per confinement, stresses in MPa.
    pub fn csv(&self) -> String {
        let mut s = String::from(
            "confinement_mpa,lateral_confined_mpa,lateral_at_peak_mpa,peak_sigma1_mpa,strain_at_peak,final_sigma1_mpa,\
             final_strain,softened,broken_in_confinement,broken_stretch_to_peak,broken_bend_to_peak,\
             broken_both_to_peak,dominant_term,failed_in_confinement,mohr_coulomb_sigma1_mpa\n",
        );
        for r in &self.rows {
            let line =
                self.mohr_coulomb.map_or(String::new(), |m| format!("{:.4}", m.sigma_1(r.confinement_pa) * 1e-6));
            s.push_str(&format!(
                "{:.4},{:.4},{:.4},{:.4},{:.6},{:.4},{:.6},{},{:.6},{:.6},{:.6},{:.6},{},{},{}\n",
                r.confinement_pa * 1e-6,
                r.lateral_stress_confined_pa * 1e-6,
                r.lateral_stress_at_peak_pa * 1e-6,
                r.peak_stress_pa * 1e-6,
                r.strain_at_peak,
                r.final_stress_pa * 1e-6,
                r.final_strain,
                r.softened,
                r.broken_in_confinement,
                r.broken_to_peak[0],
                r.broken_to_peak[1],
                r.broken_to_peak[2],
                r.dominant_term,
                r.failed_in_confinement,
                line
            ));
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::MohrCoulomb;

    /// A material of phi = 30 deg, c = 10 MPa: q = 3, sigma_c = 2 c cos phi /
    /// (1 - sin phi) = 34.64 MPa; the fit gives them back from three exact
    /// peaks.
    #[test]
    fn the_fit_returns_the_friction_angle_and_cohesion_of_exact_peaks() {
        let (phi, c) = (30f64.to_radians(), 10e6);
        let q = (1.0 + phi.sin()) / (1.0 - phi.sin());
        let sc = 2.0 * c * phi.cos() / (1.0 - phi.sin());
        let peaks: Vec<(f64, f64)> = [0.0, 50e6, 200e6].iter().map(|&s3| (s3, sc + q * s3)).collect();
        let m = MohrCoulomb::fit(&peaks).expect("three distinct confinements");
        assert!((m.slope - 3.0).abs() < 1e-9, "{m:?}");
        assert!((m.friction_angle_deg - 30.0).abs() < 1e-9, "{m:?}");
        assert!((m.cohesion_pa - c).abs() < 1e-3, "{m:?}");
        assert!(m.max_residual_pa < 1e-3);
        // The envelope is tangent to every peak's Mohr circle: the distance
        // from the circle's centre (sigma_n, 0) to the line is its radius.
        for &(s3, s1) in &peaks {
            let (centre, radius) = (0.5 * (s1 + s3), 0.5 * (s1 - s3));
            let distance = m.shear(centre) * phi.cos();
            assert!((distance - radius).abs() < 1e-3 * radius.max(1.0), "{distance} {radius}");
        }
        // One confinement gives no line.
        assert!(MohrCoulomb::fit(&peaks[..1]).is_none());
    }
}
