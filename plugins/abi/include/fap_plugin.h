/*
 * fap_plugin.h: the C ABI of facekit content-source plugins, version 1.1 (1.1 added FAP_STATUS_MALFORMED).
 *
 * This header mirrors the Rust crate fap-plugin-abi (plugins/abi/src/lib.rs)
 * type for type; the _Static_asserts below mirror its const layout
 * assertions, and the host's tests compare every field's offset and size as
 * a C compiler sees them with Rust's. The rules (ownership, threading,
 * versioning, panics, configuration, unloading, discovery) are in
 * plugins/ABI.md; "§n" below refers to its sections.
 *
 * A plugin exports one function, fap_plugin_entry_v1, returning a static
 * FapPluginVTable. Build a C plugin with, for example:
 *     cc -std=c11 -Wall -Werror -shared -fPIC -I plugins/abi/include \
 *        -o libmy_source.so my_source.c
 */
#ifndef FAP_PLUGIN_H
#define FAP_PLUGIN_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define FAP_ABI_MAJOR 1
#define FAP_ABI_MINOR 1
#define FAP_ENTRY_SYMBOL "fap_plugin_entry_v1"
/* FAP 1 (viseme), FAP 2 (expression), low-level FAPs 3..68. */
#define FAP_COUNT 68

/* Every call's result (§4). Negative values are failures; before returning
 * one, the plugin reports a message with host->set_error. */
typedef int32_t FapStatus;
#define FAP_STATUS_OK 0             /* done; next_frame: a frame was written */
#define FAP_STATUS_END 1            /* next_frame: the stream is over */
#define FAP_STATUS_PENDING 2        /* next_frame: no frame yet, ask again */
#define FAP_STATUS_INVALID_CONFIG (-1)
#define FAP_STATUS_IO (-2)
#define FAP_STATUS_FAILED (-3)
#define FAP_STATUS_PANICKED (-4)    /* instance poisoned; every later call fails */
#define FAP_STATUS_UNSUPPORTED (-5) /* e.g. seeking a live stream */
#define FAP_STATUS_MALFORMED (-6)   /* the input is malformed; the message says where (ABI 1.1) */

/* Borrowed UTF-8, NOT NUL-terminated; ptr may be NULL when len is 0. */
typedef struct FapStr {
    const uint8_t *ptr;
    size_t len;
} FapStr;

/* FAP 1: select1 * blend/63 + select2 * (1 - blend/63). */
typedef struct FapViseme {
    uint8_t select1; /* 0..14 */
    uint8_t select2; /* 0..14 */
    uint8_t blend;   /* 0..63 */
    uint8_t def;     /* 0 or 1 */
} FapViseme;

/* FAP 2: two expressions at intensity/63 each. */
typedef struct FapExpression {
    uint8_t select1;    /* 0..6 */
    uint8_t intensity1; /* 0..63 */
    uint8_t select2;    /* 0..6 */
    uint8_t intensity2; /* 0..63 */
    uint8_t init_face;  /* 0 or 1 */
    uint8_t def;        /* 0 or 1 */
    uint8_t _reserved[2];
} FapExpression;

/* One frame, written by the plugin into host memory (§1). */
typedef struct FapFrame {
    int64_t time_us;          /* presentation time; never decreasing between seeks */
    uint64_t mask[2];         /* bit n-1 (mask[0] bit 0 first) = FAP n present */
    float values[FAP_COUNT];  /* values[n-1] = low-level FAP n (3..68) in FAPU; finite */
    FapViseme viseme;         /* FAP 1, when mask bit 0 is set */
    FapExpression expression; /* FAP 2, when mask bit 1 is set */
    uint32_t _reserved;       /* zero; explicit tail padding */
} FapFrame;

typedef struct FapStreamInfo {
    uint32_t fps_num; /* frame rate fps_num / fps_den, both non-zero */
    uint32_t fps_den;
    int64_t duration_us; /* -1 when unknown */
} FapStreamInfo;

#define FAP_AUDIO_NONE 0u
#define FAP_AUDIO_WAV_PATH 1u
#define FAP_AUDIO_PCM_S16 2u

/* Sound for an instance. wav_path and pcm point to plugin memory that stays
 * valid until the next call on the same instance; the host copies (§1). */
typedef struct FapAudio {
    uint32_t kind;        /* FAP_AUDIO_* */
    uint32_t sample_rate; /* PCM only */
    uint16_t channels;    /* PCM only, interleaved */
    uint16_t _reserved0;
    uint32_t _reserved1;
    FapStr wav_path;      /* WAV_PATH only, UTF-8 */
    const int16_t *pcm;   /* PCM only: pcm_len samples, all channels counted */
    size_t pcm_len;
} FapAudio;

/* Opaque, plugin-owned from create to destroy. */
typedef struct FapInstance FapInstance;

#define FAP_LOG_ERROR 1u
#define FAP_LOG_WARN 2u
#define FAP_LOG_INFO 3u
#define FAP_LOG_DEBUG 4u

/* Host services for one instance: host-owned, valid from the start of create
 * until destroy of that instance returns, so a plugin may keep the pointer.
 * Hosts of ABI 1.x always fill both function slots. */
typedef struct FapHost {
    uint16_t abi_major;
    uint16_t abi_minor;
    uint32_t struct_size; /* read no field beyond it */
    void *host_data;
    /* Thread-safe: any thread, any time while the FapHost is valid. */
    void (*log)(void *host_data, uint32_t level, FapStr message);
    /* Only on the thread of a call in progress on this instance (or create):
     * the message of the failure about to be returned. Copied by the host. */
    void (*set_error)(void *host_data, FapStr message);
} FapHost;

/* The plugin's static, immutable table (§3). All strings are NUL-terminated
 * UTF-8 with static lifetime. The host checks that create, destroy,
 * stream_info and next_frame are non-NULL; seek and audio may be NULL. */
typedef struct FapPluginVTable {
    uint16_t abi_major;   /* FAP_ABI_MAJOR */
    uint16_t abi_minor;   /* FAP_ABI_MINOR the plugin was built with */
    uint32_t struct_size; /* sizeof(FapPluginVTable) */
    const char *id;       /* unique, reverse-DNS style, not empty */
    const char *name;
    const char *version;
    const char *description;   /* may be NULL */
    const char *config_schema; /* JSON Schema, may be NULL */

    /* Any thread, concurrently with anything. config_json is well-formed
     * JSON (checked by the host), borrowed for the call. On OK writes *out;
     * on failure writes nothing and calls host->set_error. */
    FapStatus (*create)(const FapHost *host, FapStr config_json, FapInstance **out);
    /* Exactly once per instance, also after failures. */
    void (*destroy)(FapInstance *instance);
    /* The instance functions below: one call at a time per instance,
     * possibly from different threads (§2). */
    /* Called once, right after create. */
    FapStatus (*stream_info)(FapInstance *instance, FapStreamInfo *out);
    /* OK (frame written), END or PENDING (nothing written). *out is zeroed
     * by the host before each call. */
    FapStatus (*next_frame)(FapInstance *instance, FapFrame *out);
    /* Optional: next frame is the first at or after time_us; may return
     * FAP_STATUS_UNSUPPORTED. */
    FapStatus (*seek)(FapInstance *instance, int64_t time_us);
    /* Optional: *out is FAP_AUDIO_NONE on entry. */
    FapStatus (*audio)(FapInstance *instance, FapAudio *out);
    /* ABI 1.x, x > 0: new optional slots are appended here. */
} FapPluginVTable;

/* The one exported symbol. May return NULL to refuse the host. */
typedef const FapPluginVTable *(*FapEntryFn)(uint16_t host_abi_major, uint16_t host_abi_minor);

#if defined(_WIN32)
#define FAP_PLUGIN_EXPORT __declspec(dllexport)
#else
#define FAP_PLUGIN_EXPORT __attribute__((visibility("default")))
#endif

/* Mirrors of the Rust crate's const assertions. P is the pointer size. */
#ifdef __cplusplus
#define FAP_STATIC_ASSERT_ static_assert
#else
#define FAP_STATIC_ASSERT_ _Static_assert
#endif
#define FAP_P_ sizeof(void *)
FAP_STATIC_ASSERT_(sizeof(size_t) == FAP_P_, "size_t is pointer-sized");
FAP_STATIC_ASSERT_(sizeof(FapStatus) == 4, "FapStatus");
FAP_STATIC_ASSERT_(sizeof(FapStr) == 2 * FAP_P_, "FapStr");
FAP_STATIC_ASSERT_(sizeof(FapViseme) == 4, "FapViseme");
FAP_STATIC_ASSERT_(sizeof(FapExpression) == 8, "FapExpression");
FAP_STATIC_ASSERT_(sizeof(FapFrame) == 312, "FapFrame");
FAP_STATIC_ASSERT_(offsetof(FapFrame, mask) == 8, "FapFrame.mask");
FAP_STATIC_ASSERT_(offsetof(FapFrame, values) == 24, "FapFrame.values");
FAP_STATIC_ASSERT_(offsetof(FapFrame, viseme) == 296, "FapFrame.viseme");
FAP_STATIC_ASSERT_(offsetof(FapFrame, expression) == 300, "FapFrame.expression");
FAP_STATIC_ASSERT_(offsetof(FapFrame, _reserved) == 308, "FapFrame._reserved");
FAP_STATIC_ASSERT_(sizeof(FapStreamInfo) == 16, "FapStreamInfo");
FAP_STATIC_ASSERT_(offsetof(FapStreamInfo, duration_us) == 8, "FapStreamInfo.duration_us");
FAP_STATIC_ASSERT_(sizeof(FapAudio) == 16 + 4 * FAP_P_, "FapAudio");
FAP_STATIC_ASSERT_(offsetof(FapAudio, wav_path) == 16, "FapAudio.wav_path");
FAP_STATIC_ASSERT_(offsetof(FapAudio, pcm) == 16 + 2 * FAP_P_, "FapAudio.pcm");
FAP_STATIC_ASSERT_(offsetof(FapAudio, pcm_len) == 16 + 3 * FAP_P_, "FapAudio.pcm_len");
FAP_STATIC_ASSERT_(sizeof(FapHost) == 8 + 3 * FAP_P_, "FapHost");
FAP_STATIC_ASSERT_(offsetof(FapHost, set_error) == 8 + 2 * FAP_P_, "FapHost.set_error");
FAP_STATIC_ASSERT_(sizeof(FapPluginVTable) == 8 + 11 * FAP_P_, "FapPluginVTable");
FAP_STATIC_ASSERT_(offsetof(FapPluginVTable, id) == 8, "FapPluginVTable.id");
FAP_STATIC_ASSERT_(offsetof(FapPluginVTable, create) == 8 + 5 * FAP_P_, "FapPluginVTable.create");
FAP_STATIC_ASSERT_(offsetof(FapPluginVTable, audio) == 8 + 10 * FAP_P_, "FapPluginVTable.audio");

#ifdef __cplusplus
}
#endif

#endif /* FAP_PLUGIN_H */
