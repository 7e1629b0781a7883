/*
 * The plugin's window (DPF's DGL with NanoVG): the bowl seen from above and the controls a player reaches for.
 *
 * - The bowl view: each sounding voice's rim drawn to scale (its bowl's radius; a 5 cm bar gives the
 *   scale), its rim bent by the mode pair that carries most of its energy, (n,0), turned as the voice's
 *   modal state turns it (antinodes: filled dots, nodes: rings), and its stick at the contact angle,
 *   outside or inside the rim (bright on the rim, grey lifted).
 * - The controls: every host parameter, from the generated table (SB_PARAMS: names, units, ranges,
 *   lists, toggles, which a player reaches for first): a drag moves one (Shift or Ctrl: ten times finer),
 *   the wheel steps it, a double-click puts it back to its default, a click steps a list or flips a toggle;
 *   the host's automation moves them (parameterChanged).
 * - Meters: the output's peak and RMS per channel (dBFS) with a clip mark (held 2 s; a click clears it),
 *   the voices sounding, and a warning when the host's sample rate is one the plugin does not serve.
 * - Resizable by the host and by its corner, keeping its proportions; drawn at the host's scale factor.
 *
 * What it shows of the DSP comes through SbViewChannel (SingingBowlView.hpp): the window copies a
 * snapshot the DSP publishes and never locks, waits on or writes the DSP's arrays.
 */
#include "DistrhoUI.hpp"
#include "DistrhoPlugin.hpp"

#include "SingingBowlView.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>

START_NAMESPACE_DISTRHO

namespace {

/* the layout at scale 1 (the generated SB_UI_*, from singingbowl.synth.plugin.window); everything scales with the
 * width */
const float kWidth = SB_UI_WIDTH, kHeight = SB_UI_HEIGHT;
const float kViewX = SB_UI_VIEW_X, kViewY = SB_UI_VIEW_Y, kViewSize = SB_UI_VIEW_SIZE;  // the bowl, from above
const float kMeterX = SB_UI_METER_X, kMeterY = SB_UI_METER_Y, kMeterW = SB_UI_METER_W, kMeterH = SB_UI_METER_H;
const float kPlayerX = SB_UI_PLAYER_X, kPlayerY = SB_UI_PLAYER_Y, kPlayerW = SB_UI_PLAYER_W, kPlayerRow = SB_UI_PLAYER_ROW;
const float kMoreX = SB_UI_MORE_X, kMoreY = SB_UI_MORE_Y, kMoreW = SB_UI_MORE_W, kMoreRow = SB_UI_MORE_ROW;
const float kCorner = SB_UI_CORNER;  // the resize corner
const double kMeterFloorDb = -60.0;
const double kClipHoldS = 2.0;

const float kVoiceColours[8][3] = {
    {0.95f, 0.72f, 0.33f}, {0.45f, 0.78f, 0.95f}, {0.62f, 0.90f, 0.45f}, {0.95f, 0.50f, 0.55f},
    {0.78f, 0.62f, 0.98f}, {0.98f, 0.88f, 0.40f}, {0.40f, 0.92f, 0.80f}, {0.98f, 0.62f, 0.30f},
};

struct Box { float x, y, w, h; bool has(double px, double py) const { return px >= x && px < x + w && py >= y && py < y + h; } };

double clampd(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

}  // namespace

class SingingBowlUI : public UI
{
public:
    SingingBowlUI()
        : UI(DISTRHO_UI_DEFAULT_WIDTH, DISTRHO_UI_DEFAULT_HEIGHT)
    {
        loadSharedResources();  // DPF's own sans-serif font
        for (uint32_t i = 0; i < SB_N_PARAMS; ++i)
            fValues[i] = SB_PARAMS[i].def;
        std::memset(fView, 0, sizeof fView);
        layoutControls();
        const double scale = getScaleFactor();
        const uint w = (uint)(kWidth * scale), h = (uint)(kHeight * scale);
        setGeometryConstraints((uint)(kWidth * 0.6 * scale), (uint)(kHeight * 0.6 * scale), true, false);
        if (scale != 1.0)
            setSize(w, h);
        if (void* ptr = getPluginInstancePointer())
            if (SbViewSource* source = dynamic_cast<SbViewSource*>(static_cast<Plugin*>(ptr)))
            {
                fChannel = &source->viewChannel();
                fChannel->windows.fetch_add(1, std::memory_order_relaxed);
            }
    }

    ~SingingBowlUI() override
    {
        if (fChannel != nullptr)
            fChannel->windows.fetch_sub(1, std::memory_order_relaxed);
    }

protected:
    /* -- from the host ------------------------------------------------------------------------------- */

    void parameterChanged(uint32_t index, float value) override
    {
        if (index >= SB_N_PARAMS || fValues[index] == value)
            return;
        fValues[index] = value;
        repaint();
    }

    void programLoaded(uint32_t) override { repaint(); }  // its values come as parameter changes

    void sampleRateChanged(double) override { repaint(); }

    void uiIdle() override
    {
        if (fChannel == nullptr)
            return;
        double values[SB_VIEW_ALL];
        uint32_t seen = 0;
        if (!fChannel->read(values, seen) || seen == fSeen)
            return;
        fSeen = seen;
        std::memcpy(fView, values, sizeof fView);
        fHaveView = true;
        // the meters' ballistics: the peak falls 20 dB/s, the RMS is smoothed over 0.3 s, a clip holds 2 s
        const double dt = 1.0 / 30.0;
        for (int c = 0; c < 2; ++c)
        {
            const double peakDb = toDb(fView[SB_VIEW_PEAK + c]);
            fPeakDb[c] = peakDb > fPeakDb[c] ? peakDb : fPeakDb[c] - 20.0 * dt;
            const double ms = fView[SB_VIEW_MS + c];
            fMs[c] += (ms - fMs[c]) * (1.0 - std::exp(-dt / 0.3));
            if (fView[SB_VIEW_CLIP + c] > 0.5)
                fClipLeft[c] = kClipHoldS;
            else if (fClipLeft[c] > 0.0)
                fClipLeft[c] -= dt;
        }
        repaint();
    }

    /* -- drawing -------------------------------------------------------------------------------------- */

    void onNanoDisplay() override
    {
        fScale = getWidth() / kWidth;
        beginPath();
        rect(0, 0, getWidth(), getHeight());
        fillColor(30, 30, 34);
        fill();
        fontFace(NANOVG_DEJAVU_SANS_TTF);
        drawHeader();
        drawBowl();
        drawMeters();
        for (int k = 0; k < fControlCount; ++k)
            drawControl(fControls[k]);
        drawCorner();
    }

    /* -- the mouse ------------------------------------------------------------------------------------ */

    bool onMouse(const MouseEvent& ev) override
    {
        const double x = ev.pos.getX() / fScale, y = ev.pos.getY() / fScale;
        if (ev.button != kMouseButtonLeft)
            return false;
        if (!ev.press)
        {
            if (fDrag >= 0)
                editParameter(fControls[fDrag].param, false);
            fDrag = -1;
            fResizing = false;
            return true;
        }
        if (x >= kWidth - kCorner && y >= kHeight - kCorner)
        {
            fResizing = true;
            fResizeFrom[0] = ev.pos.getX();
            fResizeFrom[1] = getWidth();
            return true;
        }
        if (Box{kMeterX, kMeterY, kMeterW, SB_UI_CLIP_H}.has(x, y))
        {
            fClipLeft[0] = fClipLeft[1] = 0.0;  // a click on the clip marks clears them
            repaint();
            return true;
        }
        const int k = controlAt(x, y);
        if (k < 0)
            return false;
        const Control& c = fControls[k];
        const SbParam& d = SB_PARAMS[c.param];
        const bool twice = k == fLastPress && ev.time - fLastPressTime < 400;
        fLastPress = k;
        fLastPressTime = ev.time;
        if (twice)
        {
            change(c.param, d.def);  // a double-click: the default
            fLastPress = -1;
            return true;
        }
        if (d.is_toggle)
        {
            change(c.param, fValues[c.param] > 0.5f ? d.min : d.max);
            return true;
        }
        if (d.n_labels > 0)
        {
            // a list: the left part steps back, the rest forward
            const bool back = x < c.bar.x + c.bar.w * 0.3f;
            step(c.param, back ? -1 : 1);
            return true;
        }
        fDrag = k;
        fDragFine = (ev.mod & (kModifierShift | kModifierControl)) != 0;
        editParameter(c.param, true);
        if (c.bar.has(x, y) && !fDragFine)
            setNormalised(c.param, (x - c.bar.x) / c.bar.w, false);  // a press on the bar jumps there
        fDragFrom = x;
        fDragNorm = normalised(c.param);
        return true;
    }

    bool onMotion(const MotionEvent& ev) override
    {
        if (fResizing)
        {
            const double w = clampd(fResizeFrom[1] + ev.pos.getX() - fResizeFrom[0], kWidth * 0.6 * getScaleFactor(),
                                    kWidth * 3.0 * getScaleFactor());
            setSize((uint)w, (uint)(w * kHeight / kWidth));
            return true;
        }
        if (fDrag < 0)
            return false;
        const Control& c = fControls[fDrag];
        const double x = ev.pos.getX() / fScale;
        const double fine = (ev.mod & (kModifierShift | kModifierControl)) != 0 ? 0.1 : 1.0;
        if ((fine < 1.0) != fDragFine)
        {
            // the modifier came or went: go on from here at the new rate
            fDragFine = fine < 1.0;
            fDragFrom = x;
            fDragNorm = normalised(c.param);
        }
        setNormalised(c.param, fDragNorm + (x - fDragFrom) / c.bar.w * fine, false);
        return true;
    }

    bool onScroll(const ScrollEvent& ev) override
    {
        const int k = controlAt(ev.pos.getX() / fScale, ev.pos.getY() / fScale);
        if (k < 0)
            return false;
        const Control& c = fControls[k];
        const SbParam& d = SB_PARAMS[c.param];
        const double dy = ev.delta.getY() != 0.0 ? ev.delta.getY() : ev.delta.getX();
        const int dir = dy > 0.0 ? 1 : -1;
        if (d.n_labels > 0 || d.is_integer || d.is_toggle)
            step(c.param, dir);
        else
        {
            editParameter(c.param, true);
            const double fine = (ev.mod & (kModifierShift | kModifierControl)) != 0 ? 0.001 : 0.01;
            setNormalised(c.param, normalised(c.param) + dir * fine, false);
            editParameter(c.param, false);
        }
        return true;
    }

private:
    struct Control { uint32_t param; Box cell, bar; bool player; };

    void layoutControls()
    {
        fControlCount = 0;
        int players = 0, others = 0;
        for (uint32_t i = 0; i < SB_N_PARAMS; ++i)
        {
            Control& c = fControls[fControlCount++];
            c.param = i;
            c.player = SB_PARAMS[i].is_player != 0;
            if (c.player)
            {
                const float y = kPlayerY + kPlayerRow * players++;
                c.cell = Box{kPlayerX, y, kPlayerW, kPlayerRow - 5.0f};
                c.bar = Box{kPlayerX + SB_UI_PLAYER_BAR_X, y + SB_UI_PLAYER_BAR_Y, SB_UI_PLAYER_BAR_W, SB_UI_PLAYER_BAR_H};
            }
            else
            {
                const float x = kMoreX + kMoreW * (others % 3), y = kMoreY + kMoreRow * (others / 3);
                ++others;
                c.cell = Box{x, y, kMoreW - 12.0f, kMoreRow - 8.0f};
                c.bar = Box{x + SB_UI_MORE_BAR_X, y + SB_UI_MORE_BAR_Y, SB_UI_MORE_BAR_W, SB_UI_MORE_BAR_H};
            }
        }
    }

    int controlAt(double x, double y) const
    {
        for (int k = 0; k < fControlCount; ++k)
            if (fControls[k].cell.has(x, y))
                return k;
        return -1;
    }

    /* a parameter's value in [0, 1] along its control (log where the table says so) */
    double normalised(uint32_t i) const
    {
        const SbParam& d = SB_PARAMS[i];
        const double v = clampd(fValues[i], d.min, d.max);
        if (d.max <= d.min)
            return 0.0;
        if (d.is_log && d.min > 0.0f)
            return std::log(v / d.min) / std::log((double)d.max / d.min);
        return (v - d.min) / ((double)d.max - d.min);
    }

    void setNormalised(uint32_t i, double u, bool edit)
    {
        const SbParam& d = SB_PARAMS[i];
        u = clampd(u, 0.0, 1.0);
        double v = d.is_log && d.min > 0.0f ? d.min * std::pow((double)d.max / d.min, u) : d.min + u * ((double)d.max - d.min);
        if (d.is_integer)
            v = std::floor(v + 0.5);
        if (edit)
            change(i, (float)v);
        else if ((float)v != fValues[i])
        {
            fValues[i] = (float)v;
            setParameterValue(i, (float)v);
            repaint();
        }
    }

    void step(uint32_t i, int dir)
    {
        const SbParam& d = SB_PARAMS[i];
        double v = std::floor(fValues[i] + 0.5) + dir;
        if (d.n_labels > 0)  // a list goes round
            v = v > d.max ? d.min : (v < d.min ? d.max : v);
        change(i, (float)clampd(v, d.min, d.max));
    }

    /* one change, as a gesture the host can record */
    void change(uint32_t i, float v)
    {
        editParameter(i, true);
        fValues[i] = v;
        setParameterValue(i, v);
        editParameter(i, false);
        repaint();
    }

    static double toDb(double x) { return x > 1e-10 ? 20.0 * std::log10(x) : -200.0; }

    void label(float x, float y, const char* s, int align, float size, float r, float g, float b, float a = 1.0f)
    {
        if (s == nullptr || s[0] == '\0')
            return;
        fontSize(size * fScale);
        textAlign(align);
        fillColor(r, g, b, a);
        NanoVG::text(x * fScale, y * fScale, s, nullptr);
    }

    void formatValue(uint32_t i, char* out, size_t size) const
    {
        const SbParam& d = SB_PARAMS[i];
        const float v = fValues[i];
        if (d.n_labels > 0)
        {
            const int k = (int)clampd(std::floor(v + 0.5), 0, d.n_labels - 1);
            std::snprintf(out, size, "%s", d.labels[k]);
        }
        else if (d.is_toggle)
            std::snprintf(out, size, "%s", v > 0.5f ? d.on_label : d.off_label);
        else if (v == 0.0f && d.zero_label[0] != '\0')
            std::snprintf(out, size, "%s", d.zero_label);
        else
        {
            const double range = d.max - d.min;
            const int digits = d.is_integer ? 0 : (range >= 100.0 ? 1 : (range >= 10.0 ? 2 : 3));
            std::snprintf(out, size, "%.*f %s", digits, (double)v, d.unit);
        }
    }

    void drawHeader()
    {
        label(16, 27, DISTRHO_PLUGIN_NAME, ALIGN_LEFT | ALIGN_BASELINE, 20, 0.93f, 0.86f, 0.66f);
        char line[160];
        const double hostRate = getSampleRate();
        if (fHaveView && fView[SB_VIEW_RATE] <= 0.0)
        {
            if (const char* missing = sb_cpu_missing())
                std::snprintf(line, sizeof line, "built for %s: this CPU lacks %s: silent", SB_CPU_LEVEL, missing);
            else
                std::snprintf(line, sizeof line, "%.0f Hz is outside the %.0f to %.0f kHz it plays at: silent",
                              hostRate, SB_RATE_MIN / 1000.0, SB_RATE_MAX / 1000.0);
            label(kWidth - 16, 27, line, ALIGN_RIGHT | ALIGN_BASELINE, 14, 1.0f, 0.55f, 0.3f);
            return;
        }
        const int sounding = fHaveView ? (int)fView[SB_VG_SOUNDING] : 0;
        std::snprintf(line, sizeof line, "%s  \xc2\xb7  %d of %d voice%s sounding  \xc2\xb7  %.1f kHz",
                      SB_PARAMS[0].n_labels > 0
                          ? SB_PARAMS[0].labels[(int)clampd(std::floor(fValues[0] + 0.5), 0, SB_PARAMS[0].n_labels - 1)]
                          : "",
                      sounding, SB_VOICES, SB_VOICES == 1 ? "" : "s", hostRate / 1000.0);
        label(kWidth - 16, 27, line, ALIGN_RIGHT | ALIGN_BASELINE, 14, 0.75f, 0.75f, 0.78f);
    }

    const double* voice(int v) const { return fView + SB_VIEW_GLOBAL + v * SB_VIEW_FIELDS; }

    void drawBowl()
    {
        const float s = fScale;
        beginPath();
        roundedRect(kViewX * s, kViewY * s, kViewSize * s, kViewSize * s, 8 * s);
        fillColor(SB_UI_VIEW_BG);
        fill();
        const float cx = (kViewX + kViewSize / 2) * s, cy = (kViewY + kViewSize / 2) * s;
        // the scale: the largest rim of the sounding voices (or of the voices at rest) fills 70 % of the view
        double fit = 0.0;
        bool any = false;
        for (int v = 0; v < SB_VOICES; ++v)
            if (fHaveView && voice(v)[SB_VF_ACTIVE] > 0.5)
                any = true;
        for (int v = 0; v < SB_VOICES; ++v)
        {
            const double* p = voice(v);
            if (fHaveView && (!any || p[SB_VF_ACTIVE] > 0.5) && p[SB_VF_RADIUS_M] > fit)
                fit = p[SB_VF_RADIUS_M];
        }
        if (fit <= 0.0)
            fit = 0.1;
        const double pxPerM = 0.35 * kViewSize * s / fit;
        // a 5 cm bar
        beginPath();
        moveTo((kViewX + 14) * s, (kViewY + kViewSize - 14) * s);
        lineTo((kViewX + 14) * s + 0.05 * pxPerM, (kViewY + kViewSize - 14) * s);
        strokeColor(0.6f, 0.6f, 0.62f);
        strokeWidth(2 * s);
        stroke();
        label(kViewX + 14, kViewY + kViewSize - 20, "5 cm", ALIGN_LEFT | ALIGN_BASELINE, 11, 0.6f, 0.6f, 0.62f);
        if (!any)
        {
            // nothing sounds: the bowl at rest, dim
            const double radius = fHaveView ? voice(0)[SB_VF_RADIUS_M] : fit;
            beginPath();
            circle(cx, cy, radius * pxPerM);
            strokeColor(0.78f, 0.70f, 0.48f, 0.45f);
            strokeWidth(3 * s);
            stroke();
            label(kViewX + kViewSize / 2, kViewY + kViewSize / 2 + 5, fHaveView ? "play a note" : "waiting for the DSP",
                 ALIGN_CENTER | ALIGN_BASELINE, 13, 0.55f, 0.55f, 0.58f);
            return;
        }
        int shown = 0, loudest = -1;
        double loudestDb = -1e9;
        for (int v = 0; v < SB_VOICES; ++v)
        {
            const double* p = voice(v);
            if (p[SB_VF_ACTIVE] < 0.5)
                continue;
            const float* col = kVoiceColours[shown++ % 8];
            if (p[SB_VF_LEVEL_DB] > loudestDb)
            {
                loudestDb = p[SB_VF_LEVEL_DB];
                loudest = v;
            }
            const double R = p[SB_VF_RADIUS_M] * pxPerM;
            const int n = (int)(p[SB_VF_ORDER] > 0.5 ? p[SB_VF_ORDER] : 2.0);
            const double phi = p[SB_VF_PATTERN_RAD];
            // the bend: about 0 to 7 % of the radius over 80 dB of the voice's energy
            const double level = clampd((p[SB_VF_LEVEL_DB] + 90.0) / 80.0, 0.0, 1.0);
            const double bend = 0.07 * R * level;
            beginPath();
            for (int j = 0; j <= 180; ++j)
            {
                const double th = 2.0 * M_PI * j / 180.0;
                const double r = R + bend * std::cos(n * (th - phi));
                const float px = cx + r * std::cos(th), py = cy - r * std::sin(th);
                if (j == 0)
                    moveTo(px, py);
                else
                    lineTo(px, py);
            }
            closePath();
            strokeColor(col[0], col[1], col[2], 0.35f + 0.6f * (float)level);
            strokeWidth(2.5f * s);
            stroke();
            // antinodes (filled) and nodes (rings) of the (n,0) pattern
            for (int k = 0; k < 2 * n; ++k)
            {
                const double a = phi + k * M_PI / n, b = a + 0.5 * M_PI / n;
                const double ra = R + bend * (k % 2 == 0 ? 1.0 : -1.0);
                beginPath();
                circle(cx + ra * std::cos(a), cy - ra * std::sin(a), 3.5f * s);
                fillColor(col[0], col[1], col[2], 0.9f);
                fill();
                beginPath();
                circle(cx + R * std::cos(b), cy - R * std::sin(b), 3.0f * s);
                strokeColor(col[0], col[1], col[2], 0.6f);
                strokeWidth(1.2f * s);
                stroke();
            }
            // the stick at the contact angle, outside or inside
            const double side = p[SB_VF_SIDE] >= 0.0 ? 1.0 : -1.0;
            const bool onRim = p[SB_VF_ON_RIM] > 0.5;
            const double rs = R + side * (onRim ? 9.0 : 22.0) * s;
            const double th = p[SB_VF_CONTACT_RAD];
            beginPath();
            circle(cx + rs * std::cos(th), cy - rs * std::sin(th), 7.0f * s);
            if (onRim)
                fillColor(col[0], col[1], col[2], 1.0f);
            else
                fillColor(0.5f, 0.5f, 0.52f, 0.9f);
            fill();
        }
        if (loudest >= 0)
        {
            const double* p = voice(loudest);
            char line[120];
            std::snprintf(line, sizeof line, "%s, %s  \xc2\xb7  (%d,0)  \xc2\xb7  %.1f N  %.2f m/s",
                          p[SB_VF_ON_RIM] > 0.5 ? "rubbing" : (p[SB_VF_PRESSED] > 0.5 ? "pressing" : "ringing"),
                          p[SB_VF_SIDE] >= 0.0 ? "outside" : "inside", (int)p[SB_VF_ORDER], p[SB_VF_FORCE_N],
                          std::fabs(p[SB_VF_SPEED_M_S]));
            label(kViewX + 12, kViewY + 20, line, ALIGN_LEFT | ALIGN_BASELINE, 12, 0.8f, 0.8f, 0.82f);
        }
    }

    void drawMeters()
    {
        const float s = fScale;
        const float barW = SB_UI_METER_BAR_W, gap = SB_UI_METER_GAP, top = kMeterY + SB_UI_CLIP_H + 8.0f;
        const float height = kMeterH - SB_UI_CLIP_H - 8.0f;
        for (int c = 0; c < 2; ++c)
        {
            const float x = kMeterX + 4.0f + c * (barW + gap);
            beginPath();
            rect(x * s, top * s, barW * s, height * s);
            fillColor(SB_UI_METER_BG);
            fill();
            const double rmsDb = toDb(std::sqrt(fMs[c] > 0.0 ? fMs[c] : 0.0));
            const double u = clampd((rmsDb - kMeterFloorDb) / -kMeterFloorDb, 0.0, 1.0);
            beginPath();
            rect(x * s, (top + height * (1.0 - u)) * s, barW * s, height * u * s);
            fillColor(u > 0.9 ? 0.95f : 0.35f, u > 0.9 ? 0.75f : 0.78f, 0.35f);
            fill();
            const double pu = clampd((fPeakDb[c] - kMeterFloorDb) / -kMeterFloorDb, 0.0, 1.0);
            beginPath();
            rect(x * s, (top + height * (1.0 - pu)) * s - 1.0f * s, barW * s, 2.0f * s);
            fillColor(0.95f, 0.95f, 0.95f);
            fill();
            // the clip mark
            beginPath();
            roundedRect(x * s, kMeterY * s, barW * s, SB_UI_CLIP_H * s, 3 * s);
            if (fClipLeft[c] > 0.0)
                fillColor(0.9f, 0.15f, 0.15f);
            else
                fillColor(50, 50, 56);
            fill();
            label(x + barW / 2, top + height + 14, c == 0 ? "L" : "R", ALIGN_CENTER | ALIGN_BASELINE, 11, 0.7f, 0.7f, 0.72f);
        }
        const double ticks[5] = {0.0, -6.0, -12.0, -24.0, -48.0};
        for (double t : ticks)
        {
            const float y = top + height * (float)(t / kMeterFloorDb);
            char tick[8];
            std::snprintf(tick, sizeof tick, "%.0f", t);
            label(kMeterX + kMeterW, y + 4, tick, ALIGN_RIGHT | ALIGN_BASELINE, 10, 0.55f, 0.55f, 0.58f);
        }
    }

    void drawControl(const Control& c)
    {
        const float s = fScale;
        const SbParam& d = SB_PARAMS[c.param];
        const bool active = fDrag >= 0 && fControls[fDrag].param == c.param;
        beginPath();
        roundedRect(c.cell.x * s, c.cell.y * s, c.cell.w * s, c.cell.h * s, 5 * s);
        fillColor(active ? 52 : 40, active ? 50 : 40, active ? 44 : 46);
        fill();
        char value[96];
        formatValue(c.param, value, sizeof value);
        const float nameY = c.player ? c.cell.y + c.cell.h / 2 + 5 : c.cell.y + 17;
        label(c.cell.x + 10, nameY, d.name, ALIGN_LEFT | ALIGN_BASELINE, c.player ? 14 : 12, 0.88f, 0.88f, 0.9f);
        label(c.cell.x + c.cell.w - 10, nameY, value, ALIGN_RIGHT | ALIGN_BASELINE, c.player ? 14 : 12, 0.93f, 0.80f,
             0.52f);
        if (d.n_labels > 0)
        {
            // a list: its position among the choices, and arrows
            const float n = (float)d.n_labels, k = (float)clampd(std::floor(fValues[c.param] + 0.5), 0, n - 1);
            beginPath();
            roundedRect(c.bar.x * s, c.bar.y * s, c.bar.w * s, c.bar.h * s, c.bar.h * 0.5f * s);
            fillColor(28, 28, 32);
            fill();
            beginPath();
            roundedRect((c.bar.x + c.bar.w * k / n) * s, c.bar.y * s, c.bar.w / n * s, c.bar.h * s, c.bar.h * 0.5f * s);
            fillColor(SB_UI_BAR_FILL);
            fill();
            return;
        }
        if (d.is_toggle)
        {
            const bool on = fValues[c.param] > 0.5f;
            for (int half = 0; half < 2; ++half)
            {
                beginPath();
                roundedRect((c.bar.x + half * c.bar.w / 2) * s, c.bar.y * s, c.bar.w / 2 * s, c.bar.h * s, 3 * s);
                if ((half == 1) == on)
                    fillColor(SB_UI_BAR_FILL);
                else
                    fillColor(28, 28, 32);
                fill();
            }
            return;
        }
        const double u = normalised(c.param);
        beginPath();
        roundedRect(c.bar.x * s, c.bar.y * s, c.bar.w * s, c.bar.h * s, c.bar.h * 0.5f * s);
        fillColor(28, 28, 32);
        fill();
        beginPath();
        roundedRect(c.bar.x * s, c.bar.y * s, (float)(c.bar.w * u) * s, c.bar.h * s, c.bar.h * 0.5f * s);
        fillColor(SB_UI_BAR_FILL);
        fill();
        beginPath();
        circle((c.bar.x + c.bar.w * (float)u) * s, (c.bar.y + c.bar.h / 2) * s, (c.bar.h * 0.5f + 2.0f) * s);
        fillColor(0.95f, 0.90f, 0.80f);
        fill();
    }

    void drawCorner()
    {
        const float s = fScale;
        beginPath();
        for (int k = 1; k <= 3; ++k)
        {
            moveTo((kWidth - 4.0f * k) * s, (kHeight - 2.0f) * s);
            lineTo((kWidth - 2.0f) * s, (kHeight - 4.0f * k) * s);
        }
        strokeColor(0.5f, 0.5f, 0.55f);
        strokeWidth(1.2f * s);
        stroke();
    }

    SbViewChannel* fChannel = nullptr;
    double fView[SB_VIEW_ALL];
    bool fHaveView = false;
    uint32_t fSeen = 1;  // odd: no snapshot taken yet
    float fValues[SB_N_PARAMS];
    Control fControls[SB_N_PARAMS];
    int fControlCount = 0;
    float fScale = 1.0f;
    int fDrag = -1;  // the control being dragged
    bool fDragFine = false;
    double fDragFrom = 0.0, fDragNorm = 0.0;
    int fLastPress = -1;
    uint fLastPressTime = 0;
    bool fResizing = false;
    double fResizeFrom[2] = {0.0, 0.0};
    double fPeakDb[2] = {-200.0, -200.0};
    double fMs[2] = {0.0, 0.0};
    double fClipLeft[2] = {0.0, 0.0};

    DISTRHO_DECLARE_NON_COPYABLE_WITH_LEAK_DETECTOR(SingingBowlUI)
};

UI* createUI()
{
    return new SingingBowlUI();
}

END_NAMESPACE_DISTRHO
