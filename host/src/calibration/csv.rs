//! The CSV curves `shatter calibrate` writes: the stress-strain curve of a
//! uniaxial test and the velocity traces of the wave stations (SI units,
//! named in each column's header).

use super::uniaxial::UniaxialResult;
use super::wave::WaveResult;

pub(super) fn curve_csv(r: &UniaxialResult) -> String {
    let mut s = String::from(
        "time_s,strain,stress_pa,interior_axial_strain,interior_lateral_strain,broken_beams,energy_error_j,boundary_work_j\n",
    );
    for p in &r.curve {
        s.push_str(&format!(
            "{:e},{:e},{:e},{:e},{:e},{},{:e},{:e}\n",
            p.time_s,
            p.strain,
            p.stress_pa,
            p.interior_axial_strain,
            p.interior_lateral_strain,
            p.broken_beams,
            p.energy_error_j,
            p.boundary_work_j
        ));
    }
    s
}

pub(super) fn wave_csv(w: &WaveResult) -> String {
    let mut s = String::from("time_s");
    for st in &w.stations {
        s.push_str(&format!(",v_x_at_{:.3}mm_m_s", st.distance_m * 1e3));
    }
    s.push('\n');
    let n = w.stations.iter().map(|st| st.velocity_m_s.len()).min().unwrap_or(0);
    for k in 0..n {
        s.push_str(&format!("{:e}", (k + 1) as f64 * w.dt_s));
        for st in &w.stations {
            s.push_str(&format!(",{:e}", st.velocity_m_s[k]));
        }
        s.push('\n');
    }
    s
}
