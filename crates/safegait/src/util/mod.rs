//! Utilities below every layer of the method: a seeded random number generator and the
//! run-time choice of vector instructions for the hot loops, and CSV text in the house
//! format ([`table`]).

pub mod rng;
pub mod simd;
pub mod table;
