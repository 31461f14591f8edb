//! Where a value falls among a table's interval borders.
//!
//! Temporary: `fat` is gaining FAT evaluation methods; once they are on main
//! the engine takes its interval lookup from there and this file goes.

/// The interval of `borders` that `value` is evaluated in, and the position
/// in it: `(i, t)` such that the value is `v[i] * (1 - t) + v[i + 1] * t`.
/// Past the outermost borders the outermost interval goes on (`t < 0` or
/// `t > 1`), which continues its slope. `None` when there are fewer than two
/// borders (such a table holds only the zero at border 0).
pub(crate) fn interval(borders: &[f32], value: f32) -> Option<(usize, f32)> {
    if borders.len() < 2 {
        return None;
    }
    let above = borders.partition_point(|&b| b <= value);
    let i = above.saturating_sub(1).min(borders.len() - 2);
    let t = (value - borders[i]) / (borders[i + 1] - borders[i]);
    Some((i, t))
}

#[cfg(test)]
mod tests {
    use super::interval;

    #[test]
    fn inside_and_beyond() {
        let b = [-10.0, 0.0, 100.0];
        assert_eq!(interval(&b, 50.0), Some((1, 0.5)));
        assert_eq!(interval(&b, 0.0), Some((1, 0.0)));
        assert_eq!(interval(&b, -5.0), Some((0, 0.5)));
        assert_eq!(interval(&b, 200.0), Some((1, 2.0)));
        assert_eq!(interval(&b, -20.0), Some((0, -1.0)));
        assert_eq!(interval(&[0.0], 3.0), None);
    }
}
