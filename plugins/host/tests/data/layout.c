/* Prints the layout of every ABI type as the C compiler sees it, one line
 * per type and field: "Type field offset size" ("Type - 0 size" for the
 * whole type). The host's tests compare it with fap_plugin_abi::LAYOUT. */
#include <stdio.h>

#include "fap_plugin.h"

#define TYPE(T) printf("%s - 0 %zu\n", #T, sizeof(T))
#define FIELD(T, f) printf("%s %s %zu %zu\n", #T, #f, offsetof(T, f), sizeof(((T *)0)->f))

int main(void) {
    TYPE(FapStr);
    FIELD(FapStr, ptr);
    FIELD(FapStr, len);
    TYPE(FapViseme);
    FIELD(FapViseme, select1);
    FIELD(FapViseme, select2);
    FIELD(FapViseme, blend);
    FIELD(FapViseme, def);
    TYPE(FapExpression);
    FIELD(FapExpression, select1);
    FIELD(FapExpression, intensity1);
    FIELD(FapExpression, select2);
    FIELD(FapExpression, intensity2);
    FIELD(FapExpression, init_face);
    FIELD(FapExpression, def);
    FIELD(FapExpression, _reserved);
    TYPE(FapFrame);
    FIELD(FapFrame, time_us);
    FIELD(FapFrame, mask);
    FIELD(FapFrame, values);
    FIELD(FapFrame, viseme);
    FIELD(FapFrame, expression);
    FIELD(FapFrame, _reserved);
    TYPE(FapStreamInfo);
    FIELD(FapStreamInfo, fps_num);
    FIELD(FapStreamInfo, fps_den);
    FIELD(FapStreamInfo, duration_us);
    TYPE(FapAudio);
    FIELD(FapAudio, kind);
    FIELD(FapAudio, sample_rate);
    FIELD(FapAudio, channels);
    FIELD(FapAudio, _reserved0);
    FIELD(FapAudio, _reserved1);
    FIELD(FapAudio, wav_path);
    FIELD(FapAudio, pcm);
    FIELD(FapAudio, pcm_len);
    TYPE(FapHost);
    FIELD(FapHost, abi_major);
    FIELD(FapHost, abi_minor);
    FIELD(FapHost, struct_size);
    FIELD(FapHost, host_data);
    FIELD(FapHost, log);
    FIELD(FapHost, set_error);
    TYPE(FapPluginVTable);
    FIELD(FapPluginVTable, abi_major);
    FIELD(FapPluginVTable, abi_minor);
    FIELD(FapPluginVTable, struct_size);
    FIELD(FapPluginVTable, id);
    FIELD(FapPluginVTable, name);
    FIELD(FapPluginVTable, version);
    FIELD(FapPluginVTable, description);
    FIELD(FapPluginVTable, config_schema);
    FIELD(FapPluginVTable, create);
    FIELD(FapPluginVTable, destroy);
    FIELD(FapPluginVTable, stream_info);
    FIELD(FapPluginVTable, next_frame);
    FIELD(FapPluginVTable, seek);
    FIELD(FapPluginVTable, audio);
    printf("FAP_ABI %d %d %s %d\n", FAP_ABI_MAJOR, FAP_ABI_MINOR, FAP_ENTRY_SYMBOL, FAP_COUNT);
    printf("FAP_STATUS %d %d %d %d %d %d %d %d %d\n", FAP_STATUS_OK, FAP_STATUS_END, FAP_STATUS_PENDING,
           FAP_STATUS_INVALID_CONFIG, FAP_STATUS_IO, FAP_STATUS_FAILED, FAP_STATUS_PANICKED,
           FAP_STATUS_UNSUPPORTED, FAP_STATUS_MALFORMED);
    printf("FAP_CONSTS %u %u %u %u %u %u %u\n", FAP_AUDIO_NONE, FAP_AUDIO_WAV_PATH, FAP_AUDIO_PCM_S16,
           FAP_LOG_ERROR, FAP_LOG_WARN, FAP_LOG_INFO, FAP_LOG_DEBUG);
    return 0;
}
