//! `libfap_espeak.so`: the visual text-to-speech plugin
//! ([`fap_espeak::EspeakPlugin`]) behind the facekit plugin ABI.

fap_plugin::export_fap_source!(fap_espeak::EspeakPlugin);
