use super::{Header, impl_message};
use crate::error::CapacityError;
use iceoryx2::prelude::ZeroCopySend;

/// Ranges a [`LaserScan`] holds: a full circle at 0.25 deg (covers a 270 deg, 1081-beam
/// Hokuyo UTM-30LX and the 181/361-beam SICK scans of the radish logs).
pub const LASER_SCAN_CAPACITY: usize = 1440;

/// One sweep of a 2D laser scanner, in the scanner frame (REP 103; angles about z, counter-
/// clockwise from x).
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("rosi::LaserScan")]
#[repr(C)]
pub struct LaserScan {
    /// Stamp (first beam) and sequence number.
    pub header: Header,
    /// Angle of the first beam, rad.
    pub angle_min: f64,
    /// Angle between consecutive beams, rad.
    pub angle_increment: f64,
    /// Smallest valid range, m.
    pub range_min: f32,
    /// Largest valid range, m; a range outside `[range_min, range_max]` is no return.
    pub range_max: f32,
    /// Number of valid entries at the start of `ranges`; kept private so it cannot exceed the
    /// capacity.
    count: u32,
    /// Storage, m; only the first `count` entries are meaningful.
    ranges: [f32; LASER_SCAN_CAPACITY],
}
impl_message!(LaserScan, "laser_scan", |msg| CapacityError::check(
    "LaserScan",
    LASER_SCAN_CAPACITY,
    msg.count as usize
));

impl Default for LaserScan {
    fn default() -> Self {
        Self {
            header: Header::default(),
            angle_min: 0.0,
            angle_increment: 0.0,
            range_min: 0.0,
            range_max: 0.0,
            count: 0,
            ranges: [0.0; LASER_SCAN_CAPACITY],
        }
    }
}

impl LaserScan {
    /// A scan with the given beam geometry and ranges; more ranges than the capacity is an
    /// error.
    pub fn new(
        header: Header,
        angle_min: f64,
        angle_increment: f64,
        range_min: f32,
        range_max: f32,
        ranges: &[f32],
    ) -> Result<Self, CapacityError> {
        let mut scan = Self {
            header,
            angle_min,
            angle_increment,
            range_min,
            range_max,
            ..Self::default()
        };
        scan.set_ranges(ranges)?;
        Ok(scan)
    }

    /// The ranges, m.
    pub fn ranges(&self) -> &[f32] {
        &self.ranges[..(self.count as usize).min(LASER_SCAN_CAPACITY)]
    }

    /// Replaces the ranges; more than the capacity is an error and leaves the scan unchanged.
    pub fn set_ranges(&mut self, ranges: &[f32]) -> Result<(), CapacityError> {
        CapacityError::check("LaserScan", LASER_SCAN_CAPACITY, ranges.len())?;
        self.ranges[..ranges.len()].copy_from_slice(ranges);
        self.count = ranges.len() as u32;
        Ok(())
    }

    /// Angle of beam `i`, rad.
    pub fn angle(&self, i: usize) -> f64 {
        self.angle_min + self.angle_increment * i as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::messages::Message;

    #[test]
    fn too_many_ranges_is_an_error_not_a_truncation() {
        let ranges = vec![1.0; LASER_SCAN_CAPACITY + 1];
        let err = LaserScan::new(Header::default(), 0.0, 0.01, 0.1, 30.0, &ranges).unwrap_err();
        assert_eq!(err.capacity, LASER_SCAN_CAPACITY);
        let mut scan = LaserScan::new(Header::default(), -1.0, 0.5, 0.1, 30.0, &[2.0; 3]).unwrap();
        assert!(scan.set_ranges(&ranges).is_err());
        assert_eq!(scan.ranges(), &[2.0; 3]);
        assert_eq!(scan.angle(2), 0.0);
        scan.count = LASER_SCAN_CAPACITY as u32 + 1;
        assert!(scan.validate().is_err());
    }
}
