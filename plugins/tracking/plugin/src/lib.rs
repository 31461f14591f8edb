//! `libfap_tracking.so`: the face-tracking file plugin
//! ([`fap_tracking::TrackingPlugin`]) behind the facekit plugin ABI.

fap_plugin::export_fap_source!(fap_tracking::TrackingPlugin);
