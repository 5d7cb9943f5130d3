//! LiDAR scan-matching odometry and the laser obstacle profile for ROSI (to be built).
