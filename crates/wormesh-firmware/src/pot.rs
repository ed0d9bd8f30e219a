//! Potentiometer feedback: ADC counts to motor shaft angle with a calibration.

/// Calibration of one potentiometer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PotCalibration {
    /// ADC counts at angle zero.
    pub offset_counts: f32,
    /// Angle per count, rad (signed: the potentiometer's sense).
    pub rad_per_count: f32,
    /// Counts around the last reading ignored as noise.
    pub dead_band_counts: f32,
}

impl Default for PotCalibration {
    /// A 12-bit ADC over a 340-degree potentiometer, centred.
    fn default() -> Self {
        Self {
            offset_counts: 2048.0,
            rad_per_count: 340.0_f32.to_radians() / 4096.0,
            dead_band_counts: 1.0,
        }
    }
}

/// Reads a potentiometer through its calibration, holding the last value within the
/// dead band.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pot {
    /// Calibration.
    pub calibration: PotCalibration,
    last_counts: Option<f32>,
}

impl Pot {
    /// A potentiometer with `calibration`.
    pub fn new(calibration: PotCalibration) -> Self {
        Self {
            calibration,
            last_counts: None,
        }
    }

    /// The angle, rad, for a raw ADC reading.
    pub fn angle(&mut self, counts: u16) -> f32 {
        let c = counts as f32;
        let held = match self.last_counts {
            Some(last) if libm::fabsf(c - last) <= self.calibration.dead_band_counts => last,
            _ => c,
        };
        self.last_counts = Some(held);
        (held - self.calibration.offset_counts) * self.calibration.rad_per_count
    }

    /// The ADC counts of an angle (the inverse, for simulation), clamped to 12 bits.
    pub fn counts(calibration: &PotCalibration, angle: f32) -> u16 {
        let c = calibration.offset_counts + angle / calibration.rad_per_count;
        libm::roundf(c).clamp(0.0, 4095.0) as u16
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_and_angles_round_trip_within_one_count() {
        let cal = PotCalibration {
            dead_band_counts: 0.0,
            ..PotCalibration::default()
        };
        let mut pot = Pot::new(cal);
        for a in [-2.5f32, -0.3, 0.0, 0.7, 2.9] {
            let back = pot.angle(Pot::counts(&cal, a));
            assert!((back - a).abs() <= cal.rad_per_count, "{a} -> {back}");
        }
        assert_eq!(pot.angle(2048), 0.0);
    }

    #[test]
    fn dead_band_holds_the_reading() {
        let mut pot = Pot::new(PotCalibration::default());
        let a = pot.angle(3000);
        assert_eq!(pot.angle(3001), a);
        assert!(pot.angle(3003) > a);
    }
}
