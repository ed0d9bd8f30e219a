//! Axis ticks: steps of 1, 2 or 5 times a power of ten labelled with no needless
//! decimals, or multiples of pi for angles (beta = 3π/2, A_v = 0.24π, as the paper writes
//! them).

use std::f64::consts::PI;

/// How an axis is ticked and labelled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scale {
    /// Decimal: steps of 1, 2 or 5 times a power of ten.
    #[default]
    Linear,
    /// An angle in rad, labelled in multiples of π: fractions (π/4, 3π/2) over a span of
    /// at least π/2, decimal multiples (0.02π) below.
    Pi,
}

/// The ticks of one axis: major ticks (labelled, with a grid line) and minor ones (a
/// lighter grid line).
#[derive(Debug, Clone, PartialEq)]
pub struct Ticks {
    /// Labelled positions, in the axis's units.
    pub major: Vec<f64>,
    /// Positions of the minor grid lines between them.
    pub minor: Vec<f64>,
    step: Step,
}

/// A major step and how its labels are written.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Step {
    /// A decimal step; its labels have `decimals` digits after the point.
    Decimal { step: f64, decimals: usize },
    /// π times `num` / `den` (den a power of two, num 1, 2 or 4).
    PiFraction { num: i64, den: i64 },
    /// A decimal multiple of π (`step` in units of π).
    PiDecimal { step: f64, decimals: usize },
}

/// Major ticks aimed at: at most this many over the span (and at least about half).
const TARGET: f64 = 7.0;

impl Ticks {
    /// Ticks over `[lo, hi]` on `scale`.
    pub fn new(lo: f64, hi: f64, scale: Scale) -> Self {
        let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        let span = (hi - lo).max(1e-12);
        let step = match scale {
            Scale::Pi if span >= 0.5 * PI => {
                // The smallest of 4π, 2π, π, π/2, ... π/16 that gives at most TARGET ticks.
                let raw = span / TARGET / PI;
                let mut frac = (4, 1);
                for f in [(4, 1), (2, 1), (1, 1), (1, 2), (1, 4), (1, 8), (1, 16)] {
                    if f.0 as f64 / f.1 as f64 >= raw {
                        frac = f;
                    }
                }
                Step::PiFraction {
                    num: frac.0,
                    den: frac.1,
                }
            }
            Scale::Pi => {
                let (step, decimals) = nice(span / PI / TARGET);
                Step::PiDecimal { step, decimals }
            }
            Scale::Linear => {
                let (step, decimals) = nice(span / TARGET);
                Step::Decimal { step, decimals }
            }
        };
        let (major_step, minor_per) = match step {
            Step::Decimal { step, .. } => (step, minor_divisions(step)),
            Step::PiDecimal { step, .. } => (step * PI, minor_divisions(step)),
            Step::PiFraction { num, den } => (PI * num as f64 / den as f64, 2),
        };
        let at = |k: i64, per: i64| k as f64 * major_step / per as f64;
        let range = |per: i64| {
            let first = (lo / major_step * per as f64 - 1e-9).ceil() as i64;
            let last = (hi / major_step * per as f64 + 1e-9).floor() as i64;
            first..=last
        };
        let major = range(1).map(|k| at(k, 1)).collect();
        let minor = range(minor_per)
            .filter(|k| k % minor_per != 0)
            .map(|k| at(k, minor_per))
            .collect();
        Self { major, minor, step }
    }

    /// The label of the tick at `v` (a major tick of these ticks).
    pub fn label(&self, v: f64) -> String {
        match self.step {
            Step::Decimal { decimals, .. } => decimal(v, decimals),
            Step::PiDecimal { decimals, .. } => {
                let n = v / PI;
                if n.abs() < 1e-9 {
                    return "0".into();
                }
                match decimal(n, decimals).as_str() {
                    "0" => "0".into(),
                    "1" => "π".into(),
                    "−1" => "−π".into(),
                    s => format!("{s}π"),
                }
            }
            Step::PiFraction { num, den } => {
                // v = k * num / den * π.
                let k = (v / (PI * num as f64 / den as f64)).round() as i64;
                pi_fraction(k * num, den)
            }
        }
    }
}

/// The smallest of 1, 2, 5 times a power of ten at least `raw`, and the decimals its
/// multiples need.
fn nice(raw: f64) -> (f64, usize) {
    let raw = raw.max(1e-12);
    let exp = raw.log10().floor() as i32;
    let mag = 10f64.powi(exp);
    let (mantissa, exp) = match raw / mag {
        m if m <= 1.0 + 1e-9 => (1.0, exp),
        m if m <= 2.0 + 1e-9 => (2.0, exp),
        m if m <= 5.0 + 1e-9 => (5.0, exp),
        _ => (1.0, exp + 1),
    };
    (mantissa * 10f64.powi(exp), (-exp).max(0) as usize)
}

/// Minor grid lines per major step: fifths of a 1 or 5, quarters of a 2.
fn minor_divisions(step: f64) -> i64 {
    let mantissa = step / 10f64.powi(step.log10().floor() as i32);
    if (mantissa - 2.0).abs() < 1e-6 {
        4
    } else {
        5
    }
}

/// `v` with `decimals` digits, a true minus sign, and no negative zero.
fn decimal(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    let zero = s
        .trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.');
    if zero {
        return s.trim_start_matches('-').into();
    }
    s.replace('-', "−")
}

/// π times `num` / `den` in lowest terms: `0`, `π`, `−π/4`, `3π/2`, `2π`.
pub fn pi_fraction(num: i64, den: i64) -> String {
    if num == 0 {
        return "0".into();
    }
    let g = gcd(num.abs(), den.abs()).max(1);
    let (n, d) = (num / g, den / g);
    let sign = if (n < 0) != (d < 0) { "−" } else { "" };
    let (n, d) = (n.abs(), d.abs());
    let top = if n == 1 {
        "π".to_string()
    } else {
        format!("{n}π")
    };
    if d == 1 {
        format!("{sign}{top}")
    } else {
        format!("{sign}{top}/{d}")
    }
}

fn gcd(a: i64, b: i64) -> i64 {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

/// Numbers in `text` written with trailing zeros dropped: `90.000000 deg` reads
/// `90 deg`, `0.250` reads `0.25` (for captions made from other texts).
pub fn tidy_numbers(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let chars: Vec<char> = text.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        if chars[i].is_ascii_digit() {
            let start = i;
            while i < chars.len() && chars[i].is_ascii_digit() {
                i += 1;
            }
            if i + 1 < chars.len() && chars[i] == '.' && chars[i + 1].is_ascii_digit() {
                let int_part: String = chars[start..i].iter().collect();
                i += 1;
                let frac_start = i;
                while i < chars.len() && chars[i].is_ascii_digit() {
                    i += 1;
                }
                let frac: String = chars[frac_start..i].iter().collect();
                let frac = frac.trim_end_matches('0');
                out.push_str(&int_part);
                if !frac.is_empty() {
                    out.push('.');
                    out.push_str(frac);
                }
            } else {
                out.extend(&chars[start..i]);
            }
        } else {
            out.push(chars[i]);
            i += 1;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(lo: f64, hi: f64, scale: Scale) -> Vec<String> {
        let t = Ticks::new(lo, hi, scale);
        t.major.iter().map(|&v| t.label(v)).collect()
    }

    #[test]
    fn decimal_ticks_have_no_needless_decimals() {
        // 0..100 over at most 7 ticks: a step of 20 (100/7 = 14.3 rounds up to 20).
        assert_eq!(
            labels(0.0, 100.0, Scale::Linear),
            ["0", "20", "40", "60", "80", "100"]
        );
        // -500..150 (a path): 650/7 = 93 -> 100.
        assert_eq!(
            labels(-500.0, 150.0, Scale::Linear),
            ["−500", "−400", "−300", "−200", "−100", "0", "100"]
        );
        // 0..2.4: 0.34 -> 0.5, one decimal.
        assert_eq!(
            labels(0.0, 2.4, Scale::Linear),
            ["0.0", "0.5", "1.0", "1.5", "2.0"]
        );
        // -8.5..8.5 (degrees): 2.4 -> 5.
        assert_eq!(labels(-8.5, 8.5, Scale::Linear), ["−5", "0", "5"]);
        // evaluations 0..60: 8.6 -> 10, no ".0".
        assert_eq!(
            labels(0.0, 60.0, Scale::Linear),
            ["0", "10", "20", "30", "40", "50", "60"]
        );
    }

    #[test]
    fn minor_ticks_split_the_major_step() {
        let t = Ticks::new(0.0, 100.0, Scale::Linear);
        // A step of 20 in quarters: 5, 10, 15 between 0 and 20, none on a major tick.
        assert_eq!(&t.minor[..3], &[5.0, 10.0, 15.0]);
        assert!(t.minor.iter().all(|m| !t.major.contains(m)));
        assert_eq!(t.minor.len(), 5 * 3);
    }

    #[test]
    fn beta_ticks_are_fractions_of_pi() {
        assert_eq!(
            labels(0.0, 2.0 * PI, Scale::Pi),
            ["0", "π/2", "π", "3π/2", "2π"]
        );
        assert_eq!(labels(-PI, PI, Scale::Pi), ["−π", "−π/2", "0", "π/2", "π"]);
        // 0..π/2: π/14 -> π/8.
        assert_eq!(
            labels(0.0, 0.5 * PI, Scale::Pi),
            ["0", "π/8", "π/4", "3π/8", "π/2"]
        );
        // Six cycles of 2π: 12π/7 -> 2π.
        assert_eq!(
            labels(0.0, 12.0 * PI, Scale::Pi),
            ["0", "2π", "4π", "6π", "8π", "10π", "12π"]
        );
    }

    #[test]
    fn small_angles_are_decimal_multiples_of_pi() {
        // Amplitudes 0..0.3π (A_v = 0.24π in Table 2): 0.043π -> 0.05π.
        assert_eq!(
            labels(0.0, 0.3 * PI, Scale::Pi),
            ["0", "0.05π", "0.10π", "0.15π", "0.20π", "0.25π", "0.30π"]
        );
        assert_eq!(labels(-0.02 * PI, 0.02 * PI, Scale::Pi)[0], "−0.02π");
    }

    #[test]
    fn pi_fractions_in_lowest_terms() {
        assert_eq!(pi_fraction(2, 4), "π/2");
        assert_eq!(pi_fraction(-6, 4), "−3π/2");
        assert_eq!(pi_fraction(4, 2), "2π");
        assert_eq!(pi_fraction(-1, 1), "−π");
        assert_eq!(pi_fraction(0, 8), "0");
    }

    #[test]
    fn tidied_numbers_lose_their_trailing_zeros() {
        assert_eq!(
            tidy_numbers("speed along 90.000000 deg (mm/s)"),
            "speed along 90 deg (mm/s)"
        );
        assert_eq!(
            tidy_numbers("a 0.250 b 12.5 c 3. d"),
            "a 0.25 b 12.5 c 3. d"
        );
    }
}
