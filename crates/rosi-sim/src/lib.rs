//! rapier3d physics simulation of ROSI with step and rail obstacles (to be built).
