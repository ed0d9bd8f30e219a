//! The BD6221 H-bridge: a signed duty to a mode and a PWM compare value.

/// Drive mode of the H-bridge.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Current one way.
    Forward,
    /// Current the other way.
    Reverse,
    /// Both low-side switches on: the motor is shorted and held.
    Brake,
    /// All switches off: the motor runs free.
    Coast,
}

/// A command for the H-bridge: mode and PWM compare value (0..=`top`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Command {
    /// Mode.
    pub mode: Mode,
    /// PWM compare value.
    pub pwm: u16,
}

/// The command for a duty in [-1, 1]: |duty| below `dead_band` coasts; the PWM scale is
/// `top` (the timer's period).
pub fn command(duty: f32, dead_band: f32, top: u16) -> Command {
    let d = if duty.is_finite() {
        duty.clamp(-1.0, 1.0)
    } else {
        0.0
    };
    if d.abs() < dead_band {
        return Command {
            mode: Mode::Coast,
            pwm: 0,
        };
    }
    let pwm = (libm::fabsf(d) * top as f32 + 0.5) as u16;
    Command {
        mode: if d > 0.0 {
            Mode::Forward
        } else {
            Mode::Reverse
        },
        pwm: pwm.min(top),
    }
}

/// The brake command (used by the watchdog and on faults).
pub fn brake(top: u16) -> Command {
    Command {
        mode: Mode::Brake,
        pwm: top,
    }
}

/// The duty a command applies, in [-1, 1] (0 for coast and brake).
pub fn duty_of(c: Command, top: u16) -> f32 {
    let d = c.pwm as f32 / top.max(1) as f32;
    match c.mode {
        Mode::Forward => d,
        Mode::Reverse => -d,
        Mode::Brake | Mode::Coast => 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn duty_maps_to_mode_and_pwm() {
        assert_eq!(
            command(0.5, 0.02, 1000),
            Command {
                mode: Mode::Forward,
                pwm: 500
            }
        );
        assert_eq!(
            command(-2.0, 0.02, 1000),
            Command {
                mode: Mode::Reverse,
                pwm: 1000
            }
        );
        assert_eq!(command(0.01, 0.02, 1000).mode, Mode::Coast);
        assert_eq!(command(f32::NAN, 0.02, 1000).mode, Mode::Coast);
        assert_eq!(duty_of(command(-0.25, 0.0, 1000), 1000), -0.25);
    }
}
