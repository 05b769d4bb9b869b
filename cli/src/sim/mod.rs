//! Built-in vehicle–track simulation (the default MBS of the wear method, issue "built-in
//! vehicle–track simulation"): type-curve track geometry and irregularities, tabulated contact
//! geometry and creep forces, and (to come) the coach model and its time integration.

pub mod oracle;
pub mod tables;
pub mod track;
pub mod vehicle;
