//! The gait controller: from a wanted motion over the next cycle (a body-frame
//! [`Stride`]) to a gait of the lattice, by inverting a [`VelocityTable`].
//!
//! The wanted stride is matched in the weighted norm |d|^2 = dx^2 + dy^2 + (R dtheta)^2
//! (R the turn length, so a degree of turn weighs as much as R pi/180 of travel). The
//! controller tries the stride itself, then shorter ones in the same direction (the
//! same ratio of travel to turn), and takes the first that some gait makes within the
//! tolerance (the cheapest of those that do); failing all, the gait that ends nearest to
//! the wanted stride. A stride shortened or not matched is reported as saturated. The gait in effect stays while it
//! makes the wanted stride within the tolerance. Changing the
//! active chains costs a little (the change passes through the flat pose), and keeping
//! the current gait a little less (no needless changes).

use crate::error::ControlError;
use crate::table::{Stride, VelocityTable};
use wormesh_core::{Formation, Gait};

/// How the controller weighs its choices.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerSettings {
    /// Turn length R, m: the travel a radian of turn weighs as.
    pub turn_length: f64,
    /// Relative error (of the wanted stride's weighted length) a match may have.
    pub tolerance: f64,
    /// Shortest stride the relative error is taken against, m.
    pub floor: f64,
    /// Cost of changing the active chains, m (weighted norm).
    pub switch_cost: f64,
    /// Preference for keeping the current gait, m (weighted norm).
    pub keep_bonus: f64,
}

impl Default for ControllerSettings {
    fn default() -> Self {
        Self {
            turn_length: 0.3,
            tolerance: 0.15,
            floor: 0.002,
            switch_cost: 0.015,
            keep_bonus: 0.01,
        }
    }
}

/// The controller's answer for one cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plan {
    /// Index of the gait in the table.
    pub index: usize,
    /// The stride asked for.
    pub wanted: Stride,
    /// The stride matched: the wanted one times `scale`.
    pub target: Stride,
    /// The stride the table (with what was learnt) predicts for the gait.
    pub predicted: Stride,
    /// The fraction of the wanted stride that is matched (1: all of it).
    pub scale: f64,
    /// Whether the wanted stride was not made within the tolerance: beyond what the gaits
    /// make (shortened), or between the strides they make (the nearest taken).
    pub saturated: bool,
    /// Relative error of the match.
    pub error: f64,
}

/// Shortening factors tried in turn for a stride no gait makes.
const SCALES: [f64; 9] = [1.0, 0.85, 0.7, 0.55, 0.42, 0.3, 0.2, 0.12, 0.06];

/// A controller over the gaits of a table on one formation.
#[derive(Debug, Clone)]
pub struct GaitController {
    table: VelocityTable,
    gaits: Vec<Gait>,
    /// Learnt corrections of each gait's stride (observed minus table).
    corrections: Vec<Stride>,
    settings: ControllerSettings,
}

impl GaitController {
    /// A controller for `formation` from `table` (refused when made for another
    /// formation, or when a gait of it does not resolve on this one).
    pub fn new(
        formation: &Formation,
        table: VelocityTable,
        settings: ControllerSettings,
    ) -> Result<Self, ControlError> {
        table.check()?;
        table.check_formation(formation)?;
        let mut gaits = Vec::with_capacity(table.entries.len());
        for (k, e) in table.entries.iter().enumerate() {
            let gait = e.gait.gait(formation, table.lattice.w).map_err(|error| {
                ControlError::invalid(
                    &format!("entries[{k}].gait"),
                    e.gait.label(),
                    &format!("a gait the formation and mechanism make ({error})"),
                )
            })?;
            gaits.push(gait);
        }
        let corrections = vec![Stride::default(); gaits.len()];
        Ok(Self {
            table,
            gaits,
            corrections,
            settings,
        })
    }

    /// The table inverted.
    pub fn table(&self) -> &VelocityTable {
        &self.table
    }

    /// The gait of table entry `index`.
    pub fn gait(&self, index: usize) -> &Gait {
        &self.gaits[index]
    }

    /// The period of every gait of the table, s.
    pub fn period(&self) -> f64 {
        self.gaits[0].period()
    }

    /// The mesh frame's heading of gait `index`'s shape at rest, rad (where a run that
    /// starts with it starts).
    pub fn offset(&self, index: usize) -> f64 {
        self.table.entries[index].offset
    }

    /// The stride predicted for gait `index` (the table's, corrected by what was learnt).
    pub fn predicted(&self, index: usize) -> Stride {
        let (s, c) = (self.table.entries[index].stride, self.corrections[index]);
        Stride {
            dx: s.dx + c.dx,
            dy: s.dy + c.dy,
            dtheta: s.dtheta + c.dtheta,
        }
    }

    /// The longest stride of any gait, m.
    pub fn longest_stride(&self) -> f64 {
        (0..self.gaits.len())
            .map(|k| self.predicted(k).length())
            .fold(0.0, f64::max)
    }

    /// The largest turn of any gait per cycle, rad.
    pub fn largest_turn(&self) -> f64 {
        (0..self.gaits.len())
            .map(|k| self.predicted(k).dtheta.abs())
            .fold(0.0, f64::max)
    }

    /// Records that gait `index` made `observed` over a whole steady cycle: its
    /// prediction moves half way towards it.
    pub fn learn(&mut self, index: usize, observed: Stride) {
        let table = self.table.entries[index].stride;
        let c = &mut self.corrections[index];
        c.dx = 0.5 * c.dx + 0.5 * (observed.dx - table.dx);
        c.dy = 0.5 * c.dy + 0.5 * (observed.dy - table.dy);
        c.dtheta = 0.5 * c.dtheta + 0.5 * (observed.dtheta - table.dtheta);
    }

    /// How far gait `k`'s predicted stride misses `target`, m (weighted norm).
    fn miss(&self, k: usize, target: &Stride) -> f64 {
        let p = self.predicted(k);
        self.norm(p.dx - target.dx, p.dy - target.dy, p.dtheta - target.dtheta)
    }

    fn norm(&self, dx: f64, dy: f64, dtheta: f64) -> f64 {
        let r = self.settings.turn_length;
        (dx * dx + dy * dy + r * r * dtheta * dtheta).sqrt()
    }

    /// The gait for the next cycle: the one whose stride best matches `wanted` (body
    /// frame), given the gait `current` in effect (None at the start).
    pub fn plan(&self, wanted: Stride, current: Option<usize>) -> Plan {
        let s = &self.settings;
        let current_dir = current.map(|k| self.gaits[k].active);
        // The gait in effect stays while it makes the wanted stride within the tolerance.
        if let Some(k) = current {
            let p = self.predicted(k);
            let size = self.norm(wanted.dx, wanted.dy, wanted.dtheta).max(s.floor);
            let miss = self.miss(k, &wanted);
            if miss / size <= s.tolerance {
                return Plan {
                    index: k,
                    wanted,
                    target: wanted,
                    predicted: p,
                    scale: 1.0,
                    saturated: false,
                    error: miss / size,
                };
            }
        }
        for &scale in &SCALES {
            let target = Stride {
                dx: wanted.dx * scale,
                dy: wanted.dy * scale,
                dtheta: wanted.dtheta * scale,
            };
            let size = self.norm(target.dx, target.dy, target.dtheta).max(s.floor);
            // Among the gaits that match within the tolerance, the cheapest.
            let mut best: Option<(f64, f64, usize)> = None;
            for k in 0..self.gaits.len() {
                let miss = self.miss(k, &target);
                if miss / size > s.tolerance {
                    continue;
                }
                let mut cost = miss;
                if current_dir.is_some_and(|d| d != self.gaits[k].active) {
                    cost += s.switch_cost;
                }
                if current == Some(k) {
                    cost -= s.keep_bonus;
                }
                if best.is_none_or(|b| cost < b.0) {
                    best = Some((cost, miss, k));
                }
            }
            if let Some((_, miss, index)) = best {
                return Plan {
                    index,
                    wanted,
                    target,
                    predicted: self.predicted(index),
                    scale,
                    saturated: scale < 1.0,
                    error: miss / size,
                };
            }
        }
        // No shortening is matched within the tolerance: the gait that ends nearest to
        // the whole wanted stride; when none ends nearer than standing still would, the
        // gait of the shortest stride. Saturated.
        let still = self.norm(wanted.dx, wanted.dy, wanted.dtheta);
        let mut nearest = (f64::INFINITY, 0);
        let mut shortest = (f64::INFINITY, 0);
        for k in 0..self.gaits.len() {
            let miss = self.miss(k, &wanted);
            if miss < nearest.0 {
                nearest = (miss, k);
            }
            let p = self.predicted(k);
            let length = self.norm(p.dx, p.dy, p.dtheta);
            if length < shortest.0 {
                shortest = (length, k);
            }
        }
        let size = still.max(s.floor);
        let (miss, index) = if nearest.0 < still {
            nearest
        } else {
            (self.miss(shortest.1, &wanted), shortest.1)
        };
        Plan {
            index,
            wanted,
            target: wanted,
            predicted: self.predicted(index),
            scale: 1.0,
            saturated: true,
            error: miss / size,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lattice::Lattice;
    use wormesh_core::kinematics::NoSlip;

    fn controller() -> GaitController {
        let f = Formation::imc();
        let t = VelocityTable::of_model(&f, &Lattice::standard(), &NoSlip, "flat").unwrap();
        GaitController::new(&f, t, ControllerSettings::default()).unwrap()
    }

    #[test]
    fn a_stride_the_table_holds_is_matched_exactly() {
        let c = controller();
        for k in [0, 17, 400, 901] {
            let want = c.predicted(k);
            let plan = c.plan(want, None);
            assert!(plan.error < 1e-12, "{k}: {plan:?}");
            assert!(!plan.saturated);
            let got = c.predicted(plan.index);
            assert!((got.dx - want.dx).abs() < 1e-12 && (got.dy - want.dy).abs() < 1e-12);
        }
    }

    #[test]
    fn an_unreachable_stride_is_shortened_in_its_direction_and_says_so() {
        let c = controller();
        let far = c.longest_stride() * 5.0;
        for angle in (0..8).map(|k| k as f64 * std::f64::consts::FRAC_PI_4) {
            let want = Stride {
                dx: far * angle.cos(),
                dy: far * angle.sin(),
                dtheta: 0.0,
            };
            let plan = c.plan(want, None);
            assert!(plan.saturated && plan.scale < 1.0, "{plan:?}");
            // The gait goes the wanted way (within the tolerance of the shortened stride).
            let p = plan.predicted;
            let cos = (p.dx * want.dx + p.dy * want.dy) / (p.length() * want.length());
            assert!(cos > 0.9, "{angle}: {plan:?}");
        }
    }

    #[test]
    fn learning_moves_the_prediction_towards_what_was_observed() {
        let mut c = controller();
        let k = 5;
        let table = c.predicted(k);
        let seen = Stride {
            dx: table.dx + 0.01,
            ..table
        };
        c.learn(k, seen);
        assert!((c.predicted(k).dx - (table.dx + 0.005)).abs() < 1e-15);
        c.learn(k, seen);
        assert!((c.predicted(k).dx - (table.dx + 0.0075)).abs() < 1e-15);
    }
}
