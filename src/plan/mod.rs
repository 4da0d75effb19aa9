//! The plan IR (the contract), its lowering from the checked model, and its loader.

pub mod ir;

pub use ir::*;
