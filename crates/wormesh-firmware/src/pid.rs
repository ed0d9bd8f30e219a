//! PID position control of one motor (Fig. 5): derivative on the measurement (no kick on
//! setpoint steps) through a first-order filter, integral clamped (anti-windup by
//! conditional integration), output limited to a PWM duty in [-1, 1].

/// PID gains and limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidGains {
    /// Proportional gain, duty per rad.
    pub kp: f32,
    /// Integral gain, duty per rad s.
    pub ki: f32,
    /// Derivative gain, duty per rad/s.
    pub kd: f32,
    /// Time constant of the derivative filter, s.
    pub derivative_filter: f32,
    /// Output limit (|duty| at most), 0..=1.
    pub output_limit: f32,
}

impl Default for PidGains {
    /// Gains tuned on the motor model of the simulator (docs/can-protocol.md).
    fn default() -> Self {
        Self {
            kp: 2.0,
            ki: 0.5,
            kd: 0.08,
            derivative_filter: 0.004,
            output_limit: 1.0,
        }
    }
}

/// The state of one PID loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pid {
    /// Gains and limits.
    pub gains: PidGains,
    integral: f32,
    last_measurement: Option<f32>,
    derivative: f32,
}

impl Pid {
    /// A loop at rest.
    pub fn new(gains: PidGains) -> Self {
        Self {
            gains,
            integral: 0.0,
            last_measurement: None,
            derivative: 0.0,
        }
    }

    /// Forgets the integral and the derivative history.
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.last_measurement = None;
        self.derivative = 0.0;
    }

    /// One update over `dt` s: setpoint and measurement in rad; returns the duty.
    pub fn update(&mut self, setpoint: f32, measurement: f32, dt: f32) -> f32 {
        let g = &self.gains;
        let error = setpoint - measurement;
        let rate = match self.last_measurement {
            Some(last) if dt > 0.0 => (measurement - last) / dt,
            _ => 0.0,
        };
        self.last_measurement = Some(measurement);
        let a = if g.derivative_filter > 0.0 {
            dt / (g.derivative_filter + dt)
        } else {
            1.0
        };
        self.derivative += a * (rate - self.derivative);
        let unclamped = g.kp * error + self.integral - g.kd * self.derivative;
        let limit = g.output_limit.clamp(0.0, 1.0);
        // Conditional integration: integrate only while the output is not saturated in
        // the direction the error pushes.
        let saturated = (unclamped >= limit && error > 0.0) || (unclamped <= -limit && error < 0.0);
        if !saturated && dt > 0.0 {
            self.integral = (self.integral + g.ki * error * dt).clamp(-limit, limit);
        }
        (g.kp * error + self.integral - g.kd * self.derivative).clamp(-limit, limit)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn output_is_limited_and_integral_does_not_wind_up() {
        let mut pid = Pid::new(PidGains::default());
        for _ in 0..10_000 {
            let u = pid.update(10.0, 0.0, 0.001);
            assert!((-1.0..=1.0).contains(&u));
        }
        // Saturated the whole time: the integral stayed within the limit, so the output
        // leaves saturation at once when the error reverses.
        let u = pid.update(0.0, 1.0, 0.001);
        assert!(u < 0.0, "{u}");
    }

    #[test]
    fn derivative_acts_on_measurement_not_setpoint() {
        let mut pid = Pid::new(PidGains {
            ki: 0.0,
            ..PidGains::default()
        });
        pid.update(0.0, 0.0, 0.001);
        // A setpoint step gives only the proportional kick (kp = 2).
        let u = pid.update(0.1, 0.0, 0.001);
        assert!((u - 0.2).abs() < 1e-6, "{u}");
    }
}
