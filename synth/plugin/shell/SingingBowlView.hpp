/*
 * The channel from the plugin's DSP to its window: a lock-free snapshot (a sequence lock).
 *
 * The DSP, on the audio thread, writes what the window draws (sb_view's array: the voices' sticks and
 * mode patterns; the output's peak and mean square since the last snapshot) about 60 times a second,
 * and only while a window is open (``windows`` > 0). It never waits: it makes the sequence odd, writes,
 * and makes it even. The window, on its own thread, copies the values and takes the copy only when the
 * sequence was even and the same before and after (else it tries again at its next frame): it never
 * locks, waits on or writes the DSP's arrays. Every value is a relaxed atomic, so that neither side
 * reads a torn number.
 */
#ifndef SINGINGBOWL_VIEW_HPP_INCLUDED
#define SINGINGBOWL_VIEW_HPP_INCLUDED

#include "singingbowl_dsp.h"

#include <atomic>
#include <cstdint>

/* after sb_view's values: the output since the last snapshot (per channel: peak |x|, mean square, whether a
 * sample reached full scale), and the rate served (Hz, 0: none) */
enum { SB_VIEW_PEAK = SB_VIEW_LEN, SB_VIEW_MS = SB_VIEW_PEAK + 2, SB_VIEW_CLIP = SB_VIEW_MS + 2,
       SB_VIEW_RATE = SB_VIEW_CLIP + 2, SB_VIEW_ALL = SB_VIEW_RATE + 1 };

struct SbViewChannel
{
    std::atomic<uint32_t> sequence{0};  // odd while the DSP writes
    std::atomic<int> windows{0};        // windows open: the DSP writes only while there is one
    std::atomic<double> values[SB_VIEW_ALL];

    /* the DSP's side: the values in ``from`` published */
    void publish(const double* from)
    {
        const uint32_t s = sequence.load(std::memory_order_relaxed);
        sequence.store(s + 1, std::memory_order_relaxed);
        std::atomic_thread_fence(std::memory_order_release);
        for (int k = 0; k < SB_VIEW_ALL; ++k)
            values[k].store(from[k], std::memory_order_relaxed);
        sequence.store(s + 2, std::memory_order_release);
    }

    /* the window's side: a consistent copy into ``to`` and its sequence number, or false (the DSP was
     * writing: try at the next frame) */
    bool read(double* to, uint32_t& seen) const
    {
        const uint32_t before = sequence.load(std::memory_order_acquire);
        if (before & 1u)
            return false;
        for (int k = 0; k < SB_VIEW_ALL; ++k)
            to[k] = values[k].load(std::memory_order_relaxed);
        std::atomic_thread_fence(std::memory_order_acquire);
        if (sequence.load(std::memory_order_relaxed) != before)
            return false;
        seen = before;
        return true;
    }
};

/* what the window asks of the plugin instance (DPF's direct access: the same process) */
class SbViewSource
{
public:
    virtual SbViewChannel& viewChannel() = 0;

protected:
    virtual ~SbViewSource() {}
};

#endif
