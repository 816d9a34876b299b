//! The breaking rule, \[W08\] Eq. 5 (MODEL.md §4):
//! (eps/eps_th)^2 + max(|theta_i|, |theta_j|)/theta_th >= 1 breaks a beam,
//! irreversibly. By default only tension enters (eps_+ = max(eps, 0), A5)
//! and the angle is the larger end bending angle (A2).

use crate::events::BreakMode;
use crate::params::{AngleRule, BreakingParams, StrainRule};

/// Whether a beam with strain `strain` \[-\], end bending angles `angle_i`,
/// `angle_j` \[rad\] and twist `twist` \[rad\] breaks under thresholds `eps_th`
/// \[-\] and `theta_th` \[rad\], and by which term.
#[inline(always)]
pub fn check(
    strain: f64,
    angle_i: f64,
    angle_j: f64,
    twist: f64,
    eps_th: f64,
    theta_th: f64,
    p: &BreakingParams,
) -> Option<BreakMode> {
    let eps = match p.strain_rule {
        StrainRule::TensionOnly => strain.max(0.0),
        StrainRule::Squared => strain,
    };
    let bend = angle_i.max(angle_j);
    let angle = match p.angle_rule {
        AngleRule::EndBending => bend,
        AngleRule::BendingAndTwist => libm::sqrt(bend * bend + 0.25 * twist * twist),
    };
    let s = eps / eps_th;
    let a = s * s;
    let b = angle / theta_th;
    if a + b < 1.0 {
        return None;
    }
    Some(match (a >= 1.0, b >= 1.0) {
        (true, false) => BreakMode::Stretch,
        (false, true) => BreakMode::Bend,
        _ => BreakMode::Both,
    })
}
