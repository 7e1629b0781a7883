/* A CLAP host that plays a clip and writes the audio, for Linux and for Windows (MinGW-w64; run under Wine):
 * the Windows plugin's sound against the Linux plugin's (issue 33).
 *
 *   clap_play_host PLUGIN.clap RATE FRAMES CLIP OUT [INSTANCES]
 *
 * Loads the plugin (dlopen, or LoadLibrary on Windows), makes INSTANCES instances (default 1) activated at
 * RATE Hz, and plays FRAMES frames of the clip (lines "frame byte0 byte1 [byte2]", sorted; frames at 48 kHz,
 * scaled to RATE and rounded) into each in blocks of 256, instance k with the clip's notes k semitones up.
 * Writes OUT.k (k = 0 ..): interleaved float32 stereo. Prints "frames F instances N peak P". */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
static void* open_library(const char* path) { return (void*)LoadLibraryA(path); }
static void* symbol(void* lib, const char* name) { return (void*)GetProcAddress((HMODULE)lib, name); }
#else
#include <dlfcn.h>
static void* open_library(const char* path) { return dlopen(path, RTLD_NOW); }
static void* symbol(void* lib, const char* name) { return dlsym(lib, name); }
#endif

#include "entry.h"
#include "plugin-factory.h"
#include "plugin.h"
#include "events.h"
#include "host.h"

#define BLOCK 256
#define MAX_INSTANCES 4
#define MAX_CLIP 4096

static const void* get_extension(const clap_host_t* h, const char* id) { (void)h; (void)id; return NULL; }
static void request(const clap_host_t* h) { (void)h; }
static const clap_host_t host = {CLAP_VERSION_INIT, NULL, "sb-play-host", "singingbowl", "", "1",
                                 get_extension, request, request, request};

typedef struct { clap_event_midi_t ev[64]; uint32_t n; } event_list;
static uint32_t in_size(const clap_input_events_t* l) { return ((const event_list*)l->ctx)->n; }
static const clap_event_header_t* in_get(const clap_input_events_t* l, uint32_t i)
{ return &((const event_list*)l->ctx)->ev[i].header; }
static bool out_push(const clap_output_events_t* l, const clap_event_header_t* e) { (void)l; (void)e; return true; }

typedef struct { long frame; uint8_t b[3]; } clip_event;
static clip_event clip[MAX_CLIP];
static int n_clip;

int main(int argc, char** argv)
{
    if (argc < 6) { fprintf(stderr, "usage: clap_play_host PLUGIN RATE FRAMES CLIP OUT [INSTANCES]\n"); return 2; }
    const double rate = atof(argv[2]);
    const long frames = atol(argv[3]);
    const int instances = argc > 6 ? atoi(argv[6]) : 1;
    if (instances < 1 || instances > MAX_INSTANCES) return 2;
    FILE* f = fopen(argv[4], "r");
    if (!f) { fprintf(stderr, "cannot read %s\n", argv[4]); return 2; }
    char line[128];
    while (fgets(line, sizeof line, f) && n_clip < MAX_CLIP) {
        long at;
        unsigned b0 = 0, b1 = 0, b2 = 0;
        if (sscanf(line, "%ld %u %u %u", &at, &b0, &b1, &b2) < 2) continue;
        clip[n_clip].frame = (long)floor(at * rate / 48000.0 + 0.5);
        clip[n_clip].b[0] = (uint8_t)b0;
        clip[n_clip].b[1] = (uint8_t)b1;
        clip[n_clip].b[2] = (uint8_t)b2;
        ++n_clip;
    }
    fclose(f);
    void* lib = open_library(argv[1]);
    if (!lib) { fprintf(stderr, "cannot load %s\n", argv[1]); return 3; }
    const clap_plugin_entry_t* entry = (const clap_plugin_entry_t*)symbol(lib, "clap_entry");
    if (!entry || !entry->init(argv[1])) return 3;
    const clap_plugin_factory_t* factory = (const clap_plugin_factory_t*)entry->get_factory(CLAP_PLUGIN_FACTORY_ID);
    const char* id = factory->get_plugin_descriptor(factory, 0)->id;
    const clap_plugin_t* plugins[MAX_INSTANCES];
    FILE* outs[MAX_INSTANCES];
    for (int k = 0; k < instances; ++k) {
        plugins[k] = factory->create_plugin(factory, &host, id);
        if (!plugins[k] || !plugins[k]->init(plugins[k]) || !plugins[k]->activate(plugins[k], rate, 1, BLOCK)) return 4;
        plugins[k]->start_processing(plugins[k]);
        char name[1024];
        snprintf(name, sizeof name, "%s.%d", argv[5], k);
        outs[k] = fopen(name, "wb");
        if (!outs[k]) return 5;
    }
    static float left[BLOCK], right[BLOCK], frame[2 * BLOCK];
    float* channels[2] = {left, right};
    clap_audio_buffer_t out = {channels, NULL, 2, 0, 0};
    event_list list;
    clap_input_events_t in = {&list, in_size, in_get};
    clap_output_events_t no_out = {NULL, out_push};
    clap_process_t p;
    memset(&p, 0, sizeof p);
    p.steady_time = -1;
    p.audio_outputs = &out;
    p.audio_outputs_count = 1;
    p.in_events = &in;
    p.out_events = &no_out;
    float peak = 0.0f;
    for (int k = 0; k < instances; ++k) {
        int next = 0;
        for (long start = 0; start < frames; start += BLOCK) {
            const uint32_t n = frames - start < BLOCK ? (uint32_t)(frames - start) : BLOCK;
            list.n = 0;
            while (next < n_clip && clip[next].frame < start + (long)n && list.n < 64) {
                clap_event_midi_t* e = &list.ev[list.n++];
                memset(e, 0, sizeof *e);
                e->header.size = sizeof *e;
                e->header.time = (uint32_t)(clip[next].frame - start);
                e->header.space_id = CLAP_CORE_EVENT_SPACE_ID;
                e->header.type = CLAP_EVENT_MIDI;
                memcpy(e->data, clip[next].b, 3);
                const uint8_t status = e->data[0] & 0xF0;
                if ((status == 0x80 || status == 0x90) && e->data[1] + k < 128) e->data[1] = (uint8_t)(e->data[1] + k);
                ++next;
            }
            p.frames_count = n;
            plugins[k]->process(plugins[k], &p);
            for (uint32_t j = 0; j < n; ++j) {
                frame[2 * j] = left[j];
                frame[2 * j + 1] = right[j];
                if (fabsf(left[j]) > peak) peak = fabsf(left[j]);
                if (fabsf(right[j]) > peak) peak = fabsf(right[j]);
            }
            fwrite(frame, sizeof(float), 2 * n, outs[k]);
        }
    }
    for (int k = 0; k < instances; ++k) {
        fclose(outs[k]);
        plugins[k]->stop_processing(plugins[k]);
        plugins[k]->deactivate(plugins[k]);
        plugins[k]->destroy(plugins[k]);
    }
    entry->deinit();
    printf("frames %ld instances %d peak %g\n", frames, instances, peak);
    return 0;
}
