"""Copy Debian's DPF to /tmp/ardour-study/dpf-trace with stderr traces in the VST3 wrapper's host-facing calls.
Usage: make_trace_dpf.py [SRC_DPF [DST]]; build with: DPF_PATH=/tmp/ardour-study/dpf-trace singingbowl plugin build -o DIR"""
import shutil, re
from pathlib import Path
import sys
src = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("/usr/share/dpf")
dst = Path(sys.argv[2]) if len(sys.argv) > 2 else Path("/tmp/ardour-study/dpf-trace")
if dst.exists(): shutil.rmtree(dst)
shutil.copytree(src, dst, symlinks=True)
f = dst / "distrho/src/DistrhoPluginVST3.cpp"
t = f.read_text()
def rep(old, new, count=1):
    global t
    assert t.count(old) >= 1, old
    t = t.replace(old, new, count)
hdr = '''#include <pthread.h>
#include <sys/syscall.h>
#include <unistd.h>
#define SBT(fmt, ...) do { fprintf(stderr, "SBTRACE %p tid=%ld " fmt "\\n", (void*)this, (long)syscall(SYS_gettid), ##__VA_ARGS__); fflush(stderr); } while (0)
'''
rep('#include "DistrhoPluginInternal.hpp"', '#include "DistrhoPluginInternal.hpp"\n' + hdr)
# constructor: trace at the end of the body -> put at start of body via the member-init end marker is hard; trace in setupProcessing etc.
rep('''    v3_result setActive(const bool active)
    {''', '''    v3_result setActive(const bool active)
    {
        SBT("setActive(%d) wasActive=%d rate=%g", (int)active, (int)fPlugin.isActive(), fPlugin.getSampleRate());''')
rep('''    v3_result setupProcessing(v3_process_setup* const setup)
    {''', '''    v3_result setupProcessing(v3_process_setup* const setup)
    {
        SBT("setupProcessing(rate=%g block=%d mode=%d) wasActive=%d oldrate=%g", setup->sample_rate, (int)setup->max_block_size, (int)setup->process_mode, (int)fPlugin.isActive(), fPlugin.getSampleRate());''')
rep('''    v3_result setProcessing(const bool processing)
    {''', '''    v3_result setProcessing(const bool processing)
    {
        SBT("setProcessing(%d) wasActive=%d", (int)processing, (int)fPlugin.isActive());''')
rep('''    v3_result setState(v3_bstream** const stream)
    {''', '''    v3_result setState(v3_bstream** const stream)
    {
        SBT("setState");''')
rep('''                          const bool state) noexcept
    {
''', '''                          const bool state) noexcept
    {
        SBT("activateBus(media=%d dir=%d idx=%d state=%d)", mediaType, busDirection, busIndex, (int)state);
''')
# process: count events and params, trace first calls and any call with events, and the output peak
rep('''        // activate plugin if not done yet
        if (! fPlugin.isActive())
            fPlugin.activate();

       #if DISTRHO_PLUGIN_WANT_TIMEPOS''', '''        const bool sbWasActive = fPlugin.isActive();
        ++fSbCalls;
        // activate plugin if not done yet
        if (! fPlugin.isActive())
            fPlugin.activate();
        if (! sbWasActive)
            SBT("process #%ld activated the plugin itself", fSbCalls);

       #if DISTRHO_PLUGIN_WANT_TIMEPOS''')
rep('''        const uint32_t midiEventCount = inputEventList.convert(fMidiEvents);
        fPlugin.run(inputs, outputs, data->nframes, fMidiEvents, midiEventCount);''', '''        const uint32_t midiEventCount = inputEventList.convert(fMidiEvents);
        fPlugin.run(inputs, outputs, data->nframes, fMidiEvents, midiEventCount);
        {
            int nparams = 0, nccparams = 0, nv3ev = 0;
            if (v3_param_changes** const pp = data->input_params)
            {
                nparams = v3_cpp_obj(pp)->get_param_count(pp);
                for (int32_t i = 0; i < nparams; ++i)
                {
                    v3_param_value_queue** const q = v3_cpp_obj(pp)->get_param_data(pp, i);
                    if (q != nullptr && v3_cpp_obj(q)->get_param_id(q) < kVst3InternalParameterCount) ++nccparams;
                }
            }
            if (v3_event_list** const ep = data->input_events)
                nv3ev = v3_cpp_obj(ep)->get_event_count(ep);
            float peak = 0.f;
            for (uint32_t c = 0; c < DISTRHO_PLUGIN_NUM_OUTPUTS; ++c)
                for (int32_t j = 0; j < data->nframes; ++j)
                    peak = std::max(peak, std::abs(outputs[c][j]));
            const bool toDummy = outputs[0] == fDummyAudioBuffer;
            if (fSbCalls <= 3 || nv3ev > 0 || nparams > 0 || midiEventCount > 0 || (peak > 0.f) != fSbLastNonzero || toDummy != fSbLastDummy)
            {
                SBT("process #%ld nframes=%d mode=%d v3events=%d midi=%u params=%d (cc %d) outs=%d enabledOut=%d,%d toDummy=%d peak=%g",
                    fSbCalls, data->nframes, data->process_mode, nv3ev, midiEventCount, nparams, nccparams,
                    data->outputs ? data->outputs->num_channels : -1, (int)fEnabledOutputs[0], (int)fEnabledOutputs[1], (int)toDummy, peak);
                for (uint32_t k = 0; k < midiEventCount && k < 8; ++k)
                    SBT("   midi @%u size=%u %02x %02x %02x", fMidiEvents[k].frame, fMidiEvents[k].size, fMidiEvents[k].data[0], fMidiEvents[k].data[1], fMidiEvents[k].data[2]);
            }
            fSbLastNonzero = peak > 0.f;
            fSbLastDummy = toDummy;
        }''')
rep('''    MidiEvent fMidiEvents[kMaxMidiEvents];''', '''    MidiEvent fMidiEvents[kMaxMidiEvents];
    long fSbCalls = 0; bool fSbLastNonzero = false; bool fSbLastDummy = false;''')
f.write_text(t)
# the shell's own activate/deactivate/sampleRateChanged go through PluginExporter: trace there
g = dst / "distrho/src/DistrhoPluginInternal.hpp"
u = g.read_text()
u = u.replace('''        DISTRHO_SAFE_ASSERT_RETURN(! fIsActive,);

        fIsActive = true;
        fPlugin->activate();''', '''        if (fIsActive) { fprintf(stderr, "SBTRACE exporter %p: activate() while active (DPF would assert)\\n", (void*)this); fflush(stderr); }
        DISTRHO_SAFE_ASSERT_RETURN(! fIsActive,);

        fIsActive = true;
        fPlugin->activate();''')
g.write_text(u)
print("patched", f, g)
