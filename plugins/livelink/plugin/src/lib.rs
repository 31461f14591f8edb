//! `liblivelink.so`: the Live Link Face receiver plugin
//! ([`livelink::LiveLinkPlugin`]) behind the facekit plugin ABI.

fap_plugin::export_fap_source!(livelink::LiveLinkPlugin);
