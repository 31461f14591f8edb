//! Head pose from a 4x4 transformation matrix: MediaPipe Face Landmarker's
//! `facialTransformationMatrixes`, one per face.
//!
//! The matrix maps MediaPipe's canonical face model into its metric camera
//! space (right-handed, the camera at the origin looking down −Z, +Y up).
//! A face looking straight into the camera has the identity rotation, so
//! in the canonical model +X is the subject's left (the image's right in an
//! unmirrored picture), +Y up and +Z out of the face. The rotation part is
//! taken apart as `R = Ry(yaw) · Rx(pitch) · Rz(roll)` (a head turns about
//! the vertical, nods about the turned ear-to-ear axis, tilts about its
//! nose), which stays well defined for every pose a head reaches
//! (pitch within ±90°).
//!
//! The angles come out in the convention of the readers' `head_*` channels,
//! which is Live Link Face's, so that the one `[rotations]` table of the
//! ARKit mapping turns both into FAPs 48-50 alike: yaw positive towards the
//! face's right, pitch positive downwards, roll positive towards the face's
//! right. A head turned to its own left is therefore a negative yaw here,
//! and FAP 49 (head_yaw, positive to the face's left) positive after the
//! mapping's gain of −100000.
//!
//! A mirrored input (a selfie view) swaps left and right in the matrix as
//! it does in the blendshapes; the reader takes what the tracker wrote.
//!
//! ```
//! use fap_tracking::blendshapes::pose::{head_angles, Layout, matrix_from_flat};
//!
//! // A head turned 0.3 rad to its own left: a rotation of +0.3 about +Y,
//! // as MediaPipe's JavaScript result gives it (column-major data).
//! let (s, c) = (0.3f64.sin(), 0.3f64.cos());
//! let data = [c, 0.0, -s, 0.0, 0.0, 1.0, 0.0, 0.0, s, 0.0, c, 0.0, 1.5, -2.0, -40.0, 1.0];
//! let m = matrix_from_flat(&data, Layout::ColumnMajor).unwrap();
//! let [yaw, pitch, roll] = head_angles(&m).unwrap();
//! assert!((yaw + 0.3).abs() < 1e-6 && pitch.abs() < 1e-6 && roll.abs() < 1e-6);
//! ```

/// How 16 numbers lay out a 4x4 matrix.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layout {
    /// Column after column: MediaPipe's `MatrixData` default, and what its
    /// JavaScript `Matrix.data` holds (the packed data as it comes).
    ColumnMajor,
    /// Row after row (`MatrixData.layout = ROW_MAJOR`).
    RowMajor,
}

/// A 4x4 matrix as `m[row][column]`.
pub type Matrix4 = [[f64; 4]; 4];

/// Why a matrix gives no head pose.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PoseError {
    /// Not 16 numbers (or not 4 rows of 4).
    #[error("expected a 4x4 matrix (16 numbers), found {0} numbers")]
    Size(usize),
    /// A value is NaN or infinite.
    #[error("the matrix holds a value that is not a finite number")]
    NotFinite,
    /// The upper-left 3x3 part is not a rotation (with a scale): a column
    /// of zeros, columns far from perpendicular, or a reflection.
    #[error("its upper-left 3x3 part is not a rotation: {0}")]
    NotARotation(&'static str),
}

/// The matrix of 16 numbers laid out as `layout`.
pub fn matrix_from_flat(data: &[f64], layout: Layout) -> Result<Matrix4, PoseError> {
    if data.len() != 16 {
        return Err(PoseError::Size(data.len()));
    }
    let mut m = [[0.0; 4]; 4];
    for (k, &v) in data.iter().enumerate() {
        let (r, c) = match layout {
            Layout::ColumnMajor => (k % 4, k / 4),
            Layout::RowMajor => (k / 4, k % 4),
        };
        m[r][c] = v;
    }
    Ok(m)
}

/// How far from perpendicular two unit columns may be (the cosine of their
/// angle): a tracker's matrix is a rotation up to rounding, while a matrix
/// that is not one (a shear, numbers in the wrong order) is far off.
const MAX_COLUMN_COSINE: f64 = 0.05;

/// `[yaw, pitch, roll]` in radians of the head posed by `m`, in the
/// channels' convention (see the [module docs](self)). The translation
/// and the bottom row are not used (FAPs move no head in space); a uniform
/// or per-axis scale is divided out.
pub fn head_angles(m: &Matrix4) -> Result<[f32; 3], PoseError> {
    if m.iter().flatten().any(|v| !v.is_finite()) {
        return Err(PoseError::NotFinite);
    }
    // The rotation's columns, each scaled to length 1.
    let mut r = [[0.0f64; 3]; 3];
    for c in 0..3 {
        let len = (0..3).map(|i| m[i][c] * m[i][c]).sum::<f64>().sqrt();
        // Finite (checked above), so no NaN slips past this.
        if len <= 1e-9 {
            return Err(PoseError::NotARotation("a column of zeros"));
        }
        for i in 0..3 {
            r[i][c] = m[i][c] / len;
        }
    }
    let dot = |a: usize, b: usize| (0..3).map(|i| r[i][a] * r[i][b]).sum::<f64>();
    if dot(0, 1).abs() > MAX_COLUMN_COSINE
        || dot(0, 2).abs() > MAX_COLUMN_COSINE
        || dot(1, 2).abs() > MAX_COLUMN_COSINE
    {
        return Err(PoseError::NotARotation("its columns are not perpendicular"));
    }
    let det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1])
        - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
        + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
    if det <= 0.0 {
        return Err(PoseError::NotARotation(
            "it mirrors (a negative determinant)",
        ));
    }
    // R = Ry(a) Rx(b) Rz(c):
    //   R[1][2] = -sin b, R[0][2] = sin a cos b, R[2][2] = cos a cos b,
    //   R[1][0] = cos b sin c, R[1][1] = cos b cos c.
    let pitch = (-r[1][2]).clamp(-1.0, 1.0).asin();
    let yaw = r[0][2].atan2(r[2][2]);
    let roll = r[1][0].atan2(r[1][1]);
    // About +Y towards +X is the face's left; the channels' yaw is
    // positive to the right. About +X tips the face's forward axis down,
    // and about +Z moves the top of the head to −X, the face's right: both
    // as the channels count them.
    Ok([-yaw as f32, pitch as f32, roll as f32])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ry(a: f64) -> [[f64; 3]; 3] {
        let (s, c) = a.sin_cos();
        [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
    }
    fn rx(a: f64) -> [[f64; 3]; 3] {
        let (s, c) = a.sin_cos();
        [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]
    }
    fn rz(a: f64) -> [[f64; 3]; 3] {
        let (s, c) = a.sin_cos();
        [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    }
    fn mul(a: [[f64; 3]; 3], b: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
        let mut o = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                o[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
            }
        }
        o
    }
    fn pose(yaw: f64, pitch: f64, roll: f64, scale: f64) -> Matrix4 {
        let r = mul(mul(ry(yaw), rx(pitch)), rz(roll));
        let mut m = [[0.0; 4]; 4];
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] = r[i][j] * scale;
            }
        }
        m[0][3] = 3.0;
        m[1][3] = -1.0;
        m[2][3] = -45.0;
        m[3][3] = 1.0;
        m
    }

    #[test]
    fn angles_come_back_with_the_channels_signs() {
        for &(a, b, c) in &[
            (0.0, 0.0, 0.0),
            (0.4, 0.0, 0.0),
            (0.0, 0.3, 0.0),
            (0.0, 0.0, -0.2),
            (-0.7, 0.25, 0.15),
            (1.2, -0.9, 0.5),
        ] {
            let [yaw, pitch, roll] = head_angles(&pose(a, b, c, 1.7)).unwrap();
            assert!((f64::from(yaw) + a).abs() < 1e-5, "{a} {b} {c}: {yaw}");
            assert!((f64::from(pitch) - b).abs() < 1e-5, "{a} {b} {c}: {pitch}");
            assert!((f64::from(roll) - c).abs() < 1e-5, "{a} {b} {c}: {roll}");
        }
    }

    #[test]
    fn the_forward_axis_turns_as_the_signs_say() {
        // Rotation about +Y by a small positive angle moves the face's
        // forward axis (+Z) towards +X, the subject's left.
        let m = pose(0.2, 0.0, 0.0, 1.0);
        assert!(m[0][2] > 0.0);
        // Positive pitch moves it down (−Y).
        let m = pose(0.0, 0.2, 0.0, 1.0);
        assert!(m[1][2] < 0.0);
        // Positive roll moves the top of the head (+Y) to −X.
        let m = pose(0.0, 0.0, 0.2, 1.0);
        assert!(m[0][1] < 0.0);
    }

    #[test]
    fn layouts_are_transposes() {
        let m = pose(0.3, 0.1, -0.1, 1.0);
        let col: Vec<f64> = (0..16).map(|k| m[k % 4][k / 4]).collect();
        let row: Vec<f64> = (0..16).map(|k| m[k / 4][k % 4]).collect();
        assert_eq!(matrix_from_flat(&col, Layout::ColumnMajor).unwrap(), m);
        assert_eq!(matrix_from_flat(&row, Layout::RowMajor).unwrap(), m);
        assert_eq!(
            matrix_from_flat(&row[..12], Layout::RowMajor),
            Err(PoseError::Size(12))
        );
    }

    #[test]
    fn what_is_not_a_rotation_is_refused() {
        let mut m = pose(0.0, 0.0, 0.0, 1.0);
        m[0][0] = f64::NAN;
        assert_eq!(head_angles(&m), Err(PoseError::NotFinite));
        let mut m = pose(0.0, 0.0, 0.0, 1.0);
        m[0][0] = 0.0;
        m[1][0] = 0.0;
        m[2][0] = 0.0;
        assert!(matches!(head_angles(&m), Err(PoseError::NotARotation(_))));
        let mut m = pose(0.0, 0.0, 0.0, 1.0);
        m[0][1] = 1.0; // a shear
        assert!(matches!(head_angles(&m), Err(PoseError::NotARotation(_))));
        let mut m = pose(0.0, 0.0, 0.0, 1.0);
        m[0][0] = -1.0; // a mirror
        assert!(matches!(head_angles(&m), Err(PoseError::NotARotation(_))));
    }
}
