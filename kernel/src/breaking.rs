//! The breaking rule, \[W08\] Eq. 5 (docs/model.md, "Breaking"):
//! (eps/eps_th)^2 + theta/theta_th >= 1 breaks a beam, irreversibly. By
//! default only tension enters (eps_+ = max(eps, 0)) and theta is the larger
//! end bending angle max(|theta_i|, |theta_j|); the other readings of the
//! angle are options ([`AngleRule`]).

use crate::events::BreakMode;
use crate::math::{self, Vec3};
use crate::params::{AngleRule, BreakingParams, CompressionRule, StrainRule};

/// The deformation measures of one beam that the rule can read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Deformation {
    /// Axial strain eps = (L - l0)/l0 \[-\].
    pub strain: f64,
    /// End bending angle |theta_i| \[rad\].
    pub angle_i: f64,
    /// End bending angle |theta_j| \[rad\].
    pub angle_j: f64,
    /// Twist psi \[rad\].
    pub twist: f64,
    /// End bending rotation vector theta_i \[rad\].
    pub theta_i: Vec3,
    /// End bending rotation vector theta_j \[rad\].
    pub theta_j: Vec3,
    /// (2 - Phi)/(4 + Phi) \[-\]: the cross-end share of an end moment.
    pub coupling: f64,
}

impl Deformation {
    /// A deformation with end angles only about one common axis (tests and
    /// simple callers): theta_i = `angle_i` e_z, theta_j = `angle_j` e_z,
    /// Euler-Bernoulli coupling.
    pub fn planar(strain: f64, angle_i: f64, angle_j: f64, twist: f64) -> Self {
        Self {
            strain,
            angle_i: angle_i.abs(),
            angle_j: angle_j.abs(),
            twist,
            theta_i: Vec3::new(0.0, 0.0, angle_i),
            theta_j: Vec3::new(0.0, 0.0, angle_j),
            coupling: 0.5,
        }
    }

    /// The angle the rule compares with theta_th under `rule` \[rad\].
    #[inline(always)]
    pub fn angle(&self, rule: AngleRule) -> f64 {
        match rule {
            AngleRule::EndBending => self.angle_i.max(self.angle_j),
            AngleRule::BendingAndTwist => {
                let bend = self.angle_i.max(self.angle_j);
                math::sqrt(bend * bend + 0.25 * self.twist * self.twist)
            }
            AngleRule::Curvature => 0.5 * math::norm(&(self.theta_i - self.theta_j)),
            AngleRule::Moment => {
                let r = self.coupling;
                let m_i = (self.theta_i + r * self.theta_j).norm_squared();
                let m_j = (self.theta_j + r * self.theta_i).norm_squared();
                math::sqrt(m_i.max(m_j))
            }
        }
    }
}

/// The angle threshold of a beam of threshold `theta_th` \[rad\] at axial
/// strain `strain` \[-\] under `rule` \[rad\]: `theta_th` itself unless the
/// rule lets compression strengthen the bond (Mohr-Coulomb). The lanes
/// ([`crate::beam_lanes`]) perform the same operations.
#[inline(always)]
pub fn angle_threshold(strain: f64, eps_th: f64, theta_th: f64, rule: CompressionRule) -> f64 {
    match rule {
        CompressionRule::Unaffected | CompressionRule::Holds => theta_th,
        CompressionRule::Friction { mu } => theta_th * (1.0 + mu * ((0.0 - strain).max(0.0) / eps_th)),
    }
}

/// Whether a beam deformed by `d` breaks under thresholds `eps_th` \[-\] and
/// `theta_th` \[rad\], and by which term.
#[inline(always)]
pub fn check(d: &Deformation, eps_th: f64, theta_th: f64, p: &BreakingParams) -> Option<BreakMode> {
    if p.compression == CompressionRule::Holds && d.strain < 0.0 {
        return None;
    }
    let eps = match p.strain_rule {
        StrainRule::TensionOnly => d.strain.max(0.0),
        StrainRule::Squared => d.strain,
    };
    let s = eps / eps_th;
    let a = s * s;
    let b = d.angle(p.angle_rule) / angle_threshold(d.strain, eps_th, theta_th, p.compression);
    if a + b < 1.0 {
        return None;
    }
    Some(match (a >= 1.0, b >= 1.0) {
        (true, false) => BreakMode::Stretch,
        (false, true) => BreakMode::Bend,
        _ => BreakMode::Both,
    })
}
