/* Plugins whose tables the host must refuse, one per -D switch:
 * ABI_V2 (another major), REFUSE (entry returns NULL), NULL_SLOT (no
 * next_frame), SMALL_TABLE (struct_size too small), BAD_UTF8 (a name that is
 * not UTF-8). Without a switch it is a valid plugin that fails to start. */
#include "fap_plugin.h"

static FapStatus create(const FapHost *host, FapStr config, FapInstance **out) {
    (void)config;
    (void)out;
    static const char message[] = "the device is unplugged";
    FapStr s = {(const uint8_t *)message, sizeof message - 1};
    host->set_error(host->host_data, s);
    return FAP_STATUS_IO;
}
static void destroy(FapInstance *instance) { (void)instance; }
static FapStatus stream_info(FapInstance *instance, FapStreamInfo *out) {
    (void)instance;
    (void)out;
    return FAP_STATUS_FAILED;
}
#ifndef NULL_SLOT
static FapStatus next_frame(FapInstance *instance, FapFrame *out) {
    (void)instance;
    (void)out;
    return FAP_STATUS_END;
}
#endif

static const FapPluginVTable TABLE = {
#ifdef ABI_V2
    .abi_major = 2,
    .abi_minor = 3,
#else
    .abi_major = FAP_ABI_MAJOR,
    .abi_minor = FAP_ABI_MINOR,
#endif
#ifdef SMALL_TABLE
    .struct_size = 24,
#else
    .struct_size = sizeof(FapPluginVTable),
#endif
    .id = "org.facekit.test.bad-table",
#ifdef BAD_UTF8
    .name = "bad \xff name",
#else
    .name = "Bad table",
#endif
    .version = "0.0.1",
    .create = create,
    .destroy = destroy,
    .stream_info = stream_info,
#ifndef NULL_SLOT
    .next_frame = next_frame,
#endif
};

FAP_PLUGIN_EXPORT const FapPluginVTable *fap_plugin_entry_v1(uint16_t major, uint16_t minor) {
    (void)major;
    (void)minor;
#ifdef REFUSE
    /* Refuses every host (no host is ABI 65535). */
    return major == 0xffff ? &TABLE : NULL;
#else
    return &TABLE;
#endif
}
