//! The default layout: the 3D view, the meridional cut and the time series
//! side by side.

use rerun::blueprint::{Blueprint, Horizontal, Spatial2DView, Spatial3DView, TimeSeriesView, Vertical};

use crate::paths;

/// The layout a recording opens with.
pub(crate) fn layout() -> Blueprint {
    let series = |name: &str, entities: &[&str]| {
        TimeSeriesView::new(name).with_origin("series").with_contents(entities.iter().map(|e| format!("+ /{e}"))).into()
    };
    Blueprint::new(
        Horizontal::new([
            Spatial3DView::new("specimen").with_origin("world").into(),
            Spatial2DView::new("meridional cut").with_origin("cut").into(),
            Vertical::new([
                series("broken beams and fragments", &[paths::SERIES_BROKEN_BEAMS, paths::SERIES_FRAGMENTS]),
                series("largest fragment / mass", &[paths::SERIES_LARGEST_FRACTION]),
                series("energy [J]", &[&format!("{}/**", paths::SERIES_ENERGY)]),
            ])
            .into(),
        ])
        .with_column_shares([2.0, 2.0, 1.5]),
    )
    .with_auto_views(false)
}
