/* A shared library that is not a facekit plugin: no fap_plugin_entry_v1. */
#include "fap_plugin.h"

FAP_PLUGIN_EXPORT int fap_plugin_entry_v0(void) { return 1; }
