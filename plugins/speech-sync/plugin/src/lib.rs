//! `libfap_speech_sync.so`: the speech-synchronisation plugin
//! ([`fap_speech_sync::SpeechSyncPlugin`]) behind the facekit plugin ABI.

fap_plugin::export_fap_source!(fap_speech_sync::SpeechSyncPlugin);
