use super::{Header, PoseMsg, TwistMsg, impl_message};
use crate::error::UnknownState;
use iceoryx2::prelude::ZeroCopySend;

/// Estimated motion of the body, as from odometry.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("rosi::Odometry")]
#[repr(C)]
pub struct Odometry {
    /// Stamp and sequence number.
    pub header: Header,
    /// Pose of `base_link` in the `odom` frame.
    pub pose: PoseMsg,
    /// Velocity of `base_link`, expressed in `base_link`.
    pub twist: TwistMsg,
}
impl_message!(Odometry, "odometry");

/// True motion of the body; published by the simulator only.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("rosi::GroundTruth")]
#[repr(C)]
pub struct GroundTruth {
    /// Stamp and sequence number.
    pub header: Header,
    /// Pose of `base_link` in the `world` frame.
    pub pose: PoseMsg,
    /// Velocity of `base_link`, expressed in `base_link`.
    pub twist: TwistMsg,
}
impl_message!(GroundTruth, "ground_truth");

/// State of the obstacle negotiation sequence (thesis ch. 4), sent as a `u8` code in
/// [`ControllerStatus::state`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum NegotiationState {
    /// No obstacle being negotiated: wheeled mode.
    Idle = 0,
    /// A: approach, flippers just above the obstacle edge.
    A = 1,
    /// B: nose lifted by the edge; the flippers press down to lift the body.
    B = 2,
    /// C: level on the flippers; the body stays lifted while it drives over.
    C = 3,
    /// D: nose down past the edge; the flippers rise and the body comes down.
    D = 4,
    /// The obstacle is passed.
    Done = 5,
    /// Bad input latched the sequence: flippers hold, traction stops, until a reset.
    Fault = 6,
}

impl NegotiationState {
    /// The code sent on the bus.
    pub fn code(self) -> u8 {
        self as u8
    }
}

impl TryFrom<u8> for NegotiationState {
    type Error = UnknownState;

    fn try_from(code: u8) -> Result<Self, Self::Error> {
        Ok(match code {
            0 => Self::Idle,
            1 => Self::A,
            2 => Self::B,
            3 => Self::C,
            4 => Self::D,
            5 => Self::Done,
            6 => Self::Fault,
            _ => return Err(UnknownState(code)),
        })
    }
}

/// What the controller is doing: the negotiation state and its loop signals.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("rosi::ControllerStatus")]
#[repr(C)]
pub struct ControllerStatus {
    /// Stamp and sequence number.
    pub header: Header,
    /// [`NegotiationState`] code; read it with [`state`](Self::state).
    pub state_code: u8,
    /// Set point of the controlled variable (body height, m, as defined by rosi-pfc).
    pub reference: f64,
    /// Measured process output, same unit.
    pub output: f64,
    /// Model-predicted process output, same unit.
    pub predicted: f64,
    /// `reference - output`.
    pub error: f64,
    /// Commanded flipper speeds in module order, rad/s.
    pub command: [f64; 4],
}
impl_message!(ControllerStatus, "controller_status");

impl ControllerStatus {
    /// The negotiation state; an unknown code is an error.
    pub fn state(&self) -> Result<NegotiationState, UnknownState> {
        NegotiationState::try_from(self.state_code)
    }

    /// Sets the negotiation state.
    pub fn set_state(&mut self, state: NegotiationState) {
        self.state_code = state.code();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn state_codes_round_trip_and_unknown_codes_fail() {
        let mut status = ControllerStatus::default();
        for code in 0..=6 {
            let state = NegotiationState::try_from(code).unwrap();
            status.set_state(state);
            assert_eq!(status.state(), Ok(state));
            assert_eq!(status.state_code, code);
        }
        status.state_code = 7;
        assert_eq!(status.state(), Err(UnknownState(7)));
    }
}
