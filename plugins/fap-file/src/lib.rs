//! The fap-file content-source plugin: plays .fap and .fba files.
