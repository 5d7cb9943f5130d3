//! Predictive Functional Control of the ROSI body height through the flippers (to be built).
