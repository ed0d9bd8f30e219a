//! Eq. 2: the ground pose q = (X, Y, theta) of the local frame xy and its integration.

/// A planar pose in the ground frame (X_g, Y_g): position, m, and heading theta, rad.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose2 {
    /// X_g, m.
    pub x: f64,
    /// Y_g, m.
    pub y: f64,
    /// Heading theta, rad.
    pub theta: f64,
}

/// A body twist in the local frame xy: (v_x, v_y) m/s and omega rad/s.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Twist {
    /// v_x, m/s (transverse to the active chains).
    pub v_x: f64,
    /// v_y, m/s (along the active chains).
    pub v_y: f64,
    /// omega, rad/s (counter-clockwise about Z).
    pub omega: f64,
}

impl Pose2 {
    /// Maps a point given in the local frame to the ground frame, m.
    pub fn transform(&self, p: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.theta.sin_cos();
        [self.x + c * p[0] - s * p[1], self.y + s * p[0] + c * p[1]]
    }

    /// Eq. 2 integrated exactly over `dt` s for a constant twist (the SE(2) exponential):
    /// the path is a circular arc of radius |v| / |omega|, or a line when omega = 0.
    pub fn advanced(&self, twist: &Twist, dt: f64) -> Pose2 {
        let a = twist.omega * dt;
        // sin(a)/a and (1 - cos a)/a, with their series near a = 0.
        let (s_a, c_a) = if a.abs() < 1e-6 {
            (1.0 - a * a / 6.0, a / 2.0 - a * a * a / 24.0)
        } else {
            (a.sin() / a, (1.0 - a.cos()) / a)
        };
        let dx = (s_a * twist.v_x - c_a * twist.v_y) * dt;
        let dy = (c_a * twist.v_x + s_a * twist.v_y) * dt;
        let [x, y] = self.transform([dx, dy]);
        Pose2 {
            x,
            y,
            theta: self.theta + a,
        }
    }

    /// The right-hand side of Eq. 2: (X', Y', theta') for a twist.
    pub fn rate(&self, twist: &Twist) -> [f64; 3] {
        let (s, c) = self.theta.sin_cos();
        [
            c * twist.v_x - s * twist.v_y,
            s * twist.v_x + c * twist.v_y,
            twist.omega,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_twist_traces_a_circle_of_radius_v_over_omega() {
        let twist = Twist {
            v_x: 0.004,
            v_y: -0.0015,
            omega: 0.01,
        };
        let radius = twist.v_x.hypot(twist.v_y) / twist.omega.abs();
        let start = Pose2 {
            x: 0.3,
            y: -0.2,
            theta: 0.7,
        };
        // ICR in the local frame: (-v_y / omega, v_x / omega).
        let icr = start.transform([-twist.v_y / twist.omega, twist.v_x / twist.omega]);
        let mut pose = start;
        for k in 1..=2000 {
            pose = pose.advanced(&twist, 0.37);
            let r = (pose.x - icr[0]).hypot(pose.y - icr[1]);
            assert!(
                (r - radius).abs() / radius < 1e-9,
                "step {k}: {r} vs {radius}"
            );
        }
        // And one step equals many small ones.
        let one = start.advanced(&twist, 100.0);
        let mut many = start;
        for _ in 0..1000 {
            many = many.advanced(&twist, 0.1);
        }
        assert!((one.x - many.x).abs() < 1e-12 && (one.theta - many.theta).abs() < 1e-12);
    }

    #[test]
    fn advance_agrees_with_the_rate_of_eq2() {
        let twist = Twist {
            v_x: 0.002,
            v_y: 0.001,
            omega: 0.3,
        };
        let p = Pose2 {
            x: 0.0,
            y: 0.0,
            theta: 1.1,
        };
        let h = 1e-6;
        let q = p.advanced(&twist, h);
        let r = p.rate(&twist);
        assert!(((q.x - p.x) / h - r[0]).abs() < 1e-8);
        assert!(((q.y - p.y) / h - r[1]).abs() < 1e-8);
        assert!(((q.theta - p.theta) / h - r[2]).abs() < 1e-9);
    }
}
