/*
 * An example content-source plugin written in C: a face that nods, smiles
 * more and more, and runs through the visemes, for two seconds at 25 fps.
 *
 * It uses only plugins/abi/include/fap_plugin.h and the C library. Build:
 *     cc -std=c11 -Wall -Werror -shared -fPIC -I plugins/abi/include \
 *        -o libexample_c_plugin.so examples/c-plugin/nod.c -lm
 * and run it with facekit as the source `example-c-plugin` (with the
 * library's directory on FACEKIT_PLUGIN_PATH) or by its path.
 *
 * The rules it follows (ownership, threading, errors) are in plugins/ABI.md.
 * It takes no options, so its configuration must be the empty object {};
 * a C plugin with options would parse the JSON with a library such as cJSON.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fap_plugin.h"

#define FPS 25
#define FRAMES 50
#define FAP_HEAD_PITCH 48
/* 0.1 rad in AU (1e-5 rad). */
#define NOD_AMPLITUDE 10000.0
#define EXPRESSION_JOY 1
/* M_PI is POSIX, not C11. */
#define TAU 6.283185307179586

typedef struct Nod {
    const FapHost *host; /* valid until destroy returns (ABI.md §1) */
    int64_t next;
} Nod;

static FapStr str_of(const char *s) {
    FapStr out = {(const uint8_t *)s, strlen(s)};
    return out;
}

static void set_mask(FapFrame *frame, int fap) {
    frame->mask[(fap - 1) / 64] |= (uint64_t)1 << ((fap - 1) % 64);
}

/* The configuration is well-formed JSON (the host checks); accept only an
 * empty object. */
static int is_empty_object(FapStr config) {
    size_t i = 0;
    int seen_open = 0, seen_close = 0;
    for (; i < config.len; i++) {
        char c = (char)config.ptr[i];
        if (c == ' ' || c == '\t' || c == '\n' || c == '\r') continue;
        if (c == '{' && !seen_open) { seen_open = 1; continue; }
        if (c == '}' && seen_open && !seen_close) { seen_close = 1; continue; }
        return 0;
    }
    return seen_open && seen_close;
}

static FapStatus nod_create(const FapHost *host, FapStr config, FapInstance **out) {
    if (!is_empty_object(config)) {
        host->set_error(host->host_data,
                        str_of("this plugin takes no options: the configuration must be {}"));
        return FAP_STATUS_INVALID_CONFIG;
    }
    Nod *nod = malloc(sizeof *nod);
    if (nod == NULL) {
        host->set_error(host->host_data, str_of("out of memory"));
        return FAP_STATUS_FAILED;
    }
    nod->host = host;
    nod->next = 0;
    host->log(host->host_data, FAP_LOG_DEBUG, str_of("nod: created"));
    *out = (FapInstance *)nod;
    return FAP_STATUS_OK;
}

static void nod_destroy(FapInstance *instance) {
    free(instance);
}

static FapStatus nod_stream_info(FapInstance *instance, FapStreamInfo *out) {
    (void)instance;
    out->fps_num = FPS;
    out->fps_den = 1;
    out->duration_us = (int64_t)FRAMES * 1000000 / FPS;
    return FAP_STATUS_OK;
}

static FapStatus nod_next_frame(FapInstance *instance, FapFrame *out) {
    Nod *nod = (Nod *)instance;
    if (nod->next >= FRAMES) return FAP_STATUS_END;
    int64_t n = nod->next++;
    double t = (double)n / FPS;
    /* *out was zeroed by the host. */
    out->time_us = n * 1000000 / FPS;
    /* One nod a second. */
    out->values[FAP_HEAD_PITCH - 1] = (float)(NOD_AMPLITUDE * sin(TAU * t));
    set_mask(out, FAP_HEAD_PITCH);
    /* Joy from 0 to full over the stream. */
    out->expression.select1 = EXPRESSION_JOY;
    out->expression.intensity1 = (uint8_t)(63 * n / (FRAMES - 1));
    set_mask(out, 2);
    /* Visemes 1..14, five frames each, blended fully. */
    out->viseme.select1 = (uint8_t)(1 + (n / 5) % 14);
    out->viseme.blend = 63;
    set_mask(out, 1);
    return FAP_STATUS_OK;
}

static FapStatus nod_seek(FapInstance *instance, int64_t time_us) {
    Nod *nod = (Nod *)instance;
    if (time_us < 0) time_us = 0;
    /* The first frame at or after time_us. */
    int64_t n = (time_us * FPS + 999999) / 1000000;
    nod->next = n > FRAMES ? FRAMES : n;
    return FAP_STATUS_OK;
}

static const FapPluginVTable NOD_TABLE = {
    .abi_major = FAP_ABI_MAJOR,
    .abi_minor = FAP_ABI_MINOR,
    .struct_size = sizeof(FapPluginVTable),
    .id = "org.facekit.example.c-nod",
    .name = "Nod and smile (C example)",
    .version = "0.1.0",
    .description = "Nods, smiles more and more and runs through the visemes; an example of a plugin written in C",
    .config_schema = "{\"type\": \"object\", \"additionalProperties\": false}",
    .create = nod_create,
    .destroy = nod_destroy,
    .stream_info = nod_stream_info,
    .next_frame = nod_next_frame,
    .seek = nod_seek,
    .audio = NULL, /* no sound */
};

FAP_PLUGIN_EXPORT const FapPluginVTable *fap_plugin_entry_v1(uint16_t host_abi_major,
                                                             uint16_t host_abi_minor) {
    (void)host_abi_major;
    (void)host_abi_minor;
    return &NOD_TABLE;
}
