//! `libfap_idle.so`: the idle-life plugin ([`fap_idle::IdlePlugin`])
//! behind the facekit plugin ABI.

fap_plugin::export_fap_source!(fap_idle::IdlePlugin);
