//! The vehicle as data: a kinematic tree of rigid bodies in joint coordinates, read from TOML
//! and validated (DESIGN §1–2).

pub mod tyre;
