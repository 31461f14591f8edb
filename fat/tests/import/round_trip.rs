//! Every importer's model survives the facekit face model file exactly
//! (`fat::format`): what an importer makes can be written and read back.

use fat::FaceModel;
use fat::import::{candide3, morphfaces, visage_fdp, xface_fdp};

use crate::corpus::{self, fixture};

fn round_trip(m: &FaceModel, what: &str) {
    let text = fat::format::write(m).unwrap_or_else(|e| panic!("{what}: {e}"));
    let back =
        fat::format::read(&text, &format!("{what}.wrl")).unwrap_or_else(|e| panic!("{what}: {e}"));
    assert_eq!(&back, m, "{what} changed on the way through the file");
}

#[test]
fn fixtures_round_trip_through_the_face_model_file() {
    let (o, mtl, f) = (
        fixture("face-small.obj"),
        fixture("face-small.mtl"),
        fixture("face-small.fdp"),
    );
    let m = visage_fdp::import_obj(
        &[("face-small.obj", &o)],
        &[("face-small.mtl", &mtl)],
        &f,
        "face-small.fdp",
    )
    .unwrap();
    round_trip(&m, "obj+visage");
    let x = fixture("face-small-xface.fdp");
    let m = xface_fdp::import_obj(&x, "face-small-xface.fdp", &[("face-small.wrl_0", &o)], &[])
        .unwrap();
    round_trip(&m, "obj+xface");
}

#[test]
fn corpus_imports_round_trip_through_the_face_model_file() {
    let Some(dir) = corpus::dir("corpus_imports_round_trip_through_the_face_model_file") else {
        return;
    };
    let mut checked = 0;
    for rel in [
        "faces/candide3/candide3-hunger720-variant.wfm",
        "faces/candide3/candide3-v3.1.6.wfm",
    ] {
        let m = candide3::import(&corpus::read(&dir, rel), rel).unwrap();
        round_trip(&m, rel);
        checked += 1;
    }
    let files = corpus::named_files(&dir, "faces/wildmagic-morphfaces", ".txt");
    let given: Vec<(&str, &[u8])> = files
        .iter()
        .map(|(n, b)| (n.as_str(), b.as_slice()))
        .collect();
    round_trip(&morphfaces::import(&given).unwrap().model, "morphfaces");
    checked += 1;
    assert_eq!(checked, 3);
}
