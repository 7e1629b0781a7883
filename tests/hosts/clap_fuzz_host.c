/* A hostile CLAP host for the tests: loads the plugin and sends it, block after block, whatever a host could
 * send (issue 31): MIDI messages with every status byte and data bytes above 127, running-status-like
 * fragments (a data byte as the status), SysEx of any length, floods of 10000 events in one block, note
 * events with keys, channels and velocities out of range, parameter changes with unknown ids and values at,
 * past and far past their ends, NaN and infinities; blocks of 1 to 4096 frames; a deactivation and
 * activation at another rate half-way. It checks every output sample (finite, within +-LOUD) and counts
 * the allocations of its processing thread (shared/tools/malloc_counter.c preloaded: mc_watch / mc_count).
 *
 *   clap_fuzz_host PLUGIN.clap SEED BLOCKS [SECONDS]
 *
 * Prints "blocks B events E nonfinite N over O allocations A peak P" (SECONDS > 0: runs that long, a soak). */
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include <sys/syscall.h>

#include "entry.h"
#include "plugin-factory.h"
#include "plugin.h"
#include "events.h"
#include "host.h"

#define MAX_EVENTS 10000
#define MAX_FRAMES 4096
/* a burst: louder than the instrument can be. The block limits its output to full scale (commands.G_CLIP),
 * and the room, linear, comes after it: at its highest level (hall, +12 dB: 1.4 times the dry signal) fed
 * with a limited full-scale signal it reached 4.2 in these runs (its early reflections add up to about 0.75
 * of the input, its eight lines more); a voice gone unstable would be far louder, or not finite */
#define LOUD 8.0f

static const void* get_extension(const clap_host_t* h, const char* id) { (void)h; (void)id; return NULL; }
static void request(const clap_host_t* h) { (void)h; }
static const clap_host_t host = {CLAP_VERSION_INIT, NULL, "sb-fuzz", "singingbowl", "", "1",
                                 get_extension, request, request, request};

typedef union {
    clap_event_header_t header;
    clap_event_midi_t midi;
    clap_event_midi_sysex_t sysex;
    clap_event_note_t note;
    clap_event_param_value_t param;
} any_event;

typedef struct { any_event ev[MAX_EVENTS]; uint32_t n; } event_list;
static uint32_t in_size(const clap_input_events_t* l) { return ((const event_list*)l->ctx)->n; }
static const clap_event_header_t* in_get(const clap_input_events_t* l, uint32_t i)
{ return &((const event_list*)l->ctx)->ev[i].header; }
static bool out_push(const clap_output_events_t* l, const clap_event_header_t* e) { (void)l; (void)e; return true; }

static uint64_t rng_state;
static uint32_t rnd(void)
{
    rng_state ^= rng_state << 13; rng_state ^= rng_state >> 7; rng_state ^= rng_state << 17;
    return (uint32_t)(rng_state >> 11);
}
static double rnd_unit(void) { return rnd() / 2097152.0 / 1024.0; } /* [0, 2) roughly: past the ends too */

static uint8_t sysex_buffer[4096];
static event_list list;

static double hostile_value(void)
{
    switch (rnd() % 10) {
        case 0: return NAN;
        case 1: return INFINITY;
        case 2: return -INFINITY;
        case 3: return 1e300;
        case 4: return -1e300;
        case 5: return 0.0;
        case 6: return -1.0 - rnd_unit() * 1000.0;
        case 7: return 1000.0 * rnd_unit();
        default: return (rnd_unit() - 0.5) * 500.0;
    }
}

static void header(any_event* e, uint32_t size, uint16_t type, uint32_t time)
{
    memset(e, 0, sizeof *e);
    e->header.size = size;
    e->header.time = time;
    e->header.space_id = CLAP_CORE_EVENT_SPACE_ID;
    e->header.type = type;
}

/* one hostile event at ``time`` */
static void add_event(uint32_t time, uint32_t n_params)
{
    any_event* e = &list.ev[list.n++];
    uint32_t kind = rnd() % 16;
    if (kind < 9) { /* MIDI: any status byte, data bytes to 255, fragments */
        header(e, sizeof e->midi, CLAP_EVENT_MIDI, time);
        e->midi.data[0] = (uint8_t)(kind < 5 ? 0x80 + rnd() % 0x80 : rnd() % 256);
        e->midi.data[1] = (uint8_t)(rnd() % (kind < 7 ? 128 : 256));
        e->midi.data[2] = (uint8_t)(rnd() % (kind < 7 ? 128 : 256));
    } else if (kind < 10) { /* SysEx, any length, any bytes */
        header(e, sizeof e->sysex, CLAP_EVENT_MIDI_SYSEX, time);
        uint32_t size = rnd() % sizeof sysex_buffer;
        for (uint32_t k = 0; k < size; ++k) sysex_buffer[k] = (uint8_t)rnd();
        if (size) sysex_buffer[0] = 0xF0;
        e->sysex.buffer = sysex_buffer;
        e->sysex.size = size;
    } else if (kind < 13) { /* note events, out of range too */
        static const uint16_t types[3] = {CLAP_EVENT_NOTE_ON, CLAP_EVENT_NOTE_OFF, CLAP_EVENT_NOTE_CHOKE};
        header(e, sizeof e->note, types[rnd() % 3], time);
        e->note.note_id = (int32_t)(rnd() % 4) - 1;
        e->note.port_index = (int16_t)(rnd() % 3) - 1;
        e->note.channel = (int16_t)(rnd() % 20) - 2;
        e->note.key = (int16_t)(rnd() % 140) - 6;
        e->note.velocity = rnd() % 8 ? rnd_unit() / 2.0 : hostile_value();
    } else { /* a parameter: known and unknown ids, values anywhere */
        header(e, sizeof e->param, CLAP_EVENT_PARAM_VALUE, time);
        e->param.param_id = rnd() % 8 ? rnd() % (n_params + 1) : rnd();
        e->param.note_id = -1;
        e->param.port_index = -1;
        e->param.channel = -1;
        e->param.key = -1;
        e->param.value = hostile_value();
    }
}

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

int main(int argc, char** argv)
{
    if (argc < 4) return 2;
    rng_state = 0x9E3779B97F4A7C15ull ^ (uint64_t)strtoull(argv[2], NULL, 10);
    long blocks = atol(argv[3]);
    double seconds = argc > 4 ? atof(argv[4]) : 0.0;
    void* so = dlopen(argv[1], RTLD_NOW);
    if (!so) { fprintf(stderr, "%s\n", dlerror()); return 2; }
    const clap_plugin_entry_t* entry = (const clap_plugin_entry_t*)dlsym(so, "clap_entry");
    if (!entry || !entry->init(argv[1])) return 3;
    const clap_plugin_factory_t* factory = (const clap_plugin_factory_t*)entry->get_factory(CLAP_PLUGIN_FACTORY_ID);
    const clap_plugin_descriptor_t* desc = factory->get_plugin_descriptor(factory, 0);
    const clap_plugin_t* plugin = factory->create_plugin(factory, &host, desc->id);
    if (!plugin || !plugin->init(plugin) || !plugin->activate(plugin, 48000.0, 1, MAX_FRAMES)) return 4;
    plugin->start_processing(plugin);
    void (*watch)(int) = (void (*)(int))dlsym(RTLD_DEFAULT, "mc_watch");
    long (*count)(void) = (long (*)(void))dlsym(RTLD_DEFAULT, "mc_count");
    static float left[MAX_FRAMES], right[MAX_FRAMES];
    float* channels[2] = {left, right};
    clap_audio_buffer_t out = {channels, NULL, 2, 0, 0};
    clap_input_events_t in = {&list, in_size, in_get};
    clap_output_events_t outs = {NULL, out_push};
    clap_process_t p;
    memset(&p, 0, sizeof p);
    p.steady_time = -1;
    p.audio_outputs = &out;
    p.audio_outputs_count = 1;
    p.in_events = &in;
    p.out_events = &outs;
    const uint32_t n_params = 16;
    long nonfinite = 0, over = 0, events = 0, done = 0;
    float peak = 0.0f;
    const double t0 = now();
    for (long block = 0; seconds > 0.0 ? now() - t0 < seconds : block < blocks; ++block, ++done) {
        if (block == 20 && watch) watch((int)syscall(SYS_gettid));
        if (block == blocks / 2 && seconds <= 0.0) {
            /* the host changes its rate: deactivated and activated again (not on the audio thread) */
            plugin->stop_processing(plugin);
            plugin->deactivate(plugin);
            if (!plugin->activate(plugin, 96000.0, 1, MAX_FRAMES)) return 5;
            plugin->start_processing(plugin);
        }
        uint32_t frames = rnd() % 8 ? 16 + rnd() % 1024 : 1 + rnd() % MAX_FRAMES;
        p.frames_count = frames;
        list.n = 0;
        uint32_t wanted = rnd() % 64 ? rnd() % 24 : MAX_EVENTS; /* now and then a flood */
        uint32_t time = 0;
        for (uint32_t k = 0; k < wanted; ++k) {
            if (rnd() % 4 == 0 && time + 1 < frames) time += rnd() % (frames - time);  /* sorted in time */
            add_event(time, n_params);
        }
        events += list.n;
        plugin->process(plugin, &p);
        for (uint32_t j = 0; j < frames; ++j) {
            for (int c = 0; c < 2; ++c) {
                float x = channels[c][j];
                if (!isfinite(x)) { ++nonfinite; continue; }
                x = fabsf(x);
                if (x > LOUD) ++over;
                if (x > peak) peak = x;
            }
        }
    }
    long allocations = count ? count() : -1;
    plugin->stop_processing(plugin);
    plugin->deactivate(plugin);
    plugin->destroy(plugin);
    entry->deinit();
    printf("blocks %ld events %ld nonfinite %ld over %ld allocations %ld peak %g\n", done, events, nonfinite, over,
           allocations, peak);
    return 0;
}
