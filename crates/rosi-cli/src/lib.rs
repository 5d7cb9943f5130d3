//! The library behind the `rosi-cli` binary.

pub mod sim;
