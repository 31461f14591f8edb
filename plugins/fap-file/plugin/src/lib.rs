//! `libfap_file.so`: the .fap / .fba file player plugin
//! ([`fap_file::FapFilePlugin`]) behind the facekit plugin ABI.

fap_plugin::export_fap_source!(fap_file::FapFilePlugin);
