/* A hostile CLAP host for the tests: loads the plugin and sends it, block after block, whatever a host could
 * send (issue 31): MIDI messages with every status byte and data bytes above 127, running-status-like
 * fragments (a data byte as the status), SysEx of any length, floods of 10000 events in one block, note
 * events with keys, channels and velocities out of range, parameter changes with unknown ids and values at,
 * past and far past their ends, NaN and infinities; blocks of 1 to 8192 frames; deactivation and
 * activation cycles at other rates (in and out of the 8-384 kHz the plugin serves); states restored from
 * garbage, from nothing, from a truncated or edited state and from "another version's" (unknown keys,
 * missing keys, a program past the list, values as text that is no number), between blocks and while
 * deactivated. It checks every output sample (finite, within +-LOUD), that every parameter the host reads
 * back is finite and within its range, and counts the allocations of its processing thread
 * (shared/tools/malloc_counter.c preloaded: mc_watch / mc_count).
 *
 * Then, as a host that recovers: the state saved before the fuzz restored, at 48 kHz, notes held with the
 * pedal down ("held": their RMS), let go by an all-notes-off and the pedal up (CC 123, CC 64 on every
 * channel) and, after a restart, by their own note-offs and the pedal up: the largest difference of the
 * next 3 s of the two ("stuck": 0 when an all-notes-off lets every note go as its note-off does); then an
 * all-sound-off (CC 120): the peak of [0.5, 1) s after it ("silence"). With CLIP and OUT: the plugin deactivated and activated at
 * 48 kHz, the clip (lines "frame byte0 byte1 [byte2]", sorted) played in blocks of 256 frames and written to
 * OUT as interleaved float32, for the caller to compare with render --midi.
 *
 *   clap_fuzz_host PLUGIN.clap SEED BLOCKS [SECONDS [CLIP OUT FRAMES]]
 *
 * Prints "blocks B events E nonfinite N over O allocations A peak P states S badparams Q held H
 * stuck D silence S" (SECONDS > 0: the fuzz runs that long, a soak, with a line "t T rss KB cpu C speed X" every
 * 10 s: resident memory, the process's CPU time per wall second, and the frames processed per CPU second
 * in seconds of audio at 48 kHz). */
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
#include "stream.h"
#include "ext/params.h"
#include "ext/state.h"
#include <sys/resource.h>

#define MAX_EVENTS 10000
#define MAX_FRAMES 8192
#define AFTER (563 * 256) /* frames compared after the notes are let go: 3 s at 48 kHz */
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

/* a state stream: the bytes of ``data`` handed out in chunks of random size; ``fail_at`` >= 0: a read error
 * there */
typedef struct { const uint8_t* data; int64_t size, pos, fail_at; } istream_ctx;
static int64_t in_read(const clap_istream_t* s, void* buffer, uint64_t size)
{
    istream_ctx* c = (istream_ctx*)s->ctx;
    if (c->fail_at >= 0 && c->pos >= c->fail_at) return -1;
    int64_t left = c->size - c->pos;
    if (left <= 0) return 0;
    int64_t n = 1 + rnd() % (size < 700 ? size : 700);
    if (n > left) n = left;
    memcpy(buffer, c->data + c->pos, (size_t)n);
    c->pos += n;
    return n;
}
typedef struct { uint8_t data[1 << 16]; int64_t size; } ostream_ctx;
static int64_t out_write(const clap_ostream_t* s, const void* buffer, uint64_t size)
{
    ostream_ctx* c = (ostream_ctx*)s->ctx;
    if (c->size + (int64_t)size > (int64_t)sizeof c->data) return -1;
    memcpy(c->data + c->size, buffer, size);
    c->size += (int64_t)size;
    return (int64_t)size;
}

static ostream_ctx saved;        /* the state before the fuzz */
static uint8_t garbage[1 << 16]; /* a hostile state */

/* appends ``text`` and its terminating zero (DPF's state: keys and values separated by zeros) */
static int64_t put(int64_t at, const char* text)
{
    size_t n = strlen(text) + 1;
    if (at + (int64_t)n >= (int64_t)sizeof garbage) return at;
    memcpy(garbage + at, text, n);
    return at + (int64_t)n;
}

static const char* hostile_text(void)
{
    static const char* texts[] = {"nan", "-nan", "inf", "-inf", "1e39", "-1e39", "abc", "", "99999999999",
                                  "-5", "0x7fffffff", "1e-320", "4294967296", " ", "\xc3\x28"};
    return texts[rnd() % (sizeof texts / sizeof *texts)];
}

/* a hostile state in ``garbage``: its length (kind chosen at random) */
static int64_t hostile_state(int kind)
{
    int64_t n = 0;
    switch (kind) {
        case 0: return 0;                                            /* nothing */
        case 1: garbage[0] = 0xfe; return 1;                         /* a terminator alone */
        case 2: n = 1 + rnd() % 4000;                                /* random bytes */
            for (int64_t k = 0; k < n; ++k) garbage[k] = (uint8_t)rnd();
            return n;
        case 3: {                                                    /* the special keys in a wrong order */
            static const char* keys[] = {"__dpf_parameters_end__", "__dpf_state_begin__", "__dpf_program__",
                                         "__dpf_parameters_begin__", "__dpf_state_end__", "gain_db", "bowl"};
            for (int k = 0, m = 1 + rnd() % 30; k < m; ++k) n = put(n, rnd() % 2 ? keys[rnd() % 7] : hostile_text());
            return n;
        }
        case 4: n = saved.size > 1 ? (int64_t)(rnd() % (uint32_t)saved.size) : 0;   /* a truncated state */
            memcpy(garbage, saved.data, (size_t)n);
            return n;
        case 5: {                                                    /* the saved one, values edited */
            int field = 0;
            for (int64_t k = 0; k < saved.size;) {
                const char* text = (const char*)saved.data + k;
                size_t len = strnlen(text, (size_t)(saved.size - k));
                int value = field % 2 == 1 && strncmp(text, "__dpf", 5) != 0;
                n = put(n, value && rnd() % 2 ? hostile_text() : text);
                if (strncmp(text, "__dpf_parameters_begin__", 24) == 0) field = 0; else ++field;
                k += (int64_t)len + 1;
            }
            return n;
        }
        default: {                                                   /* another version's state */
            char number[32];
            snprintf(number, sizeof number, "%d", (int)(rnd() % 2 ? 4000000000u : rnd() % 100) - (int)(rnd() % 8));
            n = put(n, "__dpf_program__");
            n = put(n, number);
            n = put(n, "__dpf_state_begin__");
            n = put(n, "version");
            n = put(n, "0.9.3");
            n = put(n, "__dpf_state_end__");
            n = put(n, "__dpf_parameters_begin__");
            static const char* keys[] = {"bowl", "puja", "force", "speed", "gain_db", "side", "future_knob",
                                         "room", "room_level_db", "mic", "mic_distance", "reference_pitch",
                                         "contact_angle", "rate_served", "Force", ""};
            for (int k = 0, m = rnd() % 24; k < m; ++k) {
                n = put(n, keys[rnd() % (sizeof keys / sizeof *keys)]);
                snprintf(number, sizeof number, "%g", (rnd_unit() - 0.5) * 1000.0);
                n = put(n, rnd() % 3 ? number : hostile_text());
            }
            n = put(n, "__dpf_parameters_end__");
            if (rnd() % 2) garbage[n++] = 0xfe;
            return n;
        }
    }
}

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

static const clap_plugin_t* plugin;
static const clap_plugin_params_t* params;
static const clap_plugin_state_t* state;
static clap_process_t proc;
static float left[MAX_FRAMES], right[MAX_FRAMES];
static float* channels[2] = {left, right};
static long nonfinite, over, badparams, states;
/* the allocation counter (shared/tools/malloc_counter.c), if preloaded: only process() is counted, the work a
 * host does on its main thread (state, activation) between blocks is not */
static void (*watch)(int);
static long (*count)(void);
static long counted, watching;
static void main_thread_begin(void) { if (watch && watching) { counted += count(); watch(0); } }
static void main_thread_end(void) { if (watch && watching) watch(watching); }
static float peak;

/* one block of ``frames`` with the events in ``list``; every sample checked */
static void play(uint32_t frames)
{
    proc.frames_count = frames;
    plugin->process(plugin, &proc);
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

/* every parameter the host reads back: finite and within its range */
static void check_params(void)
{
    if (!params) return;
    for (uint32_t k = 0, n = params->count(plugin); k < n; ++k) {
        clap_param_info_t info;
        double value;
        if (!params->get_info(plugin, k, &info) || !params->get_value(plugin, info.id, &value)) { ++badparams; continue; }
        if (!isfinite(value) || value < info.min_value || value > info.max_value) {
            if (badparams++ < 5) fprintf(stderr, "parameter %s reads %g outside [%g, %g]\n", info.name, value,
                                         info.min_value, info.max_value);
        }
    }
}

static void load_hostile_state(void)
{
    if (!state) return;
    istream_ctx c = {garbage, hostile_state((int)(rnd() % 7)), 0, rnd() % 8 ? -1 : (int64_t)(rnd() % 64)};
    clap_istream_t in = {&c, in_read};
    main_thread_begin();
    state->load(plugin, &in);
    ++states;
    check_params();
    main_thread_end();
}

static void midi(uint32_t time, uint8_t b0, uint8_t b1, uint8_t b2)
{
    any_event* e = &list.ev[list.n++];
    header(e, sizeof e->midi, CLAP_EVENT_MIDI, time);
    e->midi.data[0] = b0;
    e->midi.data[1] = b1;
    e->midi.data[2] = b2;
}

/* ``seconds`` of output at ``rate`` in blocks of 256: the RMS of both channels and the peak */
static void measure(double seconds, double rate, double* rms, double* top)
{
    double sum = 0.0, m = 0.0;
    long frames = (long)(seconds * rate), done = 0;
    while (done < frames) {
        uint32_t n = frames - done < 256 ? (uint32_t)(frames - done) : 256;
        list.n = 0;
        play(n);
        for (uint32_t j = 0; j < n; ++j)
            for (int c = 0; c < 2; ++c) {
                double x = isfinite(channels[c][j]) ? channels[c][j] : 0.0;
                sum += x * x;
                if (fabs(x) > m) m = fabs(x);
            }
        done += n;
    }
    *rms = sqrt(sum / (2.0 * (frames > 0 ? frames : 1)));
    *top = m;
}

static void restart(double rate)
{
    main_thread_begin();
    plugin->stop_processing(plugin);
    plugin->deactivate(plugin);
    if (rnd() % 2) load_hostile_state();  /* a state restored while deactivated */
    if (!plugin->activate(plugin, rate, 1, MAX_FRAMES)) exit(5);
    plugin->start_processing(plugin);
    main_thread_end();
}

static long rss_kb(void)
{
    FILE* f = fopen("/proc/self/statm", "r");
    long pages = 0, resident = 0;
    if (f) { if (fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0; fclose(f); }
    return resident * (sysconf(_SC_PAGESIZE) / 1024);
}

static double cpu_s(void)
{
    struct rusage u;
    getrusage(RUSAGE_SELF, &u);
    return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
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
    plugin = factory->create_plugin(factory, &host, desc->id);
    if (!plugin || !plugin->init(plugin) || !plugin->activate(plugin, 48000.0, 1, MAX_FRAMES)) return 4;
    params = (const clap_plugin_params_t*)plugin->get_extension(plugin, CLAP_EXT_PARAMS);
    state = (const clap_plugin_state_t*)plugin->get_extension(plugin, CLAP_EXT_STATE);
    if (!params || !state) return 6;
    clap_ostream_t out_stream = {&saved, out_write};
    if (!state->save(plugin, &out_stream)) return 7;
    plugin->start_processing(plugin);
    watch = (void (*)(int))dlsym(RTLD_DEFAULT, "mc_watch");
    count = (long (*)(void))dlsym(RTLD_DEFAULT, "mc_count");
    clap_audio_buffer_t out = {channels, NULL, 2, 0, 0};
    clap_input_events_t in = {&list, in_size, in_get};
    clap_output_events_t outs = {NULL, out_push};
    memset(&proc, 0, sizeof proc);
    proc.steady_time = -1;
    proc.audio_outputs = &out;
    proc.audio_outputs_count = 1;
    proc.in_events = &in;
    proc.out_events = &outs;
    const uint32_t n_params = params->count(plugin);
    /* the rates a host may switch to: those served and two outside (silent, 'Sample rate served' 0) */
    static const double rates[] = {44100.0, 48000.0, 96000.0, 22050.0, 192000.0, 8000.0, 384000.0, 4000.0, 768000.0};
    long events = 0, done = 0;
    const double t0 = now();
    double next_report = 10.0, cpu0 = cpu_s(), wall0 = t0, interval_frames = 0.0;
    const long cycle = seconds > 0.0 ? 4000 : (blocks / 6 > 1 ? blocks / 6 : 1);
    for (long block = 0; seconds > 0.0 ? now() - t0 < seconds : block < blocks; ++block, ++done) {
        if (block == 20 && watch) watch((int)(watching = syscall(SYS_gettid)));
        if (block > 0 && block % cycle == 0)
            restart(rates[rnd() % (sizeof rates / sizeof *rates)]);  /* not on the audio thread in a host */
        if (rnd() % 50 == 0) load_hostile_state();                    /* between blocks, while active */
        uint32_t frames = rnd() % 8 ? 16 + rnd() % 1024 : 1 + rnd() % MAX_FRAMES;
        list.n = 0;
        uint32_t wanted = rnd() % 64 ? rnd() % 24 : MAX_EVENTS; /* now and then a flood */
        uint32_t time = 0;
        for (uint32_t k = 0; k < wanted; ++k) {
            if (rnd() % 4 == 0 && time + 1 < frames) time += rnd() % (frames - time);  /* sorted in time */
            add_event(time, n_params);
        }
        events += list.n;
        play(frames);
        interval_frames += frames;
        if (seconds > 0.0 && now() - t0 >= next_report) {
            main_thread_begin();  /* the report reads /proc and prints: the host's, not the plugin's */
            double t = now(), cpu = cpu_s();
            printf("t %.0f rss %ld cpu %.3f speed %.2f\n", t - t0, rss_kb(), (cpu - cpu0) / (t - wall0),
                   interval_frames / 48000.0 / (cpu - cpu0 > 1e-9 ? cpu - cpu0 : 1e-9));
            fflush(stdout);
            cpu0 = cpu;
            wall0 = t;
            interval_frames = 0;
            next_report += 10.0;
            main_thread_end();
        }
    }
    main_thread_begin();
    check_params();
    long allocations = count ? counted : -1;
    watching = 0;

    /* recovery: the saved state back, at 48 kHz; notes held with the pedal down, then let go by an
     * all-notes-off (CC 123) and the pedal up, or by their own note-offs and the pedal up: the same sound */
    istream_ctx c = {saved.data, saved.size, 0, -1};
    clap_istream_t back = {&c, in_read};
    if (!state->load(plugin, &back)) return 8;
    double held = 0.0, stuck = 0.0, rms, top, silence;
    for (int way = 0; way < 2; ++way) {
        plugin->stop_processing(plugin);
        plugin->deactivate(plugin);
        if (!plugin->activate(plugin, 48000.0, 1, MAX_FRAMES)) return 5;
        plugin->start_processing(plugin);
        list.n = 0;
        for (uint8_t ch = 0; ch < 16; ++ch) midi(0, 0xB0 | ch, 64, 127);
        for (uint8_t key = 48; key < 76; key += 3) midi(0, 0x90 | (key % 16), key, 30 + key % 40);
        play(256);
        measure(1.0, 48000.0, &held, &top);
        list.n = 0;
        if (way == 0)
            for (uint8_t ch = 0; ch < 16; ++ch) midi(0, 0xB0 | ch, 123, 0);
        else
            for (uint8_t key = 48; key < 76; key += 3) midi(0, 0x80 | (key % 16), key, 64);
        for (uint8_t ch = 0; ch < 16; ++ch) midi(0, 0xB0 | ch, 64, 0);
        play(256);
        static float after[2][2 * AFTER];
        for (long done = 0; done < AFTER; done += 256) {
            list.n = 0;
            play(256);
            for (uint32_t j = 0; j < 256; ++j) {
                after[way][2 * (done + j)] = left[j];
                after[way][2 * (done + j) + 1] = right[j];
            }
        }
        if (way == 1)
            for (long k = 0; k < 2 * AFTER; ++k) {
                double d = fabs((double)after[0][k] - after[1][k]);
                if (!(d <= stuck)) stuck = d;
            }
    }
    /* an all-sound-off (CC 120): silence */
    list.n = 0;
    for (uint8_t ch = 0; ch < 16; ++ch) midi(0, 0xB0 | ch, 120, 0);
    play(256);
    measure(0.5, 48000.0, &rms, &top);
    measure(0.5, 48000.0, &rms, &silence);

    if (argc > 7) {  /* a normal clip, as a host plays it after a restart */
        plugin->stop_processing(plugin);
        plugin->deactivate(plugin);
        if (!plugin->activate(plugin, 48000.0, 1, MAX_FRAMES)) return 5;
        plugin->start_processing(plugin);
        FILE* clip = fopen(argv[5], "r");
        FILE* wav = fopen(argv[6], "wb");
        long total = atol(argv[7]);
        if (!clip || !wav) return 9;
        long at = -1;
        unsigned b[3] = {0, 0, 0};
        char line[128];
        int have = 0;
        for (long start = 0; start < total; start += 256) {
            uint32_t n = total - start < 256 ? (uint32_t)(total - start) : 256;
            list.n = 0;
            for (;;) {
                if (!have) {
                    if (!fgets(line, sizeof line, clip)) break;
                    b[1] = b[2] = 0;
                    if (sscanf(line, "%ld %u %u %u", &at, &b[0], &b[1], &b[2]) < 2) continue;
                    have = 1;
                }
                if (at >= start + (long)n) break;
                midi((uint32_t)(at - start), (uint8_t)b[0], (uint8_t)b[1], (uint8_t)b[2]);
                have = 0;
            }
            play(n);
            for (uint32_t j = 0; j < n; ++j) {
                float frame[2] = {left[j], right[j]};
                fwrite(frame, sizeof(float), 2, wav);
            }
        }
        fclose(clip);
        fclose(wav);
    }
    plugin->stop_processing(plugin);
    plugin->deactivate(plugin);
    plugin->destroy(plugin);
    entry->deinit();
    printf("blocks %ld events %ld nonfinite %ld over %ld allocations %ld peak %g states %ld badparams %ld "
           "held %g stuck %g silence %g\n", done, events, nonfinite, over, allocations, peak, states, badparams,
           held, stuck, silence);
    return 0;
}
