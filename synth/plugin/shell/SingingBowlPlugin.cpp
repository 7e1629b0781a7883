/*
 * The singing-bowl instrument as a plugin: a thin shell round the compiled block.
 *
 * The DSP is not here: it is the instrument's own compiled Python (the audio block, the voices
 * side by side, the kernel, the MIDI map), emitted at build time as a native object
 * (singingbowl_dsp.o, entry points declared in the generated singingbowl_dsp.h). This shell
 *  - owns the arrays (their sizes and order come from the generated header, never typed here),
 *    filled at instantiation and on a sample-rate change from the baked bank (singingbowl_data.cpp), whose
 *    rows the compiled code then computes for the host's rate (sb_rate: any rate from 8 to 384 kHz);
 *  - hands the host's MIDI events to the compiled map at their exact frame (the block is rendered
 *    up to each event's frame first) and parameter changes at the start of the next block;
 *  - copies the interleaved output into the host's channel buffers.
 * Nothing on the audio thread allocates, locks or calls Python. Allocation happens in the
 * constructor and in sampleRateChanged / bufferSizeChanged (the host reconfiguring).
 *
 * With the window built in (SB_WITH_UI), the DSP publishes what the window draws through a lock-free
 * channel (SingingBowlView.hpp) about 60 times a second while a window is open; with none open, a
 * block costs one relaxed atomic load more.
 */
#include "DistrhoPlugin.hpp"
#if SB_WITH_UI
#include "SingingBowlView.hpp"
#endif

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <new>
#ifdef _WIN32
#include <malloc.h>
#endif

START_NAMESPACE_DISTRHO

class SingingBowlPlugin : public Plugin
#if SB_WITH_UI
    , public SbViewSource
#endif
{
public:
    SingingBowlPlugin()
        : Plugin(SB_N_PARAMS + 1, SB_N_PROGRAMS, 0)
    {
        for (int k = 0; k < SB_N_BLOCK_ARRAYS; ++k)
            fBlock[k] = lineAligned(SB_BLOCK_ARRAYS[k].count);
        for (int k = 0; k < SB_N_MAP_ARRAYS; ++k)
            fMap[k] = lineAligned(SB_MAP_ARRAYS[k].count);
        fOut = new float[SB_MAX_BLOCK * SB_CHANNELS];
        for (uint32_t i = 0; i < SB_N_PARAMS; ++i)
        {
            fParams[i] = SB_PARAMS[i].def;
            fSent[i] = SB_PARAMS[i].def;
        }
        fillTables();
        fCpuMissing = sb_cpu_missing();
        if (fCpuMissing != nullptr)
            d_stderr2("singingbowl: this plugin was built for CPU level %s and this CPU lacks %s: it stays silent "
                      "(build it here with `singingbowl plugin build`, or with --cpu x86-64-v2)", SB_CPU_LEVEL,
                      fCpuMissing);
        loadRate(getSampleRate());
    }

#if SB_WITH_UI
    SbViewChannel& viewChannel() override { return fView; }
#endif

    ~SingingBowlPlugin() override
    {
        for (int k = 0; k < SB_N_BLOCK_ARRAYS; ++k)
            freeAligned(fBlock[k]);
        for (int k = 0; k < SB_N_MAP_ARRAYS; ++k)
            freeAligned(fMap[k]);
        delete[] fOut;
    }

protected:
    const char* getLabel() const override { return "singingbowl"; }
    const char* getDescription() const override
    {
        return "A physically modelled Tibetan singing bowl: rubbed outside it sings, inside it does not; "
               "loud notes strike, soft notes rub. Built for CPU level " SB_CPU_LEVEL ".";
    }
    const char* getMaker() const override { return "singingbowl"; }
    const char* getHomePage() const override { return "https://pypi.org/project/singingbowl/"; }
    const char* getLicense() const override { return "MIT"; }
    uint32_t getVersion() const override { return d_version(0, 1, 0); }
    int64_t getUniqueId() const override { return d_cconst('S', 'b', 'w', '1'); }

    void initAudioPort(bool input, uint32_t index, AudioPort& port) override
    {
        port.groupId = kPortGroupStereo;
        Plugin::initAudioPort(input, index, port);
    }

    void initParameter(uint32_t index, Parameter& p) override
    {
        if (index == SB_N_PARAMS)
        {
            // what the host can show when the instrument is silent for its sample rate
            p.hints = kParameterIsOutput;
            p.name = "Sample rate served";
            p.symbol = "rate_served";
            p.unit = "Hz";
            p.ranges.def = 0.0f;
            p.ranges.min = 0.0f;
            p.ranges.max = (float)SB_RATE_MAX;
            return;
        }
        const SbParam& d = SB_PARAMS[index];
        p.hints = kParameterIsAutomatable | (d.is_toggle ? kParameterIsBoolean : 0)
                  | (d.is_integer ? kParameterIsInteger : 0);
        p.name = d.name;
        p.symbol = d.symbol;
        p.unit = d.unit;
        p.ranges.def = d.def;
        p.ranges.min = d.min;
        p.ranges.max = d.max;
        if (d.n_labels > 0)
        {
            // a list (the bowl, the puja): the host shows the names, and only they can be chosen
            ParameterEnumerationValue* const values = new ParameterEnumerationValue[d.n_labels];
            for (int k = 0; k < d.n_labels; ++k)
            {
                values[k].value = (float)k;
                values[k].label = d.labels[k];
            }
            p.enumValues.count = (uint8_t)d.n_labels;
            p.enumValues.restrictedMode = true;
            p.enumValues.values = values;
        }
    }

    void initProgramName(uint32_t index, String& name) override { name = SB_PROGRAM_NAMES[index]; }

    void loadProgram(uint32_t index) override
    {
        // every parameter of the preset, taken at the start of the next block (as the host's own changes)
        for (uint32_t i = 0; i < SB_N_PARAMS; ++i)
            fParams[i] = SB_PROGRAM_VALUES[index][i];
    }

    float getParameterValue(uint32_t index) const override
    {
        return index == SB_N_PARAMS ? (fRate > 0.0 ? (float)fRate : 0.0f) : fParams[index];
    }

    void setParameterValue(uint32_t index, float value) override
    {
        if (index >= SB_N_PARAMS || !isNumber(value))
            return;  // a value that is no number (a host's garbage, a state from elsewhere) leaves it as it was
        // within its range, so that the host reads back what the instrument plays (sb_param clamps alike);
        // taken at the start of the next block, on the audio thread (hosts may call this from another)
        const SbParam& d = SB_PARAMS[index];
        fParams[index] = value < d.min ? d.min : (value > d.max ? d.max : value);
    }

    void sampleRateChanged(double rate) override { loadRate(rate); }

    void activate() override { loadRate(getSampleRate()); }

    void run(const float**, float** outputs, uint32_t frames, const MidiEvent* events, uint32_t count) override
    {
        if (fRate <= 0.0)
        {
            for (uint32_t c = 0; c < SB_CHANNELS; ++c)
                std::memset(outputs[c], 0, sizeof(float) * frames);
#if SB_WITH_UI
            if (fView.windows.load(std::memory_order_relaxed) > 0)
            {
                std::memset(fViewValues, 0, sizeof fViewValues);
                fView.publish(fViewValues);  // nothing sounds; the rate served reads 0
            }
#endif
            return;
        }
        for (uint32_t i = 0; i < SB_N_PARAMS; ++i)
        {
            const float value = fParams[i];
            if (value != fSent[i])
            {
                fSent[i] = value;
                sb_param(fTable, fMapTable, (int64_t)i, (double)value);
            }
        }
        if (fFresh)
        {
            // the first block after activation starts at the host's gain, not on a ramp from the default
            // (as render --gain-db and play --gain-db start): the commands applied, the smoothed gain set
            fFresh = false;
            sb_render(fTable, fOut, 0);
            double* glob = reinterpret_cast<double*>(fBlock[SB_GLOB_ARRAY]);
            glob[SB_G_GAIN] = glob[SB_G_GAIN_T];
        }
        uint32_t pos = 0;
        for (uint32_t e = 0; e < count; ++e)
        {
            const MidiEvent& ev = events[e];
            const uint32_t at = ev.frame < frames ? ev.frame : frames;
            if (at > pos)
            {
                render(outputs, pos, at);
                pos = at;
            }
            if (ev.size >= 1 && ev.size <= 3)
                sb_midi(fTable, fMapTable, ev.data[0], ev.size > 1 ? ev.data[1] : 0, ev.size > 2 ? ev.data[2] : 0);
        }
        render(outputs, pos, frames);
#if SB_WITH_UI
        if (fView.windows.load(std::memory_order_relaxed) > 0)
            toWindow(outputs, frames);
#endif
    }

private:
#if SB_WITH_UI
    /* the output's meters since the last snapshot, and a snapshot about every 1/60 s */
    void toWindow(float** outputs, uint32_t frames)
    {
        for (uint32_t c = 0; c < SB_CHANNELS && c < 2; ++c)
        {
            const float* x = outputs[c];
            double peak = fMeterPeak[c], sq = fMeterSquares[c];
            for (uint32_t j = 0; j < frames; ++j)
            {
                const double y = x[j] < 0.0f ? -x[j] : x[j];
                if (y > peak)
                    peak = y;
                sq += y * y;
            }
            fMeterPeak[c] = peak;
            fMeterSquares[c] = sq;
        }
        fMeterFrames += frames;
        if (fMeterFrames < fRate / 60.0)
            return;
        sb_view(fTable, fViewValues);
        for (uint32_t c = 0; c < 2; ++c)
        {
            const uint32_t k = c < SB_CHANNELS ? c : 0;
            fViewValues[SB_VIEW_PEAK + c] = fMeterPeak[k];
            fViewValues[SB_VIEW_MS + c] = fMeterSquares[k] / fMeterFrames;
            fViewValues[SB_VIEW_CLIP + c] = fMeterPeak[k] >= 1.0 ? 1.0 : 0.0;
            fMeterPeak[c] = fMeterSquares[c] = 0.0;
        }
        fViewValues[SB_VIEW_RATE] = fRate;
        fMeterFrames = 0;
        fView.publish(fViewValues);
    }
#endif

    void render(float** outputs, uint32_t start, uint32_t stop)
    {
        while (start < stop)
        {
            const uint32_t n = stop - start < SB_MAX_BLOCK ? stop - start : SB_MAX_BLOCK;
            sb_render(fTable, fOut, n);
            sb_room(fTable, fMapTable, fOut, n);  // the Room parameters (render --room adds it so)
            for (uint32_t j = 0; j < n; ++j)
                for (uint32_t c = 0; c < SB_CHANNELS; ++c)
                    outputs[c][start + j] = fOut[j * SB_CHANNELS + c];
            start += n;
        }
    }

    void fillTables()
    {
        std::memset(fTable, 0, sizeof(fTable));
        std::memset(fMapTable, 0, sizeof(fMapTable));
        for (int k = 0; k < SB_N_BLOCK_ARRAYS; ++k)
        {
            fTable[k * SB_SLOTS] = (int64_t)(intptr_t)fBlock[k];
            for (int d = 0; d < SB_BLOCK_ARRAYS[k].ndim; ++d)
                fTable[k * SB_SLOTS + 1 + d] = SB_BLOCK_ARRAYS[k].dims[d];
        }
        fTable[SB_N_BLOCK_ARRAYS * SB_SLOTS] = SB_CHANNELS;
        fTable[SB_N_BLOCK_ARRAYS * SB_SLOTS + 1] = SB_MAX_BLOCK;
        for (int k = 0; k < SB_N_MAP_ARRAYS; ++k)
        {
            fMapTable[k * SB_SLOTS] = (int64_t)(intptr_t)fMap[k];
            for (int d = 0; d < SB_MAP_ARRAYS[k].ndim; ++d)
                fMapTable[k * SB_SLOTS + 1 + d] = SB_MAP_ARRAYS[k].dims[d];
        }
    }

    /* Whether ``value`` is a finite number, from its bits: DPF compiles the shell with -ffast-math, under
     * which std::isfinite is taken to be true (a NaN from a host's state came through it). */
    static bool isNumber(float value)
    {
        uint32_t bits;
        std::memcpy(&bits, &value, sizeof bits);
        return (bits & 0x7f800000u) != 0x7f800000u;
    }

    /* ``count`` elements of 8 bytes (at least one), zeroed, starting on a cache line: the voices side by
     * side read rows of 8 doubles, and a row that straddles two lines slows every vector load (27 % of
     * the lanes' time, measured; synth/arrays.py aligns the same arrays for play). The constructor's. */
    static uint64_t* lineAligned(int64_t count)
    {
        const size_t bytes = 8 * (size_t)(count > 0 ? count : 1);
        void* p = nullptr;
#ifdef _WIN32
        p = _aligned_malloc((bytes + 63) / 64 * 64, 64);  // Windows' C runtime has no posix_memalign
        if (p == nullptr)
            throw std::bad_alloc();
#else
        if (posix_memalign(&p, 64, (bytes + 63) / 64 * 64) != 0)
            throw std::bad_alloc();
#endif
        std::memset(p, 0, bytes);
        return static_cast<uint64_t*>(p);
    }

    static void freeAligned(void* p)
    {
#ifdef _WIN32
        _aligned_free(p);
#else
        std::free(p);
#endif
    }

    /* An array from its baked contents (NULL: zeros); ``count`` elements of 8 bytes. */
    static void fill(uint64_t* array, const void* init, int64_t count)
    {
        const size_t bytes = 8 * (size_t)count;
        if (init != nullptr)
            std::memcpy(array, init, bytes);
        else if (bytes > 0)
            std::memset(array, 0, bytes);
    }

    /* The instrument at rest at this rate: the baked arrays (at SB_BAKED_RATE), their rows computed for
     * ``rate`` by the compiled code (sb_rate), the host's parameters applied at the next block. */
    void loadRate(double rate)
    {
        fRate = 0.0;
        if (fCpuMissing != nullptr)
            return;  // none of the compiled code runs on a CPU it was not built for: silent
        for (int k = 0; k < SB_N_BLOCK_ARRAYS; ++k)
            fill(fBlock[k], SB_BLOCK_INIT[k], SB_BLOCK_ARRAYS[k].count);
        for (int k = 0; k < SB_N_MAP_ARRAYS; ++k)
            fill(fMap[k], SB_MAP_INIT[k], SB_MAP_ARRAYS[k].count);
        if (sb_rate(fTable, fMapTable, rate) != 0)
        {
            d_stderr2("singingbowl: a sample rate of %g Hz is outside %g to %g Hz: silent (the parameter "
                      "'Sample rate served' reads 0)", rate, SB_RATE_MIN, SB_RATE_MAX);
            return;
        }
        fRate = rate;
        fFresh = true;
        for (uint32_t i = 0; i < SB_N_PARAMS; ++i)
        {
            fSent[i] = SB_PARAMS[i].def;  // the baked instrument holds the defaults; the next block sends the rest
        }
    }

    uint64_t* fBlock[SB_N_BLOCK_ARRAYS];
    uint64_t* fMap[SB_N_MAP_ARRAYS];
    int64_t fTable[SB_TABLE_LEN];
    int64_t fMapTable[SB_MAP_TABLE_LEN];
    float* fOut;
    float fParams[SB_N_PARAMS];
    float fSent[SB_N_PARAMS];
    double fRate = 0.0;  // the rate served, Hz; 0: none (silent)
    const char* fCpuMissing = nullptr;  // a CPU feature the DSP object needs and this CPU lacks: silent
    bool fFresh = true;  // no block rendered since the instrument was loaded at this rate
#if SB_WITH_UI
    SbViewChannel fView;                // to the window (lock-free)
    double fViewValues[SB_VIEW_ALL];    // the audio thread's copy, published
    double fMeterPeak[2] = {0.0, 0.0};  // |x| since the last snapshot, per channel
    double fMeterSquares[2] = {0.0, 0.0};
    double fMeterFrames = 0.0;
#endif

    DISTRHO_DECLARE_NON_COPYABLE_WITH_LEAK_DETECTOR(SingingBowlPlugin)
};

Plugin* createPlugin()
{
    return new SingingBowlPlugin();
}

END_NAMESPACE_DISTRHO
