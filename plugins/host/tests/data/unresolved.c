/* A plugin library the loader cannot load: it needs a symbol nothing
 * defines (linked with undefined symbols allowed, as -shared does). */
#include "fap_plugin.h"

extern const FapPluginVTable *facekit_test_symbol_that_does_not_exist(void);

FAP_PLUGIN_EXPORT const FapPluginVTable *fap_plugin_entry_v1(uint16_t major, uint16_t minor) {
    (void)major;
    (void)minor;
    return facekit_test_symbol_that_does_not_exist();
}
