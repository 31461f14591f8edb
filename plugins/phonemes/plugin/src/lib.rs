//! `libfap_phonemes.so`: the timed-phoneme lip-sync plugin
//! ([`fap_phonemes::PhonemesPlugin`]) behind the facekit plugin ABI.

fap_plugin::export_fap_source!(fap_phonemes::PhonemesPlugin);
