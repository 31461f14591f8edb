/* A plugin that breaks the ABI mid-stream in the way its configuration
 * names: {"fault": "nan"|"viseme"|"backwards"|"mask"|"status"|"fail"|"fps"}.
 * Frame 0 is always good; the fault comes at frame 1. The host must turn
 * each into an error naming the plugin. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fap_plugin.h"

typedef struct Faulty {
    const FapHost *host;
    char fault[16];
    int64_t next;
} Faulty;

static FapStr str_of(const char *s) {
    FapStr out = {(const uint8_t *)s, strlen(s)};
    return out;
}

static FapStatus create(const FapHost *host, FapStr config, FapInstance **out) {
    static const char key[] = "\"fault\": \"";
    Faulty *f = calloc(1, sizeof *f);
    if (f == NULL) return FAP_STATUS_FAILED;
    f->host = host;
    for (size_t i = 0; i + sizeof key - 1 < config.len; i++) {
        if (memcmp(config.ptr + i, key, sizeof key - 1) == 0) {
            size_t start = i + sizeof key - 1, n = 0;
            while (start + n < config.len && config.ptr[start + n] != '"' && n < sizeof f->fault - 1) n++;
            memcpy(f->fault, config.ptr + start, n);
            break;
        }
    }
    *out = (FapInstance *)f;
    return FAP_STATUS_OK;
}

/* Logs each destruction, so the tests can count them (the host is valid
 * until destroy returns). */
static void destroy(FapInstance *instance) {
    Faulty *f = (Faulty *)instance;
    f->host->log(f->host->host_data, FAP_LOG_INFO, str_of("destroyed"));
    free(f);
}

static int is(const Faulty *f, const char *fault) { return strcmp(f->fault, fault) == 0; }

static FapStatus stream_info(FapInstance *instance, FapStreamInfo *out) {
    Faulty *f = (Faulty *)instance;
    out->fps_num = 25;
    out->fps_den = is(f, "fps") ? 0 : 1;
    out->duration_us = -1;
    return FAP_STATUS_OK;
}

static FapStatus next_frame(FapInstance *instance, FapFrame *out) {
    Faulty *f = (Faulty *)instance;
    int64_t n = f->next++;
    out->time_us = n * 40000;
    out->values[2] = 100.0f;
    out->mask[0] = 1u << 2; /* FAP 3 */
    if (n == 0) return FAP_STATUS_OK;
    if (is(f, "nan")) out->values[2] = nanf("");
    if (is(f, "viseme")) {
        out->mask[0] |= 1u;
        out->viseme.select1 = 20;
    }
    if (is(f, "backwards")) out->time_us = -40000;
    if (is(f, "mask")) out->mask[1] = (uint64_t)1 << 40; /* FAP 105 */
    if (is(f, "status")) return 42;
    if (is(f, "fail")) {
        f->host->set_error(f->host->host_data, str_of("the input ended mid-frame"));
        return FAP_STATUS_FAILED;
    }
    return FAP_STATUS_OK;
}

static const FapPluginVTable TABLE = {
    .abi_major = FAP_ABI_MAJOR,
    .abi_minor = FAP_ABI_MINOR,
    .struct_size = sizeof(FapPluginVTable),
    .id = "org.facekit.test.faulty",
    .name = "Faulty",
    .version = "0.0.1",
    .create = create,
    .destroy = destroy,
    .stream_info = stream_info,
    .next_frame = next_frame,
};

FAP_PLUGIN_EXPORT const FapPluginVTable *fap_plugin_entry_v1(uint16_t major, uint16_t minor) {
    (void)major;
    (void)minor;
    return &TABLE;
}
