//! Number formatting for the text reports (never prints NaN).

/// `x` with six significant digits, in fixed notation when that is readable and scientific
/// otherwise; `n/a` for a non-finite value (which the command never expects to see).
pub fn num(x: f64) -> String {
    if !x.is_finite() {
        return "n/a".to_string();
    }
    let a = x.abs();
    if a == 0.0 {
        "0".to_string()
    } else if (1e-3..1e6).contains(&a) {
        let digits = (5 - a.log10().floor() as i32).max(0) as usize;
        format!("{x:.digits$}")
    } else {
        format!("{x:.5e}")
    }
}

/// The first `n` items of `items`, comma separated, with `…` when there are more.
pub fn first_few<T: std::fmt::Display>(items: &[T], n: usize) -> String {
    let mut s = items
        .iter()
        .take(n)
        .map(T::to_string)
        .collect::<Vec<_>>()
        .join(", ");
    if items.len() > n {
        s.push_str(", …");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers() {
        assert_eq!(num(-0.5), "-0.500000");
        assert_eq!(num(0.25), "0.250000");
        assert_eq!(num(123.456789), "123.457");
        assert_eq!(num(0.0), "0");
        assert_eq!(num(f64::NAN), "n/a");
        assert_eq!(num(1e-7), "1.00000e-7");
        assert_eq!(first_few(&[1, 2, 3], 2), "1, 2, …");
    }
}
