//! Physical quantities in the machine file: a bare number is taken in SI units, a string carries
//! its own unit ("30 mm", "210 GPa", "1e8 N m/rad"). A string without a unit, or with a unit of the
//! wrong dimension, is an error that names the accepted units.

use serde::de::{self, Deserializer, Visitor};
use std::fmt;

/// The physical dimensions a machine file uses, each with the units it accepts and their SI factor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dimension {
    Length,
    Mass,
    Density,
    Modulus,
    Stiffness,
    RotationalStiffness,
    Damping,
    Force,
    Torque,
    Inertia,
    Time,
    Angle,
    AngularSpeed,
    Acceleration,
    Current,
    Voltage,
    Resistance,
    Inductance,
    Frequency,
    /// Force per unit displacement per unit length (seal and electromagnetic coefficients r_e, r_v).
    StiffnessPerLength,
    /// Mass per unit length.
    LinearMass,
}

impl Dimension {
    /// Accepted unit spellings (after normalisation: no spaces, `*` or `·`) and their factor to SI.
    fn units(self) -> &'static [(&'static str, f64)] {
        use Dimension::*;
        match self {
            Length => &[("m", 1.0), ("mm", 1e-3), ("cm", 1e-2), ("um", 1e-6), ("µm", 1e-6), ("km", 1e3)],
            Mass => &[("kg", 1.0), ("g", 1e-3), ("t", 1e3)],
            Density => &[("kg/m^3", 1.0), ("g/cm^3", 1e3)],
            Modulus => &[("Pa", 1.0), ("kPa", 1e3), ("MPa", 1e6), ("GPa", 1e9), ("N/m^2", 1.0), ("N/mm^2", 1e6)],
            Stiffness => &[("N/m", 1.0), ("N/mm", 1e3), ("kN/mm", 1e6), ("MN/m", 1e6), ("N/um", 1e6)],
            RotationalStiffness => &[("Nm/rad", 1.0), ("Nm", 1.0), ("kNm/rad", 1e3), ("MNm/rad", 1e6)],
            Damping => &[("Ns/m", 1.0), ("kNs/m", 1e3)],
            Force => &[("N", 1.0), ("kN", 1e3), ("MN", 1e6)],
            Torque => &[("Nm", 1.0), ("kNm", 1e3)],
            Inertia => &[("kgm^2", 1.0), ("gcm^2", 1e-7), ("kgmm^2", 1e-6)],
            Time => &[("s", 1.0), ("ms", 1e-3), ("us", 1e-6), ("µs", 1e-6), ("ns", 1e-9)],
            Angle => &[("rad", 1.0), ("deg", std::f64::consts::PI / 180.0)],
            AngularSpeed => &[
                ("rad/s", 1.0),
                ("rpm", std::f64::consts::PI / 30.0),
                ("Hz", 2.0 * std::f64::consts::PI),
            ],
            Acceleration => &[("m/s^2", 1.0), ("g", 9.80665)],
            Current => &[("A", 1.0), ("mA", 1e-3)],
            Voltage => &[("V", 1.0), ("kV", 1e3), ("mV", 1e-3)],
            Resistance => &[("Ohm", 1.0), ("Ω", 1.0), ("mOhm", 1e-3), ("kOhm", 1e3)],
            Inductance => &[("H", 1.0), ("mH", 1e-3), ("uH", 1e-6), ("µH", 1e-6)],
            Frequency => &[("Hz", 1.0), ("kHz", 1e3), ("MHz", 1e6)],
            StiffnessPerLength => &[("N/m^2", 1.0), ("N/mm^2", 1e6), ("MN/m^2", 1e6)],
            LinearMass => &[("kg/m", 1.0)],
        }
    }

    /// The SI unit this dimension is stored in.
    pub fn si_unit(self) -> &'static str {
        self.units()[0].0
    }

    /// Parses "<number> <unit>" into the SI value.
    pub fn parse(self, text: &str) -> Result<f64, String> {
        let text = text.trim();
        let split = text
            .char_indices()
            .find(|&(i, c)| !(c.is_ascii_digit() || matches!(c, '.' | '+' | '-') || is_exponent(text, i)))
            .map(|(i, _)| i)
            .unwrap_or(text.len());
        let (number, unit) = text.split_at(split);
        let value: f64 = number
            .trim()
            .parse()
            .map_err(|_| format!("`{text}` does not start with a number"))?;
        let unit = normalise_unit(unit);
        if unit.is_empty() {
            return Err(format!(
                "`{text}` has no unit: write a bare number for SI ({}) or add one of {}",
                self.si_unit(),
                self.accepted()
            ));
        }
        let factor = self
            .units()
            .iter()
            .find(|(name, _)| *name == unit)
            .map(|(_, factor)| *factor)
            .ok_or_else(|| format!("unit `{unit}` in `{text}` is not a unit of {self:?}; accepted: {}", self.accepted()))?;
        Ok(scale(number.trim(), value, factor))
    }

    fn accepted(self) -> String {
        self.units().iter().map(|(u, _)| *u).collect::<Vec<_>>().join(", ")
    }
}

/// value * factor, exact to the last bit for decimal prefixes: "100 us" is the f64 nearest to
/// 1e-4 (as "100e-6" would be), not 100 * 1e-6 = 9.999999999999999e-5. The result depends on
/// no C library function (the platforms' `log10` and `powi` differ in the last bit), so every
/// platform reads the same machine file to the same values.
fn scale(number: &str, value: f64, factor: f64) -> f64 {
    let Some(exponent) = decimal_exponent(factor) else {
        return value * factor;
    };
    if exponent == 0 {
        return value;
    }
    let (mantissa, own) = match number.find(['e', 'E']) {
        Some(i) => (&number[..i], number[i + 1..].parse::<i32>().unwrap_or(0)),
        None => (number, 0),
    };
    format!("{mantissa}e{}", own + exponent).parse().unwrap_or(value * factor)
}

/// The n with factor = 10^n exactly (as Rust parses "1en"), for the prefixes' range of n.
fn decimal_exponent(factor: f64) -> Option<i32> {
    (-24..=24).find(|n| format!("1e{n}").parse::<f64>() == Ok(factor))
}

/// An `e` or `E` inside a number such as `1.5e-3` (followed by a digit or a sign), not the start of a unit.
fn is_exponent(text: &str, i: usize) -> bool {
    let bytes = text.as_bytes();
    matches!(bytes[i], b'e' | b'E')
        && i > 0
        && bytes[i - 1].is_ascii_digit()
        && bytes.get(i + 1).is_some_and(|c| c.is_ascii_digit() || matches!(c, b'-' | b'+'))
}

fn normalise_unit(unit: &str) -> String {
    unit.chars()
        .filter(|c| !c.is_whitespace() && *c != '*' && *c != '·')
        .collect::<String>()
        .replace('²', "^2")
        .replace('³', "^3")
        .replace("m2", "m^2")
        .replace("m3", "m^3")
}

struct QuantityVisitor(Dimension);

impl<'de> Visitor<'de> for QuantityVisitor {
    type Value = f64;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "a number in {} or a string with a unit of {:?}", self.0.si_unit(), self.0)
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> Result<f64, E> {
        Ok(v)
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<f64, E> {
        Ok(v as f64)
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<f64, E> {
        Ok(v as f64)
    }
    fn visit_str<E: de::Error>(self, v: &str) -> Result<f64, E> {
        self.0.parse(v).map_err(E::custom)
    }
}

/// Deserializes a quantity of the given dimension.
pub fn quantity<'de, D: Deserializer<'de>>(d: D, dim: Dimension) -> Result<f64, D::Error> {
    d.deserialize_any(QuantityVisitor(dim))
}

/// Generates, per dimension, a `deserialize_with` function for a required and an optional field.
macro_rules! quantity_fields {
    ($($name:ident, $opt:ident => $dim:ident;)*) => {$(
        pub fn $name<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
            quantity(d, Dimension::$dim)
        }
        pub fn $opt<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
            quantity(d, Dimension::$dim).map(Some)
        }
    )*};
}

quantity_fields! {
    length, opt_length => Length;
    mass, opt_mass => Mass;
    density, opt_density => Density;
    modulus, opt_modulus => Modulus;
    stiffness, opt_stiffness => Stiffness;
    rotational_stiffness, opt_rotational_stiffness => RotationalStiffness;
    damping, opt_damping => Damping;
    force, opt_force => Force;
    torque, opt_torque => Torque;
    inertia, opt_inertia => Inertia;
    time, opt_time => Time;
    angle, opt_angle => Angle;
    angular_speed, opt_angular_speed => AngularSpeed;
    acceleration, opt_acceleration => Acceleration;
    current, opt_current => Current;
    voltage, opt_voltage => Voltage;
    resistance, opt_resistance => Resistance;
    inductance, opt_inductance => Inductance;
    frequency, opt_frequency => Frequency;
    stiffness_per_length, opt_stiffness_per_length => StiffnessPerLength;
    linear_mass, opt_linear_mass => LinearMass;
}

/// A plain number (dimensionless), accepting integers too.
pub fn number<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    struct Plain;
    impl<'de> Visitor<'de> for Plain {
        type Value = f64;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("a number")
        }
        fn visit_f64<E: de::Error>(self, v: f64) -> Result<f64, E> {
            Ok(v)
        }
        fn visit_i64<E: de::Error>(self, v: i64) -> Result<f64, E> {
            Ok(v as f64)
        }
        fn visit_u64<E: de::Error>(self, v: u64) -> Result<f64, E> {
            Ok(v as f64)
        }
    }
    d.deserialize_any(Plain)
}

pub fn opt_number<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    number(d).map(Some)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_units_to_si() {
        assert_eq!(Dimension::Length.parse("30 mm").unwrap(), 30.0 * 1e-3);
        assert_eq!(Dimension::Modulus.parse("210GPa").unwrap(), 210.0 * 1e9);
        assert_eq!(Dimension::Length.parse("1.5e-3 m").unwrap(), 1.5e-3);
        assert_eq!(Dimension::RotationalStiffness.parse("1e8 N m/rad").unwrap(), 1e8);
        assert_eq!(Dimension::Inertia.parse("0.02 kg·m²").unwrap(), 0.02);
        assert!((Dimension::AngularSpeed.parse("3600 rpm").unwrap() - 120.0 * std::f64::consts::PI).abs() < 1e-12);
        // Decimal prefixes give the nearest f64, as writing the value in SI would.
        assert_eq!(Dimension::Time.parse("100 us").unwrap(), 1e-4);
        assert_eq!(Dimension::Length.parse("0.3 mm").unwrap(), 0.3e-3);
        assert_eq!(Dimension::Length.parse("1.5e2 um").unwrap(), 1.5e-4);
        assert_eq!(Dimension::Length.parse("0.45 mm").unwrap(), 0.45e-3);
        assert_eq!(Dimension::Modulus.parse("0.2 MPa").unwrap(), 2e5);
    }

    #[test]
    fn decimal_prefixes_are_recognised_without_the_c_library() {
        assert_eq!(decimal_exponent(1e-3), Some(-3));
        assert_eq!(decimal_exponent(1e-24), Some(-24));
        assert_eq!(decimal_exponent(1e9), Some(9));
        assert_eq!(decimal_exponent(1.0), Some(0));
        assert_eq!(decimal_exponent(std::f64::consts::PI / 30.0), None);
        assert_eq!(decimal_exponent(0.3e-3), None);
    }

    #[test]
    fn rejects_missing_and_wrong_units() {
        assert!(Dimension::Length.parse("30").unwrap_err().contains("has no unit"));
        assert!(Dimension::Length.parse("30 kg").unwrap_err().contains("not a unit of Length"));
        assert!(Dimension::Length.parse("abc mm").unwrap_err().contains("does not start with a number"));
    }
}
