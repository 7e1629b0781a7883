/* A minimal CLAP host for the tests: loads the plugin, plays notes, controllers and the pitch wheel
 * for a few thousand blocks, and counts the allocations its processing thread makes (with
 * shared/tools/malloc_counter.c preloaded: mc_watch / mc_count). Prints "allocations N peak P".
 * With a second argument it allocates once itself after the watch starts (the counter's own check). */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <sys/syscall.h>

#include "entry.h"
#include "plugin-factory.h"
#include "plugin.h"
#include "events.h"
#include "host.h"

static const void* get_extension(const clap_host_t* h, const char* id) { (void)h; (void)id; return NULL; }
static void request(const clap_host_t* h) { (void)h; }
static const clap_host_t host = {CLAP_VERSION_INIT, NULL, "sb-test", "singingbowl", "", "1",
                                 get_extension, request, request, request};

typedef struct { clap_event_midi_t ev[8]; uint32_t n; } event_list;
static uint32_t in_size(const clap_input_events_t* l) { return ((const event_list*)l->ctx)->n; }
static const clap_event_header_t* in_get(const clap_input_events_t* l, uint32_t i)
{ return &((const event_list*)l->ctx)->ev[i].header; }
static bool out_push(const clap_output_events_t* l, const clap_event_header_t* e) { (void)l; (void)e; return true; }

static void midi(event_list* list, uint32_t time, unsigned char a, unsigned char b, unsigned char c)
{
    clap_event_midi_t* e = &list->ev[list->n++];
    memset(e, 0, sizeof *e);
    e->header.size = sizeof *e;
    e->header.time = time;
    e->header.space_id = CLAP_CORE_EVENT_SPACE_ID;
    e->header.type = CLAP_EVENT_MIDI;
    e->data[0] = a; e->data[1] = b; e->data[2] = c;
}

int main(int argc, char** argv)
{
    if (argc < 2) return 2;
    void* so = dlopen(argv[1], RTLD_NOW);
    if (!so) { fprintf(stderr, "%s\n", dlerror()); return 2; }
    const clap_plugin_entry_t* entry = (const clap_plugin_entry_t*)dlsym(so, "clap_entry");
    if (!entry || !entry->init(argv[1])) return 3;
    const clap_plugin_factory_t* factory = (const clap_plugin_factory_t*)entry->get_factory(CLAP_PLUGIN_FACTORY_ID);
    const clap_plugin_descriptor_t* desc = factory->get_plugin_descriptor(factory, 0);
    const clap_plugin_t* plugin = factory->create_plugin(factory, &host, desc->id);
    if (!plugin || !plugin->init(plugin) || !plugin->activate(plugin, 48000.0, 1, 512)) return 4;
    plugin->start_processing(plugin);
    void (*watch)(int) = (void (*)(int))dlsym(RTLD_DEFAULT, "mc_watch");
    long (*count)(void) = (long (*)(void))dlsym(RTLD_DEFAULT, "mc_count");
    float left[512], right[512];
    float* channels[2] = {left, right};
    clap_audio_buffer_t out = {channels, NULL, 2, 0, 0};
    event_list list;
    clap_input_events_t in = {&list, in_size, in_get};
    clap_output_events_t outs = {NULL, out_push};
    clap_process_t p;
    memset(&p, 0, sizeof p);
    p.steady_time = -1;
    p.audio_outputs = &out;
    p.audio_outputs_count = 1;
    p.in_events = &in;
    p.out_events = &outs;
    float peak = 0.0f;
    for (int block = 0; block < 3000; ++block) {
        if (block == 20 && watch) {
            watch((int)syscall(SYS_gettid));  /* after the first blocks */
            if (argc > 2) { void* volatile q = malloc((size_t)(16 + argc)); free(q); }  /* --check: counted */
        }
        list.n = 0;
        p.frames_count = 64 + (block % 3) * 100;  /* block sizes change between calls */
        if (block % 97 == 0) midi(&list, 3, 0x90, (unsigned char)(45 + block % 30), block % 2 ? 100 : 30);
        if (block % 131 == 0) midi(&list, 10, 0x80, (unsigned char)(45 + (block / 2) % 30), 0);
        if (block % 23 == 0) midi(&list, 20, 0xB0, 1, (unsigned char)(block % 128));
        if (block % 29 == 0) midi(&list, 30, 0xE0, 0, (unsigned char)(block % 128));
        if (block % 400 == 0) midi(&list, 40, 0xB0, 4, block % 800 ? 100 : 0);
        plugin->process(plugin, &p);
        for (uint32_t j = 0; j < p.frames_count; ++j) {
            float x = left[j] < 0 ? -left[j] : left[j];
            if (x > peak) peak = x;
        }
    }
    long allocations = count ? count() : -1;
    plugin->stop_processing(plugin);
    plugin->deactivate(plugin);
    plugin->destroy(plugin);
    entry->deinit();
    printf("allocations %ld peak %g\n", allocations, peak);
    return 0;
}
