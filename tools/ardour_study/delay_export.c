/* LD_PRELOAD shim for ardour7-export: sleep SB_PRE_EXPORT_MS before ExportHandler::do_export (the export's start),
 * to test whether the silent instance is a race with Ardour's session-load work (butler). */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>
typedef int (*fn_t)(void*);
int _ZN6ARDOUR13ExportHandler9do_exportEv(void* self)
{
    static fn_t real = 0;
    if (!real) real = (fn_t)dlsym(RTLD_NEXT, "_ZN6ARDOUR13ExportHandler9do_exportEv");
    const char* ms = getenv("SB_PRE_EXPORT_MS");
    if (ms) { fprintf(stderr, "delay_export: sleeping %s ms before do_export\n", ms); usleep(atoi(ms) * 1000); }
    return real(self);
}
