//! Ramps and bumps shared by the geometry, the FATs and the sequence. Their
//! slopes are continuous, so surfaces built from them have no creases and
//! motions no jerks.

/// 0 up to `e0`, 1 from `e1` on, and between a cubic flat at both ends.
pub(crate) fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// A bell of height 1 at `t = 0`.
pub(crate) fn gauss(t: f32) -> f32 {
    (-t * t).exp()
}

/// A round bell of height 1 at the origin of the (a, b) plane.
pub(crate) fn gauss2(a: f32, b: f32) -> f32 {
    (-(a * a + b * b)).exp()
}

/// Polynomial smooth minimum: a min() without a crease.
pub(crate) fn smin(a: f32, b: f32, k: f32) -> f32 {
    let h = (0.5 + 0.5 * (b - a) / k).clamp(0.0, 1.0);
    b + (a - b) * h - k * h * (1.0 - h)
}
