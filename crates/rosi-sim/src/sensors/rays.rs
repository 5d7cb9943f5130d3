//! Ray casts of the ray-cast sensors through rapier's query pipeline.

use crate::robot::ROBOT_GROUP;
use rapier3d::prelude::*;

/// Casts rays into the world, ignoring the robot's own colliders.
pub(crate) struct RayCaster<'a> {
    query: QueryPipeline<'a>,
}

impl<'a> RayCaster<'a> {
    /// A caster over the current state of `world`.
    pub(crate) fn new(world: &'a PhysicsWorld) -> Self {
        let groups = InteractionGroups::new(Group::ALL, !ROBOT_GROUP, InteractionTestMode::And);
        Self {
            query: world.query_pipeline_with_filter(QueryFilter::new().groups(groups)),
        }
    }

    /// Distance along the unit direction `dir` from `origin` to the first solid hit within
    /// `max_range`, m.
    pub(crate) fn range(&self, origin: Vector, dir: Vector, max_range: f32) -> Option<f32> {
        let ray = Ray::new(origin, dir);
        self.query
            .cast_ray(&ray, max_range, true)
            .map(|(_, toi)| toi)
    }
}
