//! A DC motor with gearbox: torque from the H-bridge's duty and back-EMF, viscous and
//! Coulomb friction, the load reflected through the gear ratio 4.8 (documented
//! assumptions in docs/can-protocol.md).

use wormesh_firmware::hbridge::{Command, Mode};

/// Motor, driver and gearbox parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorParams {
    /// Supply voltage, V (the CM's 12 V supply).
    pub voltage: f64,
    /// Winding resistance, ohm.
    pub resistance: f64,
    /// Torque constant (= back-EMF constant) at the output shaft of the gear motor (the
    /// shaft the potentiometer reads, before the 4.8 gear), N m/A.
    pub kt: f64,
    /// Rotor and gearhead inertia at that shaft, kg m^2.
    pub rotor_inertia: f64,
    /// Viscous friction, N m s/rad.
    pub viscous: f64,
    /// Coulomb friction, N m.
    pub coulomb: f64,
    /// Gear ratio between motor and joint.
    pub gear: f64,
    /// Load inertia on the joint side, kg m^2.
    pub load_inertia: f64,
    /// PWM timer period of the H-bridge command.
    pub pwm_top: u16,
}

impl Default for MotorParams {
    fn default() -> Self {
        Self {
            voltage: 12.0,
            resistance: 2.5,
            kt: 0.2,
            rotor_inertia: 5e-4,
            viscous: 1e-4,
            coulomb: 5e-3,
            gear: 4.8,
            load_inertia: 2e-3,
            pwm_top: 1000,
        }
    }
}

/// One motor's state: shaft angle and rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DcMotor {
    /// Parameters.
    pub params: MotorParams,
    /// Shaft angle, rad.
    pub angle: f64,
    /// Shaft rate, rad/s.
    pub rate: f64,
    /// Winding current of the last step's command at the step's start, A.
    pub current: f64,
}

impl DcMotor {
    /// A motor at rest at angle 0.
    pub fn new(params: MotorParams) -> Self {
        Self {
            params,
            angle: 0.0,
            rate: 0.0,
            current: 0.0,
        }
    }

    /// Motor torque for a command at the present rate, N m.
    pub fn torque(&self, c: Command) -> f64 {
        let p = &self.params;
        // kt (v - kt rate) / R, in this order: the firmware-drive goldens are bit-exact.
        self.voltage(c)
            .map_or(0.0, |v| p.kt * (v - p.kt * self.rate) / p.resistance)
    }

    /// Winding current for a command at the present rate, A (zero when coasting).
    pub fn current_for(&self, c: Command) -> f64 {
        let p = &self.params;
        self.voltage(c)
            .map_or(0.0, |v| (v - p.kt * self.rate) / p.resistance)
    }

    /// The winding's voltage under command `c`, V; None when coasting (open winding).
    fn voltage(&self, c: Command) -> Option<f64> {
        let p = &self.params;
        let d = c.pwm as f64 / p.pwm_top.max(1) as f64;
        match c.mode {
            Mode::Forward => Some(p.voltage * d),
            Mode::Reverse => Some(-p.voltage * d),
            // Shorted winding: dynamic braking through the back-EMF.
            Mode::Brake => Some(0.0),
            Mode::Coast => None,
        }
    }

    /// Advances by `dt` s under command `c` and a joint-side load torque `load` N m
    /// (semi-implicit Euler; friction never reverses the motion within a step).
    pub fn step(&mut self, c: Command, load: f64, dt: f64) {
        let p = &self.params;
        let inertia = p.rotor_inertia + p.load_inertia / (p.gear * p.gear);
        self.current = self.current_for(c);
        let drive = self.torque(c) - load / p.gear - p.viscous * self.rate;
        let mut rate = self.rate + drive / inertia * dt;
        // Coulomb friction: opposes the motion, and holds a slow shaft still.
        let f = p.coulomb / inertia * dt;
        if rate.abs() <= f {
            rate = 0.0;
        } else {
            rate -= f * rate.signum();
        }
        self.rate = rate;
        self.angle += rate * dt;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wormesh_firmware::hbridge;
    use wormesh_firmware::pid::{Pid, PidGains};

    /// Step response of the firmware PID on the motor model: the documented settling
    /// time and overshoot (docs/can-protocol.md).
    #[test]
    fn pid_step_response_settles_within_250_ms_with_under_10_percent_overshoot() {
        let mut motor = DcMotor::new(MotorParams::default());
        let mut pid = Pid::new(PidGains::default());
        let (target, dt) = (1.0f32, 0.001);
        let mut peak: f64 = 0.0;
        let mut settled_at = None;
        for k in 0..2000 {
            let duty = pid.update(target, motor.angle as f32, dt as f32);
            motor.step(hbridge::command(duty, 0.01, 1000), 0.0, dt);
            peak = peak.max(motor.angle);
            let t = (k + 1) as f64 * dt;
            if (motor.angle - 1.0).abs() > 0.02 {
                settled_at = None;
            } else if settled_at.is_none() {
                settled_at = Some(t);
            }
        }
        let settled = settled_at.expect("settles");
        eprintln!(
            "step response: settled (2 %) at {settled:.3} s, overshoot {:.2} %",
            100.0 * (peak - 1.0)
        );
        assert!(settled < 0.25, "settled at {settled} s");
        assert!(peak < 1.10, "overshoot {:.1} %", 100.0 * (peak - 1.0));
    }

    #[test]
    fn brake_stops_a_spinning_motor_and_coast_lets_it_run() {
        let mut a = DcMotor::new(MotorParams::default());
        a.rate = 50.0;
        let mut b = a;
        // Dynamic braking: time constant J R / kt^2 (about 40 ms with the defaults).
        for _ in 0..1000 {
            a.step(hbridge::brake(1000), 0.0, 0.001);
            b.step(
                Command {
                    mode: Mode::Coast,
                    pwm: 0,
                },
                0.0,
                0.001,
            );
        }
        assert!(
            a.rate.abs() < 0.5 * b.rate.abs(),
            "{} vs {}",
            a.rate,
            b.rate
        );
    }
}
