/* A CLAP host with a window, for the tests of the plugin's window (issue 32). It loads the plugin, plays it on
 * an audio thread of its own in real time (blocks of 256 frames at 48 kHz, each finished by its deadline or
 * counted late), holds eight rubbed notes, sets the Gain to 0 dB at block 100 (its own automation), and on its main thread (an X11 window named "sb-clap-host", the plugin's
 * window embedded in it; clap.gui, clap.timer-support) does one of:
 *
 *   clap_gui_host PLUGIN.clap ui SECONDS OUT          the window open for SECONDS (a test drives it with
 *                                                    xdotool); prints each parameter change the plugin sends
 *                                                    the host, "param BLOCK ID VALUE", and gestures
 *   clap_gui_host PLUGIN.clap replay SECONDS OUT CHANGES  no window: the host sends the changes of CHANGES
 *                                                    (lines "param BLOCK ID VALUE") at the start of those blocks
 *                                                    (not paced by the clock: the output is the same)
 *   clap_gui_host PLUGIN.clap cycles SECONDS N        the window opened and closed N times (about 0.06 s open)
 *   clap_gui_host PLUGIN.clap floor SECONDS           no window: the machine's floor of late blocks
 *
 * OUT: the output, interleaved float32. Every mode ends with "blocks B late L allocations A rss0 R0 rss1 R1
 * realtime T cpu_ns_per_block C" (allocations on the audio thread from its 20th block, shared/tools/malloc_counter.c preloaded;
 * resident memory after the first tenth of the cycles and at the end, kB; T 1 where the audio thread got
 * SCHED_FIFO priority 70, as a host's audio thread has; C the audio thread's CPU time per block, ns). */
#include <dlfcn.h>
#include <math.h>
#include <pthread.h>
#include <sched.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include <sys/syscall.h>

#include <X11/Xlib.h>

#include "entry.h"
#include "plugin-factory.h"
#include "plugin.h"
#include "events.h"
#include "host.h"
#include "ext/gui.h"
#include "ext/params.h"
#include "ext/timer-support.h"

#define FRAMES 256
#define RATE 48000.0
#define MAX_BLOCKS (60 * 48000 / FRAMES)
#define MAX_CHANGES 4096
/* the host's own change, at this block in every mode: parameter HOST_CHANGE_PARAM (the Gain, the table's 8th)
 * to HOST_CHANGE_VALUE */
#define HOST_CHANGE_BLOCK 100
#define HOST_CHANGE_PARAM 7
#define HOST_CHANGE_VALUE 0.0

static const clap_plugin_t* plugin;
static atomic_int callback_wanted;
static atomic_int running = 1;

/* the host's timers: the plugin's window is driven by them (every interval, on the main thread) */
typedef struct { clap_id id; uint32_t period_ms; double next; int used; } host_timer;
static host_timer timers[8];
static clap_id next_timer = 1;

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

static bool timer_register(const clap_host_t* h, uint32_t period_ms, clap_id* id)
{
    (void)h;
    for (int k = 0; k < 8; ++k)
        if (!timers[k].used) {
            timers[k] = (host_timer){next_timer++, period_ms ? period_ms : 16, now(), 1};
            *id = timers[k].id;
            return true;
        }
    return false;
}
static bool timer_unregister(const clap_host_t* h, clap_id id)
{
    (void)h;
    for (int k = 0; k < 8; ++k)
        if (timers[k].used && timers[k].id == id) timers[k].used = 0;
    return true;
}
static const clap_host_timer_support_t host_timers = {timer_register, timer_unregister};

static void gui_resize_hints_changed(const clap_host_t* h) { (void)h; }
static bool gui_request_resize(const clap_host_t* h, uint32_t w, uint32_t hh) { (void)h; (void)w; (void)hh; return true; }
static bool gui_request_show(const clap_host_t* h) { (void)h; return true; }
static bool gui_request_hide(const clap_host_t* h) { (void)h; return true; }
static void gui_closed(const clap_host_t* h, bool destroyed) { (void)h; (void)destroyed; }
static const clap_host_gui_t host_gui = {gui_resize_hints_changed, gui_request_resize, gui_request_show,
                                         gui_request_hide, gui_closed};

static const void* get_extension(const clap_host_t* h, const char* id)
{
    (void)h;
    if (strcmp(id, CLAP_EXT_GUI) == 0) return &host_gui;
    if (strcmp(id, CLAP_EXT_TIMER_SUPPORT) == 0) return &host_timers;
    return NULL;
}
static void request(const clap_host_t* h) { (void)h; }
static void request_callback(const clap_host_t* h) { (void)h; atomic_store(&callback_wanted, 1); }
static const clap_host_t host = {CLAP_VERSION_INIT, NULL, "sb-gui-host", "singingbowl", "", "1",
                                 get_extension, request, request, request_callback};

/* -- the audio thread ------------------------------------------------------------------------------------- */

typedef union {
    clap_event_header_t header;
    clap_event_midi_t midi;
    clap_event_param_value_t param;
} any_event;
typedef struct { any_event ev[64]; uint32_t n; } event_list;
static event_list in_list;
static uint32_t in_size(const clap_input_events_t* l) { return ((const event_list*)l->ctx)->n; }
static const clap_event_header_t* in_get(const clap_input_events_t* l, uint32_t i)
{ return &((const event_list*)l->ctx)->ev[i].header; }

typedef struct { long block; uint32_t id; double value; int type; } change;
static change seen[MAX_CHANGES];     /* what the plugin sent the host (ui mode) */
static atomic_long n_seen;
static change wanted[MAX_CHANGES];   /* what the host sends (replay mode) */
static long n_wanted;
static long block_now;

static bool out_push(const clap_output_events_t* l, const clap_event_header_t* e)
{
    (void)l;
    long k = atomic_load(&n_seen);
    if (k >= MAX_CHANGES || e->space_id != CLAP_CORE_EVENT_SPACE_ID) return true;
    if (e->type == CLAP_EVENT_PARAM_VALUE) {
        const clap_event_param_value_t* p = (const clap_event_param_value_t*)e;
        seen[k] = (change){block_now, p->param_id, p->value, 0};
    } else if (e->type == CLAP_EVENT_PARAM_GESTURE_BEGIN || e->type == CLAP_EVENT_PARAM_GESTURE_END) {
        const clap_event_param_gesture_t* g = (const clap_event_param_gesture_t*)e;
        seen[k] = (change){block_now, g->param_id, 0.0, e->type == CLAP_EVENT_PARAM_GESTURE_BEGIN ? 1 : 2};
    } else
        return true;
    atomic_store(&n_seen, k + 1);
    return true;
}

static float* output;      /* every block's output, interleaved (ui and replay) */
static int keep_output;
static int paced = 1;
static long blocks_done, late;
static long allocations = -1;
static double cpu_ns;  /* the audio thread's CPU time, ns */
static double seconds;

static void midi(uint32_t time, uint8_t b0, uint8_t b1, uint8_t b2)
{
    any_event* e = &in_list.ev[in_list.n++];
    memset(e, 0, sizeof *e);
    e->header.size = sizeof e->midi;
    e->header.time = time;
    e->header.space_id = CLAP_CORE_EVENT_SPACE_ID;
    e->header.type = CLAP_EVENT_MIDI;
    e->midi.data[0] = b0;
    e->midi.data[1] = b1;
    e->midi.data[2] = b2;
}

static int realtime;  /* 1: the audio thread runs SCHED_FIFO, as a host's does (where the system lets it) */

/* a parameter change from the host at the block's first frame */
static void param(uint32_t id, double value)
{
    any_event* e = &in_list.ev[in_list.n++];
    memset(e, 0, sizeof *e);
    e->header.size = sizeof e->param;
    e->header.space_id = CLAP_CORE_EVENT_SPACE_ID;
    e->header.type = CLAP_EVENT_PARAM_VALUE;
    e->param.param_id = id;
    e->param.note_id = -1;
    e->param.port_index = -1;
    e->param.channel = -1;
    e->param.key = -1;
    e->param.value = value;
}

static void* audio(void* arg)
{
    (void)arg;
    struct sched_param priority = {.sched_priority = 70};
    realtime = pthread_setschedparam(pthread_self(), SCHED_FIFO, &priority) == 0;
    void (*watch)(int) = (void (*)(int))dlsym(RTLD_DEFAULT, "mc_watch");
    long (*count)(void) = (long (*)(void))dlsym(RTLD_DEFAULT, "mc_count");
    static float left[FRAMES], right[FRAMES];
    float* channels[2] = {left, right};
    clap_audio_buffer_t out = {channels, NULL, 2, 0, 0};
    clap_input_events_t in = {&in_list, in_size, in_get};
    clap_output_events_t outs = {NULL, out_push};
    clap_process_t p;
    memset(&p, 0, sizeof p);
    p.steady_time = -1;
    p.frames_count = FRAMES;
    p.audio_outputs = &out;
    p.audio_outputs_count = 1;
    p.in_events = &in;
    p.out_events = &outs;
    plugin->start_processing(plugin);
    const long blocks = (long)(seconds * RATE / FRAMES);
    struct timespec cpu0, cpu1;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &cpu0);
    const double t0 = now(), period = FRAMES / RATE;
    long w = 0;
    for (long k = 0; k < blocks && k < MAX_BLOCKS && atomic_load(&running); ++k) {
        if (k == 20 && watch) watch((int)syscall(SYS_gettid));
        in_list.n = 0;
        if (k == 0)
            for (int key = 48; key < 72; key += 3) midi(0, 0x90, (uint8_t)key, 40);  /* eight rubbed notes, held */
        if (k == HOST_CHANGE_BLOCK)  /* the host's own automation (every mode alike), which an open window shows */
            param(HOST_CHANGE_PARAM, HOST_CHANGE_VALUE);
        for (; w < n_wanted && wanted[w].block == k; ++w)
            param(wanted[w].id, wanted[w].value);
        block_now = k;
        plugin->process(plugin, &p);
        if (keep_output)
            for (int j = 0; j < FRAMES; ++j) {
                output[2 * (k * FRAMES + j)] = left[j];
                output[2 * (k * FRAMES + j) + 1] = right[j];
            }
        blocks_done = k + 1;
        if (!paced) continue;  /* replay: as fast as it goes (the output is the same) */
        const double deadline = t0 + (k + 1) * period;
        if (now() > deadline) ++late;
        struct timespec until;
        until.tv_sec = (time_t)deadline;
        until.tv_nsec = (long)((deadline - (double)until.tv_sec) * 1e9);
        /* CLOCK_MONOTONIC, as now() */
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &until, NULL) != 0) {}
    }
    if (count) allocations = count();
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &cpu1);
    cpu_ns = (cpu1.tv_sec - cpu0.tv_sec) * 1e9 + (cpu1.tv_nsec - cpu0.tv_nsec);
    plugin->stop_processing(plugin);
    atomic_store(&running, 0);
    return NULL;
}

/* -- the main thread -------------------------------------------------------------------------------------- */

static long rss_kb(void)
{
    FILE* f = fopen("/proc/self/statm", "r");
    long pages = 0, resident = 0;
    if (f) { if (fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0; fclose(f); }
    return resident * (sysconf(_SC_PAGESIZE) / 1024);
}

static Display* display;
static Window window;

/* the main thread's work for ``duration`` s: the plugin's timers, its callback requests, X events */
static void pump(double duration)
{
    const double until = now() + duration;
    const clap_plugin_timer_support_t* timer =
        (const clap_plugin_timer_support_t*)plugin->get_extension(plugin, CLAP_EXT_TIMER_SUPPORT);
    while (now() < until && atomic_load(&running)) {
        double t = now();
        for (int k = 0; k < 8; ++k)
            if (timers[k].used && t >= timers[k].next) {
                timers[k].next = t + timers[k].period_ms / 1000.0;
                if (timer) timer->on_timer(plugin, timers[k].id);
            }
        if (atomic_exchange(&callback_wanted, 0)) plugin->on_main_thread(plugin);
        while (display && XPending(display)) {
            XEvent ev;
            XNextEvent(display, &ev);
        }
        usleep(4000);
    }
}

static const clap_plugin_gui_t* gui;

static bool open_window(void)
{
    if (!gui->create(plugin, CLAP_WINDOW_API_X11, false)) return false;
    uint32_t w = 0, h = 0;
    if (gui->get_size(plugin, &w, &h) && w > 0 && h > 0) XResizeWindow(display, window, w, h);
    clap_window_t parent = {CLAP_WINDOW_API_X11, {.x11 = window}};
    if (!gui->set_parent(plugin, &parent)) return false;
    gui->show(plugin);
    XFlush(display);
    return true;
}

static void close_window(void)
{
    gui->hide(plugin);
    gui->destroy(plugin);
    XFlush(display);
}

int main(int argc, char** argv)
{
    if (argc < 4) return 2;
    const char* mode = argv[2];
    seconds = atof(argv[3]);
    /* the output is kept only where it is written out; its pages touched now, so that the resident memory
     * measured is the plugin's and not this buffer's filling (384 kB/s at 48 kHz) */
    const int keep = strcmp(mode, "ui") == 0 || strcmp(mode, "replay") == 0;
    output = calloc(keep ? (size_t)MAX_BLOCKS * FRAMES * 2 : 1, sizeof(float));
    if (keep) memset(output, 0, (size_t)MAX_BLOCKS * FRAMES * 2 * sizeof(float));
    keep_output = keep;
    paced = strcmp(mode, "replay") != 0;
    void* so = dlopen(argv[1], RTLD_NOW);
    if (!so) { fprintf(stderr, "%s\n", dlerror()); return 2; }
    const clap_plugin_entry_t* entry = (const clap_plugin_entry_t*)dlsym(so, "clap_entry");
    if (!entry || !entry->init(argv[1])) return 3;
    const clap_plugin_factory_t* factory = (const clap_plugin_factory_t*)entry->get_factory(CLAP_PLUGIN_FACTORY_ID);
    plugin = factory->create_plugin(factory, &host, factory->get_plugin_descriptor(factory, 0)->id);
    if (!plugin || !plugin->init(plugin) || !plugin->activate(plugin, RATE, FRAMES, FRAMES)) return 4;
    gui = (const clap_plugin_gui_t*)plugin->get_extension(plugin, CLAP_EXT_GUI);
    const int windowed = strcmp(mode, "ui") == 0 || strcmp(mode, "cycles") == 0;
    if (windowed) {
        if (!gui || !gui->is_api_supported(plugin, CLAP_WINDOW_API_X11, false)) return 6;
        display = XOpenDisplay(NULL);
        if (!display) { fprintf(stderr, "no X display\n"); return 7; }
        window = XCreateSimpleWindow(display, DefaultRootWindow(display), 0, 0, 860, 520, 0, 0, 0);
        XStoreName(display, window, "sb-clap-host");
        XMapWindow(display, window);
        XFlush(display);
    }
    if (strcmp(mode, "replay") == 0 && argc > 5) {
        FILE* f = fopen(argv[5], "r");
        char line[128];
        while (f && fgets(line, sizeof line, f) && n_wanted < MAX_CHANGES) {
            change c;
            if (sscanf(line, "param %ld %u %lf", &c.block, &c.id, &c.value) == 3) wanted[n_wanted++] = c;
        }
        if (f) fclose(f);
    }
    pthread_t thread;
    pthread_create(&thread, NULL, audio, NULL);
    long rss0 = rss_kb(), rss1 = 0;
    if (strcmp(mode, "ui") == 0) {
        if (!open_window()) return 8;
        printf("open\n");
        fflush(stdout);
        pump(seconds + 1.0);
        close_window();
    } else if (strcmp(mode, "cycles") == 0) {
        const long cycles = argc > 4 ? atol(argv[4]) : 100;
        for (long c = 0; c < cycles && atomic_load(&running); ++c) {
            if (!open_window()) return 8;
            pump(0.06);  /* a few frames drawn */
            close_window();
            pump(0.01);
            if (c == cycles / 10) rss0 = rss_kb();
            if ((c + 1) % 10 == 0) { printf("cycle %ld rss %ld\n", c + 1, rss_kb()); fflush(stdout); }
        }
        atomic_store(&running, 0);
    } else
        pump(seconds + 1.0);
    atomic_store(&running, 0);
    pthread_join(thread, NULL);
    rss1 = rss_kb();
    const long k = atomic_load(&n_seen);
    for (long i = 0; i < k; ++i) {
        if (seen[i].type == 0)
            printf("param %ld %u %.9g\n", seen[i].block, seen[i].id, seen[i].value);
        else
            printf("gesture %ld %u %s\n", seen[i].block, seen[i].id, seen[i].type == 1 ? "begin" : "end");
    }
    if ((strcmp(mode, "ui") == 0 || strcmp(mode, "replay") == 0) && argc > 4) {
        FILE* f = fopen(argv[4], "wb");
        if (!f) return 9;
        fwrite(output, sizeof(float), (size_t)blocks_done * FRAMES * 2, f);
        fclose(f);
    }
    plugin->deactivate(plugin);
    plugin->destroy(plugin);
    entry->deinit();
    if (display) XCloseDisplay(display);
    printf("blocks %ld late %ld allocations %ld rss0 %ld rss1 %ld realtime %d cpu_ns_per_block %.0f\n", blocks_done, late,
           allocations, rss0, rss1, realtime, blocks_done ? cpu_ns / blocks_done : 0.0);
    return 0;
}
