//! Angle expressions of the specs: `0.5pi`, `pi/60`, `1.5π`, `3*pi/4`, `-pi`, `30deg`, `0.2`.
//!
//! A bare number is in radians. The result is always radians.

use crate::error::SpecError;
use std::f64::consts::PI;

/// Parses an angle expression (see the module doc) into radians.
///
/// The numbers are decimal literals (`0.5`, `1e-3`); `inf`, `nan`, a bare `*pi` and an
/// empty factor are errors. `field` names the spec field for the error message.
pub fn parse_angle(field: &str, text: &str) -> Result<f64, SpecError> {
    let expected = "an angle such as 0.5pi, pi/60, 3*pi/4, 30deg or a number in radians";
    let bad = || SpecError::invalid(field, text, expected);
    let lower = text.trim().to_ascii_lowercase().replace('π', "pi");
    if splits_a_token(&lower) {
        return Err(bad());
    }
    let s: String = lower.chars().filter(|c| !c.is_whitespace()).collect();
    if s.is_empty() {
        return Err(bad());
    }
    let (s, unit) = if let Some(rest) = s.strip_suffix("deg") {
        (rest.to_string(), PI / 180.0)
    } else if let Some(rest) = s.strip_suffix("rad") {
        (rest.to_string(), 1.0)
    } else {
        (s, 1.0)
    };
    let (num, den) = match s.split_once('/') {
        Some((n, d)) => (n, Some(d)),
        None => (s.as_str(), None),
    };
    let value = product(num).ok_or_else(bad)?;
    let value = match den {
        Some(d) => {
            let d = product(d).ok_or_else(bad)?;
            if d == 0.0 {
                return Err(bad());
            }
            value / d
        }
        None => value,
    };
    let value = value * unit;
    if !value.is_finite() {
        return Err(SpecError::out_of_range(field, text, "a finite angle"));
    }
    Ok(value)
}

/// Whether white space stands inside a number or a word (`0.0 5`, `1 2`, `p i`, `1e 3`):
/// spaces may stand only around the operators and between a number and `pi` or a unit.
fn splits_a_token(s: &str) -> bool {
    let operator = |c: char| matches!(c, '*' | '/' | '+' | '-');
    let chars: Vec<char> = s.chars().collect();
    (1..chars.len()).any(|i| {
        if !chars[i].is_whitespace() || chars[i - 1].is_whitespace() {
            return false;
        }
        let before = chars[i - 1];
        let Some(j) = (i..chars.len()).find(|&j| !chars[j].is_whitespace()) else {
            return false;
        };
        if operator(before) || operator(chars[j]) {
            return false;
        }
        let rest: String = chars[j..].iter().collect();
        let unit = ["pi", "deg", "rad"].iter().any(|u| rest.starts_with(u));
        !((before.is_ascii_digit() || before == '.') && unit)
    })
}

/// Parses `[-]k`, `[-]kpi`, `[-]k*pi`, `[-]pi`, with k a decimal literal.
fn product(s: &str) -> Option<f64> {
    let (sign, s) = match s.strip_prefix('-') {
        Some(r) => (-1.0, r),
        None => (1.0, s.strip_prefix('+').unwrap_or(s)),
    };
    let value = if let Some(k) = s.strip_suffix("pi") {
        match k.strip_suffix('*') {
            // `*pi` needs a factor.
            Some(k) => decimal(k)? * PI,
            None if k.is_empty() => PI,
            None => decimal(k)? * PI,
        }
    } else {
        decimal(s)?
    };
    Some(sign * value)
}

/// A finite decimal literal without sign: `12`, `0.5`, `.5`, `5.`, `1e-3`, `2.5E+2`.
/// Not `inf`, `nan`, `infinity`, hex or an empty string.
fn decimal(s: &str) -> Option<f64> {
    let (mantissa, exponent) = match s.find(['e', 'E']) {
        Some(i) => (&s[..i], Some(&s[i + 1..])),
        None => (s, None),
    };
    let digits = mantissa.chars().filter(char::is_ascii_digit).count();
    let dots = mantissa.chars().filter(|&c| c == '.').count();
    if digits == 0 || dots > 1 || digits + dots != mantissa.len() {
        return None;
    }
    if let Some(e) = exponent {
        let e = e.strip_prefix(['+', '-']).unwrap_or(e);
        if e.is_empty() || !e.chars().all(|c| c.is_ascii_digit()) {
            return None;
        }
    }
    s.parse::<f64>().ok().filter(|v| v.is_finite())
}

/// `a` rad wrapped into [-pi, pi): the signed difference of two headings.
pub fn wrap_pi(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}

/// Writes an angle as a multiple or fraction of pi when it is one (`0.24pi`, `pi/60`,
/// `-pi/64`), else in radians with four decimals.
pub fn format_pi(rad: f64) -> String {
    let k = rad / PI;
    if k.abs() < 1e-12 {
        return "0".to_string();
    }
    let n = (1.0 / k).round();
    if n.abs() >= 5.0 && n.abs() <= 1000.0 && (k - 1.0 / n).abs() < 1e-12 {
        let sign = if n < 0.0 { "-" } else { "" };
        return format!("{sign}pi/{}", n.abs());
    }
    let r = (k * 1e4).round() / 1e4;
    if (k - r).abs() < 1e-9 {
        return format!("{r}pi");
    }
    format!("{rad:.4} rad")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_multiples_and_fractions_of_pi() {
        let cases = [
            ("0.5pi", 0.5 * PI),
            ("1.5π", 1.5 * PI),
            ("pi/60", PI / 60.0),
            ("3*pi/4", 0.75 * PI),
            ("-pi", -PI),
            ("2 pi", 2.0 * PI),
            ("0.25", 0.25),
            ("90deg", PI / 2.0),
            ("pi/2 rad", PI / 2.0),
        ];
        for (text, want) in cases {
            let got = parse_angle("beta", text).unwrap();
            assert!((got - want).abs() < 1e-15, "{text}: {got} vs {want}");
        }
    }

    #[test]
    fn rejects_garbage_naming_field_and_value() {
        for text in [
            "", "pie", "1/0", "nan", "inf", "pi/", "abc", "deg", "--1", "1e400",
        ] {
            let err = parse_angle("sigma", text).unwrap_err().to_string();
            assert!(err.contains("sigma"), "{err}");
        }
    }

    #[test]
    fn spaces_inside_a_number_or_a_word_are_errors_not_joined() {
        // They were dropped: `0.0 5` read as 0.05, `1 2` as 12, `p i/60` as pi/60.
        for text in [
            "0.0 5", "1 2", "p i/60", "1e 3", "1 e3", "3 0deg", "0.5 p i", "d eg",
        ] {
            let err = parse_angle("A_h", text).unwrap_err().to_string();
            assert!(err.contains("`A_h`") && err.contains(text), "{text}: {err}");
        }
        // Around the operators and before pi or a unit they stay allowed.
        for (text, want) in [
            ("3 * pi / 4", 0.75 * PI),
            ("- pi", -PI),
            ("0.5 pi", 0.5 * PI),
            ("30 deg", PI / 6.0),
            (" pi/60 ", PI / 60.0),
            ("2 rad", 2.0),
        ] {
            let got = parse_angle("A_h", text).unwrap();
            assert!((got - want).abs() < 1e-15, "{text}: {got} vs {want}");
        }
    }

    #[test]
    fn pi_over_inf_and_a_bare_star_pi_are_errors_naming_the_field() {
        // Today `pi/inf` parsed as 0 and `*pi` as pi.
        for (field, text) in [
            ("sigma", "pi/inf"),
            ("sigma", "pi/infinity"),
            ("beta", "*pi"),
            ("beta", "-*pi"),
            ("beta", "nan*pi"),
            ("beta", "inf pi"),
            ("A_h", "1/nan"),
            ("A_h", "0x10"),
            ("A_h", "1e"),
            ("A_h", "1.2.3"),
        ] {
            let err = parse_angle(field, text).unwrap_err().to_string();
            assert!(
                err.contains(&format!("`{field}`")) && err.contains(text),
                "{text}: {err}"
            );
        }
        // Decimal literals with exponents still parse.
        assert_eq!(parse_angle("w", "1e-3").unwrap(), 1e-3);
        assert!((parse_angle("w", "2.5E+1*pi").unwrap() - 25.0 * PI).abs() < 1e-12);
        assert!((parse_angle("w", ".5pi").unwrap() - 0.5 * PI).abs() < 1e-15);
    }

    #[test]
    fn formats_pi_multiples() {
        assert_eq!(format_pi(0.24 * PI), "0.24pi");
        assert_eq!(format_pi(0.0), "0");
        assert_eq!(format_pi(PI / 64.0), "pi/64");
        assert_eq!(format_pi(-PI / 60.0), "-pi/60");
        assert_eq!(format_pi(1.0), "1.0000 rad");
    }
}
