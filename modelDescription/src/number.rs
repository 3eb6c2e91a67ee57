//! Numbers in messages, written the way a person reads them.

/// `x` in its shortest round-trip form: plain decimals for magnitudes from 1e-4 to below 1e6
/// (0.75, 3600, -0.0025), exponent form beyond (1e-300, 2.5e15), so that no message spells
/// out hundreds of digits; NaN and the infinities as Rust writes them (NaN, inf, -inf).
pub fn readable(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-4..1e6).contains(&x.abs()) {
        x.to_string()
    } else {
        format!("{x:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::readable;

    #[test]
    fn moderate_numbers_are_plain_and_extreme_ones_in_exponent_form() {
        assert_eq!(readable(0.75), "0.75");
        assert_eq!(readable(3600.0), "3600");
        assert_eq!(readable(-0.0025), "-0.0025");
        assert_eq!(readable(1e-300), "1e-300");
        assert_eq!(readable(1e300), "1e300");
        assert_eq!(readable(2.5e15), "2.5e15");
        assert_eq!(readable(f64::NAN), "NaN");
        assert_eq!(readable(f64::NEG_INFINITY), "-inf");
        for x in [1e-300, 0.1 + 0.2, 123456.789, 1e300, -7.25e-9] {
            assert_eq!(readable(x).parse::<f64>(), Ok(x), "round trip of {x}");
        }
    }
}
