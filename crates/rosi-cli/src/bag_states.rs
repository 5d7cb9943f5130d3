//! The controller's negotiation states recorded in a bag (`rosi-cli bag states`): what a run
//! on the robot or over DDS did, whose sequence timeline no simulator report holds.

use rosi_bag::{Bag, BagError};
use rosi_bus::{ControllerStatus, NegotiationState, UnknownState};
use std::fmt;

/// One change of the recorded state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateChange {
    /// Time from the bag's first message, s (simulated time in a bag of `rosi-cli sim`).
    pub t_s: f64,
    /// The new state, or the unknown code a status carried.
    pub state: Result<NegotiationState, UnknownState>,
}

/// The state changes of a bag's `/rosi/controller_status`, the first status included.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StateTimeline {
    /// The changes in the order of the bag.
    pub changes: Vec<StateChange>,
    /// How many statuses the bag holds.
    pub statuses: u64,
}

/// Reads the state changes of `bag`, in one pass over its messages (each is read; the
/// statuses are decoded).
pub fn state_timeline(bag: &Bag) -> Result<StateTimeline, BagError> {
    let mut timeline = StateTimeline::default();
    let mut status = ControllerStatus::default();
    // The bag's first log time, over every topic; the changes hold absolute times until then.
    let mut start = u64::MAX;
    let mut changes: Vec<(u64, Result<NegotiationState, UnknownState>)> = Vec::new();
    for message in bag.messages() {
        let message = message?;
        start = start.min(message.log_time);
        if !message.is::<ControllerStatus>() {
            continue;
        }
        message.decode_into(&mut status)?;
        timeline.statuses += 1;
        let state = status.state();
        if changes.last().is_none_or(|&(_, last)| last != state) {
            changes.push((message.log_time, state));
        }
    }
    timeline.changes = changes
        .into_iter()
        .map(|(at, state)| StateChange {
            t_s: at.saturating_sub(start) as f64 * 1e-9,
            state,
        })
        .collect();
    Ok(timeline)
}

impl fmt::Display for StateTimeline {
    /// One line: `N statuses: A at 0.00 s, B at 4.75 s, ...`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.statuses == 0 {
            return f.write_str("no controller status in the bag");
        }
        write!(f, "{} statuses:", self.statuses)?;
        for (i, change) in self.changes.iter().enumerate() {
            let sep = if i == 0 { " " } else { ", " };
            match change.state {
                Ok(state) => write!(f, "{sep}{state:?} at {:.2} s", change.t_s)?,
                Err(e) => write!(f, "{sep}{e} at {:.2} s", change.t_s)?,
            }
        }
        Ok(())
    }
}
