//! The library behind the `rosi-cli` binary.

pub mod bag_states;
pub mod live;
pub mod record;
pub mod replay;
pub mod sim;
