use super::{Header, impl_message};
use crate::error::CapacityError;
use iceoryx2::prelude::ZeroCopySend;

/// Points a [`PointCloud`] holds: one revolution of a Velodyne VLP-16 (16 rings of up to 2048
/// firings; at 10 Hz and 0.2 deg resolution a revolution has about 16 x 1800 points).
pub const POINT_CLOUD_CAPACITY: usize = 16 * 2048;

/// One LiDAR return, in the sensor frame (REP 103: x forward, y left, z up).
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("rosi::CloudPoint")]
#[repr(C)]
pub struct CloudPoint {
    /// Position `[x, y, z]`, m.
    pub position: [f32; 3],
    /// Return intensity (VLP-16: calibrated reflectivity 0..255).
    pub intensity: f32,
    /// Firing time after the cloud's `header.stamp_ns`, ns (for motion de-skewing).
    pub time_offset_ns: u32,
    /// Laser ring, 0 (lowest beam) .. 15.
    pub ring: u16,
}

/// One revolution of a 3D LiDAR: up to [`POINT_CLOUD_CAPACITY`] points and their count.
///
/// It is large (about 0.8 MB), so it is not built on the stack: publish it with
/// [`Publisher::loan`](crate::Publisher::loan) and fill it in shared memory with
/// [`clear`](Self::clear) and [`push`](Self::push) or [`extend_from_slice`](Self::extend_from_slice).
/// `header.stamp_ns` is the time of the first firing.
#[derive(Debug, ZeroCopySend)]
#[type_name("rosi::PointCloud")]
#[repr(C)]
pub struct PointCloud {
    /// Stamp (first firing) and sequence number.
    pub header: Header,
    /// Number of valid entries at the start of `points`; kept private so it cannot exceed the
    /// capacity.
    count: u32,
    /// Storage; only the first `count` entries are meaningful.
    points: [CloudPoint; POINT_CLOUD_CAPACITY],
}
impl_message!(PointCloud, "point_cloud", |msg| CapacityError::check(
    "PointCloud",
    POINT_CLOUD_CAPACITY,
    msg.count as usize
));

impl PointCloud {
    /// A boxed empty cloud (for code that keeps a cloud off the bus).
    pub fn new_boxed() -> Box<Self> {
        let mut cloud = Box::<Self>::new_uninit();
        // SAFETY: PointCloud holds only integers and floats, for which all-zero bytes are valid.
        let mut cloud = unsafe {
            core::ptr::write_bytes(cloud.as_mut_ptr(), 0, 1);
            cloud.assume_init()
        };
        cloud.clear();
        cloud
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        (self.count as usize).min(POINT_CLOUD_CAPACITY)
    }

    /// Whether the cloud has no points.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// The points.
    pub fn points(&self) -> &[CloudPoint] {
        &self.points[..self.len()]
    }

    /// The points, mutably (the count stays as it is).
    pub fn points_mut(&mut self) -> &mut [CloudPoint] {
        let len = self.len();
        &mut self.points[..len]
    }

    /// Sets the number of points without writing them, for filling them in place through
    /// [`points_mut`](Self::points_mut). Entries beyond the old count hold whatever the
    /// storage held (zeros, or an earlier cloud in a loaned sample): write them all. A count
    /// above the capacity is an error and leaves the cloud unchanged.
    pub fn set_len(&mut self, len: usize) -> Result<(), CapacityError> {
        CapacityError::check("PointCloud", POINT_CLOUD_CAPACITY, len)?;
        self.count = len as u32;
        Ok(())
    }

    /// Removes all points.
    pub fn clear(&mut self) {
        self.count = 0;
    }

    /// Appends a point; a full cloud is an error.
    pub fn push(&mut self, point: CloudPoint) -> Result<(), CapacityError> {
        let len = self.len();
        CapacityError::check("PointCloud", POINT_CLOUD_CAPACITY, len + 1)?;
        self.points[len] = point;
        self.count += 1;
        Ok(())
    }

    /// Appends `points`; if they do not all fit, nothing is appended and it is an error.
    pub fn extend_from_slice(&mut self, points: &[CloudPoint]) -> Result<(), CapacityError> {
        let len = self.len();
        let end = len + points.len();
        CapacityError::check("PointCloud", POINT_CLOUD_CAPACITY, end)?;
        self.points[len..end].copy_from_slice(points);
        self.count = end as u32;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::messages::Message;

    #[test]
    fn a_full_cloud_refuses_more_points() {
        let mut cloud = PointCloud::new_boxed();
        let batch = vec![CloudPoint::default(); POINT_CLOUD_CAPACITY - 1];
        cloud.extend_from_slice(&batch).unwrap();
        let err = cloud
            .extend_from_slice(&[CloudPoint::default(); 2])
            .unwrap_err();
        assert_eq!(err.requested, POINT_CLOUD_CAPACITY + 1);
        assert_eq!(cloud.len(), POINT_CLOUD_CAPACITY - 1);
        cloud.push(CloudPoint::default()).unwrap();
        assert!(cloud.push(CloudPoint::default()).is_err());
        assert_eq!(cloud.len(), POINT_CLOUD_CAPACITY);
        assert!(cloud.validate().is_ok());
        assert!(cloud.set_len(POINT_CLOUD_CAPACITY + 1).is_err());
        cloud.set_len(3).unwrap();
        assert_eq!(cloud.points_mut().len(), 3);
    }

    #[test]
    fn a_count_above_capacity_fails_validation() {
        let mut cloud = PointCloud::new_boxed();
        cloud.count = POINT_CLOUD_CAPACITY as u32 + 5;
        assert_eq!(cloud.len(), POINT_CLOUD_CAPACITY);
        assert!(cloud.validate().is_err());
    }
}
