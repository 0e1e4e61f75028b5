//! Scalar figures of merit computed from trajectories.

/// The first time after which every later sample satisfies `|value| ≤ tol` for all given
/// signals; `None` if the last sample is still outside.
pub fn settling_time(t: &[f64], signals: &[(&[f64], f64)]) -> Option<f64> {
    let inside = |k: usize| signals.iter().all(|(s, tol)| s[k].abs() <= *tol);
    let n = t.len();
    if n == 0 || !inside(n - 1) {
        return None;
    }
    let mut k = n - 1;
    while k > 0 && inside(k - 1) {
        k -= 1;
    }
    Some(t[k])
}

/// Root-mean-square of the difference of two equally sampled signals.
pub fn rms_difference(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    if n == 0 {
        return 0.0;
    }
    (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / n as f64).sqrt()
}

/// The largest of `values`, 0 when there are none (figures of merit here are magnitudes:
/// errors, tilts, speeds). A NaN is passed over, as `f64::max` does.
pub fn largest(values: impl IntoIterator<Item = f64>) -> f64 {
    values.into_iter().fold(0.0, f64::max)
}

/// Largest absolute difference of two equally sampled signals.
pub fn max_abs_difference(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Largest absolute value.
pub fn peak_abs(a: &[f64]) -> f64 {
    a.iter().map(|v| v.abs()).fold(0.0, f64::max)
}

/// `vec![("a".to_string(), s.a), ("b".to_string(), s.b), …]`: figures of merit as sweep
/// columns, each named as its field in the metrics struct `s`.
#[macro_export]
macro_rules! named_fields {
    ($s:expr => $($field:ident),+ $(,)?) => {{
        let s = &$s;
        vec![$((stringify!($field).to_string(), s.$field)),+]
    }};
}

/// `vec![Column::of("a", &items, |p| p.a), …]`: a table of records, one column per field,
/// each named as its field.
#[macro_export]
macro_rules! field_columns {
    ($items:expr => $($field:ident),+ $(,)?) => {{
        let items = &$items;
        vec![$($crate::outputs::Column::of(stringify!($field), items, |p| p.$field)),+]
    }};
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settling_time_is_the_last_entry_into_the_band() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0];
        let s = [1.0, 0.05, 0.5, 0.05, 0.01];
        assert_eq!(settling_time(&t, &[(&s, 0.1)]), Some(3.0));
        assert_eq!(settling_time(&t, &[(&s, 0.001)]), None);
        assert_eq!(settling_time(&t, &[(&s, 2.0)]), Some(0.0));
    }

    #[test]
    fn rms_of_a_constant_offset_is_the_offset() {
        assert!((rms_difference(&[1.0, 2.0, 3.0], &[1.5, 2.5, 3.5]) - 0.5).abs() < 1e-15);
        assert_eq!(max_abs_difference(&[0.0, 1.0], &[0.0, -1.0]), 2.0);
    }
}
