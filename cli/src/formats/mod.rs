//! Profile file formats (SIMPACK, MiniProf, plain two-column).
