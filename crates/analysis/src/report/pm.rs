//! Numbers for people: a value with its error as `17.18 ± 0.04`, the error
//! to one or two significant digits (two when its leading digits are below
//! 35, as the Particle Data Group rounds) and the value rounded to the same
//! decimal place. Files keep full precision; this is for stdout only.

/// Placeholder printed for a missing (non-finite) number.
pub const MISSING: &str = "n/a";

/// The decimal exponent of the last significant digit of `err`, and `err`
/// rounded there.
fn error_place(err: f64) -> (i32, f64) {
    let e = err.log10().floor() as i32;
    let lead = err / 10f64.powi(e);
    let digits = if lead < 3.55 { 2 } else { 1 };
    let q = e - digits + 1;
    let scale = 10f64.powi(q);
    (q, (err / scale).round() * scale)
}

/// `value ± err`, both rounded to the error's last significant digit.
pub fn pm(value: f64, err: f64) -> String {
    if !value.is_finite() {
        return MISSING.into();
    }
    if !(err.is_finite() && err > 0.0) {
        return format!("{} ± {}", sig(value, 6), if err == 0.0 { "0" } else { MISSING });
    }
    let (q, err) = error_place(err);
    let mag = if value != 0.0 { value.abs().log10().floor() as i32 } else { q };
    if (-6..=0).contains(&q) && mag < 6 {
        let d = (-q) as usize;
        format!("{value:.d$} ± {err:.d$}")
    } else if (1..=4).contains(&q) && mag < 6 {
        let scale = 10f64.powi(q);
        format!("{:.0} ± {:.0}", (value / scale).round() * scale, err)
    } else {
        // Scientific, one exponent for both: (1.234 ± 0.005)e-7.
        let top = mag.max(q);
        let d = (top - q) as usize;
        let s = 10f64.powi(top);
        format!("({:.d$} ± {:.d$})e{top}", value / s, err / s)
    }
}

/// [`pm`] with a unit: `17.18 ± 0.04 Pa`.
pub fn pm_unit(value: f64, err: f64, unit: &str) -> String {
    if unit.is_empty() { pm(value, err) } else { format!("{} {unit}", pm(value, err)) }
}

/// `x` to `n` significant digits, fixed-point for moderate magnitudes.
pub fn sig(x: f64, n: usize) -> String {
    if !x.is_finite() {
        return MISSING.into();
    }
    if x == 0.0 {
        return "0".into();
    }
    let mag = x.abs().log10().floor() as i32;
    if (-4..6).contains(&mag) {
        let d = (n as i32 - 1 - mag).max(0) as usize;
        format!("{x:.d$}")
    } else {
        format!("{:.*e}", n.saturating_sub(1), x)
    }
}

/// `x` with `d` decimals, or [`MISSING`].
pub fn fixed(x: f64, d: usize) -> String {
    if x.is_finite() { format!("{x:.d$}") } else { MISSING.into() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_and_error_are_rounded_together() {
        assert_eq!(pm(17.17669, 0.0374), "17.18 ± 0.04");
        assert_eq!(pm(17.17669, 0.0174), "17.177 ± 0.017");
        assert_eq!(pm(0.0331, 0.00034), "0.03310 ± 0.00034");
        assert_eq!(pm(1234.0, 56.0), "1230 ± 60");
        assert_eq!(pm(2.5e-7, 3.1e-9), "(2.500 ± 0.031)e-7");
        assert_eq!(pm(1.7e7, 2.2e4), "(1.7000 ± 0.0022)e7");
        // The rounded error may carry into the next digit: 0.096 -> 0.10.
        assert_eq!(pm(5.0, 0.096), "5.00 ± 0.10");
    }

    #[test]
    fn missing_numbers_are_named() {
        assert_eq!(pm(f64::NAN, 0.1), "n/a");
        assert_eq!(pm(17.17669, f64::NAN), "17.1767 ± n/a");
        assert_eq!(sig(f64::NAN, 3), "n/a");
        assert_eq!(sig(0.000123456, 3), "0.000123");
        assert_eq!(sig(1.5e-9, 2), "1.5e-9");
    }
}
