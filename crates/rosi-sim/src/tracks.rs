//! Track traction as a conveyor belt: the contact tangent velocity of the track colliders.
//!
//! Every wheel and flipper collider of module i carries the hook flag
//! `ActiveHooks::MODIFY_SOLVER_CONTACTS` and its module in its user data. In the hook, the belt
//! of module i runs around the module's lateral axis `y` (base_link's y, carried by the
//! collider) at the surface speed `v_i = omega_i r_eff` (wheel speed times the effective wheel
//! radius of the model): at a contact whose outward normal (out of the track) is `n`, the belt
//! moves at `v_i (y x n)` relative to the robot body, which is backward on the ground run, up on
//! a flipper's front face and forward on its top, for a positive (forward) wheel speed. The
//! solver then drives the relative tangent velocity of the contact to cancel the belt's, within
//! the friction cone, exactly as for a conveyor belt.
//!
//! # Limits of the model
//!
//! - The drive is an ideal velocity source: the belt speed is the commanded speed whatever the
//!   load. The wheels' torque limit is not enforced; the only limit on traction is friction.
//! - The belt has no mass, tension, grousers or compliance; each collider is rigid and convex
//!   (a flipper is the convex hull of its two pulleys), so a belt cannot wrap an edge.
//! - A contact on the side walls of a track (normal along y) gets no belt velocity; contacts on
//!   the chassis box get none either (it has no track).
//! - The belt's reaction torque acts on the flipper joint (a real belt returns it to the drive
//!   sprocket on the chassis).
//! - Friction is rapier's Coulomb model, isotropic; skid-steer turning comes out of that, not
//!   out of a fitted ICR model.

use rapier3d::prelude::*;

/// Marker bit of a track collider's user data; the low bits hold the module index.
const TRACK_TAG: u128 = 1 << 64;

/// The user data of a track collider of module `index`.
pub(crate) fn track_user_data(index: usize) -> u128 {
    TRACK_TAG | index as u128
}

/// The module of a track collider, if `user_data` marks one.
fn track_module(user_data: u128) -> Option<usize> {
    (user_data & TRACK_TAG != 0).then_some((user_data & 0xff) as usize)
}

/// The physics hooks that drive the tracks; holds the belt surface speeds.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Tracks {
    /// Belt surface speed of each module, m/s (positive drives forward).
    pub surface_speed: [f32; 4],
}

impl Tracks {
    /// The belt velocity at a contact of `collider` with outward normal `n`.
    fn belt_velocity(&self, collider: &Collider, n: Vector) -> Option<Vector> {
        let module = track_module(collider.user_data)?;
        let axis = collider.position().rotation * Vector::Y;
        Some(axis.cross(n) * self.surface_speed[module])
    }
}

impl PhysicsHooks for Tracks {
    fn modify_solver_contacts(&self, context: &mut ContactModificationContext) {
        let (Some(c1), Some(c2)) = (
            context.colliders.get(context.collider1),
            context.colliders.get(context.collider2),
        ) else {
            return;
        };
        let Some(manifold) = context.rigid_mut() else {
            return;
        };
        let normal = *manifold.normal;
        // The solver drives (v1 - v2) . t to -tangent_velocity . t; the belt of collider 1
        // wants v1 = -belt1 (the belt point at rest on the other body), collider 2 the reverse.
        let mut tangent = Vector::ZERO;
        if let Some(belt) = self.belt_velocity(c1, normal) {
            tangent += belt;
        }
        if let Some(belt) = self.belt_velocity(c2, -normal) {
            tangent -= belt;
        }
        if tangent != Vector::ZERO {
            for contact in manifold.solver_contacts.iter_mut() {
                contact.tangent_velocity = tangent;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn user_data_round_trips_the_module() {
        for i in 0..4 {
            assert_eq!(track_module(track_user_data(i)), Some(i));
        }
        assert_eq!(track_module(0), None);
        assert_eq!(track_module(3), None);
    }
}
