//! What every target that gets a `FaceModel` checks on it (included with `#[path]`).

use fat::FaceModel;

/// The model's own accessors must not panic, and a model that validates
/// must come back exactly through the face model file:
/// `fat::format::read(write(m)) == m` (compared through `Debug`, which
/// tells -0.0 from 0.0 and NaN from NaN alike).
pub fn check_model(m: &FaceModel) {
    let _ = m.summary();
    let _ = m.fapu();
    if m.validate().is_err() {
        return;
    }
    let text = match fat::format::write(m) {
        Ok(t) => t,
        Err(e) => panic!("a model that validates is not written: {e}"),
    };
    let back = match fat::format::read(text.as_bytes(), "written.wrl") {
        Ok(b) => b,
        Err(e) => panic!("a written model does not read back: {e}\n{text}"),
    };
    assert_eq!(
        format!("{back:?}"),
        format!("{m:?}"),
        "read(write(m)) != m\n{text}"
    );
}
