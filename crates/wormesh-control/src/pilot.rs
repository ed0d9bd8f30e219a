//! The steering decision of one gait cycle, the same on a simulation and on the robot: at
//! each cycle boundary the newest measured pose, carried to now by the stride the gait is
//! predicted to make, gives the follower's order; the controller turns it into the next
//! cycle's gait, and a change of gait is blended over a window (docs/control.md).

use crate::controller::{ControllerSettings, GaitController, Plan};
use crate::error::ControlError;
use crate::follower::{Follower, FollowerSettings, HeadingMode, Order};
use crate::mocap::Measurement;
use crate::path::Path;
use crate::table::{Stride, VelocityTable};
use wormesh_core::kinematics::Pose2;
use wormesh_core::{Formation, Gait};

/// The blend windows a pilot takes, as fractions of a cycle.
pub const BLEND_RANGE: std::ops::RangeInclusive<f64> = 0.05..=1.0;

/// A gait change the pilot asks for, from the cycle boundary on.
#[derive(Debug, Clone)]
pub struct GaitChange {
    /// The gait to change to.
    pub gait: Gait,
    /// The blend window, s.
    pub window: f64,
    /// The active chains change (the blend passes through the flat pose).
    pub through_flat: bool,
}

/// What the pilot decided at a cycle boundary.
#[derive(Debug, Clone)]
pub struct Decision {
    /// The measured pose carried to the boundary.
    pub estimate: Pose2,
    /// The follower's order from it.
    pub order: Order,
    /// The plan of the next cycle (on the last cycle, the wanted stride with the gait
    /// kept: no plan for a cycle that will not run).
    pub plan: Plan,
    /// The gait to change to now, if the plan changes it.
    pub change: Option<GaitChange>,
}

/// The closed loop's state between cycles: controller, follower and the plan in effect.
#[derive(Debug, Clone)]
pub struct Pilot {
    controller: GaitController,
    follower: Follower,
    plan: Plan,
    start: Pose2,
    start_order: Order,
    reach: f64,
    max_turn: f64,
    blend: f64,
    steady_from: f64,
    at_boundary: Option<Pose2>,
    changes: usize,
    switches: usize,
    saturated: usize,
}

impl Pilot {
    /// A pilot for `path` on `formation`, inverting `table`, blending changes over
    /// `blend` of a cycle. The ground frame has its origin at the start COM and the axes
    /// of the body frame at the start; the first gait is planned from there, and the
    /// mesh, which starts in that gait's shape, has that shape's heading (the heading
    /// held when the heading is held).
    pub fn new(
        formation: &Formation,
        table: VelocityTable,
        path: Path,
        heading: HeadingMode,
        blend: f64,
    ) -> Result<Self, ControlError> {
        if !(blend.is_finite() && BLEND_RANGE.contains(&blend)) {
            return Err(ControlError::invalid(
                "--blend",
                blend,
                "a fraction of a cycle in [0.05, 1]",
            ));
        }
        let controller = GaitController::new(formation, table, ControllerSettings::default())?;
        let follower = |start_heading: f64| {
            Follower::new(
                path.clone(),
                heading,
                FollowerSettings::default(),
                start_heading,
            )
        };
        let origin = Pose2 {
            x: 0.0,
            y: 0.0,
            theta: 0.0,
        };
        let (reach, max_turn) = (controller.longest_stride(), controller.largest_turn());
        let order = follower(0.0).order(&origin, reach, max_turn);
        let plan = controller.plan(
            Stride::from_ground(order.displacement, order.turn, 0.0),
            None,
        );
        let offset = controller.offset(plan.index);
        let mut follower = follower(offset);
        let start = Pose2 {
            theta: offset,
            ..origin
        };
        let start_order = follower.order(&start, reach, max_turn);
        let saturated = usize::from(plan.saturated && !start_order.done);
        Ok(Self {
            controller,
            follower,
            plan,
            start,
            start_order,
            reach,
            max_turn,
            blend,
            steady_from: 0.0,
            at_boundary: None,
            changes: 0,
            switches: 0,
            saturated,
        })
    }

    /// The start pose in the ground frame (its heading: the first gait's shape's).
    pub fn start(&self) -> Pose2 {
        self.start
    }

    /// The follower's order at the start.
    pub fn start_order(&self) -> &Order {
        &self.start_order
    }

    /// The plan in effect.
    pub fn plan(&self) -> &Plan {
        &self.plan
    }

    /// The gait in effect.
    pub fn gait(&self) -> &Gait {
        self.controller.gait(self.plan.index)
    }

    /// The controller.
    pub fn controller(&self) -> &GaitController {
        &self.controller
    }

    /// The follower.
    pub fn follower(&self) -> &Follower {
        &self.follower
    }

    /// The gait cycle, s.
    pub fn period(&self) -> f64 {
        self.controller.period()
    }

    /// Gait changes made, of them changes of the active chains, and cycles whose wanted
    /// stride no gait made.
    pub fn counts(&self) -> (usize, usize, usize) {
        (self.changes, self.switches, self.saturated)
    }

    /// The decision at the cycle boundary at time `t` s from the newest measurement `m`
    /// (taken at or before `t`); `more`: whether another cycle can run.
    pub fn cycle(&mut self, t: f64, m: &Measurement, more: bool) -> Decision {
        let period = self.period();
        // The measurement carried to now by the stride the gait is predicted to make.
        let age = (t - m.t) / period;
        let ahead = self.plan.predicted.in_ground(m.pose.theta);
        let estimate = Pose2 {
            x: m.pose.x + age * ahead[0],
            y: m.pose.y + age * ahead[1],
            theta: m.pose.theta + age * self.plan.predicted.dtheta,
        };
        // A whole cycle of one gait (no change window in it) teaches the controller.
        if let Some(before) = self.at_boundary {
            if t - period >= self.steady_from - 1e-9 {
                self.controller
                    .learn(self.plan.index, Stride::between(&before, &estimate));
            }
        }
        self.at_boundary = Some(estimate);
        let order = self.follower.order(&estimate, self.reach, self.max_turn);
        let wanted = Stride::from_ground(order.displacement, order.turn, estimate.theta);
        if order.done || !more {
            return Decision {
                estimate,
                order,
                plan: Plan {
                    wanted,
                    ..self.plan
                },
                change: None,
            };
        }
        let next = self.controller.plan(wanted, Some(self.plan.index));
        self.saturated += usize::from(next.saturated);
        let change = (next.index != self.plan.index).then(|| {
            let gait = self.controller.gait(next.index).clone();
            let through_flat = gait.active != self.gait().active;
            let window = self.blend * period;
            self.steady_from = t + window;
            self.changes += 1;
            self.switches += usize::from(through_flat);
            GaitChange {
                gait,
                window,
                through_flat,
            }
        });
        self.plan = next;
        Decision {
            estimate,
            order,
            plan: next,
            change,
        }
    }
}
