//! ROS 2 bridge to the real ROSI robot and MCAP bags (to be built).
