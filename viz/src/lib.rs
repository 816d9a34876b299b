//! Streams shatter runs to Rerun.
