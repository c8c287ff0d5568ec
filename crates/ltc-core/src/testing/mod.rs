//! Bench and report helpers, behind the `testing` feature (not part of the shading API): the one
//! bench scene shared by the criterion benches and `ltc-report`, and the paper baseline that
//! every benchmark is measured against.

pub mod paper;
pub mod scene;
