//! Declared counts in the text importers are checked against what the file
//! still holds before anything is reserved, and the check itself costs O(1):
//! a huge count fails at once with its line and column, and many small
//! declared lists read in time linear in the file.

use fat::import::{ImportErrorKind, candide3, morphfaces};

#[test]
fn a_wfm_declaring_4294967295_vertices_fails_at_the_count() {
    let text = "# VERTEX LIST:\n4294967295\n0 0 0\n";
    let e = candide3::parse_wfm(text.as_bytes(), "huge.wfm").unwrap_err();
    assert!(matches!(e.kind, ImportErrorKind::Structure(_)), "{e}");
    assert_eq!((e.line(), e.column()), (Some(2), Some(1)), "{e}");
    assert!(e.to_string().contains("only 1 data lines follow"), "{e}");
}

/// 200,000 animation units that move no vertex (2.6 MB): each unit's count
/// is checked against the data lines left; counting them by a scan of the
/// rest of the file made this take minutes (quadratic), now it is linear.
#[test]
fn two_hundred_thousand_empty_units_are_checked_in_linear_time() {
    let units = 200_000;
    let mut text = String::from(
        "# VERTEX LIST:\n3\n0 0 0\n1 0 0\n0 1 0\n# FACE LIST:\n1\n0 1 2\n# ANIMATION UNITS LIST:\n",
    );
    text.push_str(&format!("{}\n", units + 1));
    for k in 0..units {
        text.push_str(&format!("# AUV{k}\n0\n"));
    }
    // The last unit declares more vertices than lines are left: a located
    // error after all the others were checked.
    text.push_str("# AUV last\n7\n0 0 0 0\n");
    let lines = text.lines().count();
    let e = candide3::parse_wfm(text.as_bytes(), "many-units.wfm").unwrap_err();
    assert!(matches!(e.kind, ImportErrorKind::Structure(_)), "{e}");
    assert_eq!(e.line(), Some(lines - 1), "{e}");
    assert!(e.to_string().contains("7 vertices declared"), "{e}");
}

#[test]
fn a_morphfaces_set_declaring_4294967295_vertices_fails_at_the_count() {
    let shared = b"4294967295\n0.5 0.5\n";
    let e = morphfaces::import(&[("SharedTexTri.txt", shared.as_slice())]).unwrap_err();
    assert!(matches!(e.kind, ImportErrorKind::Structure(_)), "{e}");
    assert_eq!((e.line(), e.column()), (Some(1), Some(1)), "{e}");
    assert!(e.to_string().contains("only 2 numbers follow"), "{e}");
}
