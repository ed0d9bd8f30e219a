//! Trajectories: ground-frame paths of named bodies (CMs, the centre of mass), shared by
//! every source of motion (kinematic prediction now, engines later).

/// Sampled ground-plane positions of named bodies, SI (s, m, rad).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trajectory {
    /// Body names: `COM`, then the CMs (`M11`, ...).
    pub bodies: Vec<String>,
    /// Sample times, s.
    pub t: Vec<f64>,
    /// Heading of the local frame at each sample, rad.
    pub heading: Vec<f64>,
    /// Positions, `t.len()` rows of `bodies.len()` points (X_g, Y_g), m.
    pub xy: Vec<[f64; 2]>,
}

impl Trajectory {
    /// An empty trajectory of these bodies.
    pub fn new(bodies: Vec<String>) -> Self {
        Self {
            bodies,
            ..Default::default()
        }
    }

    /// Appends one sample; `points` has one entry per body.
    pub fn push(&mut self, t: f64, heading: f64, points: &[[f64; 2]]) {
        debug_assert_eq!(points.len(), self.bodies.len());
        self.t.push(t);
        self.heading.push(heading);
        self.xy.extend_from_slice(points);
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// The positions of all bodies at sample `k`.
    pub fn row(&self, k: usize) -> &[[f64; 2]] {
        let n = self.bodies.len();
        &self.xy[k * n..(k + 1) * n]
    }

    /// The path of one body by name.
    pub fn path(&self, body: &str) -> Option<Vec<[f64; 2]>> {
        let b = self.bodies.iter().position(|n| n == body)?;
        Some((0..self.len()).map(|k| self.row(k)[b]).collect())
    }
}
