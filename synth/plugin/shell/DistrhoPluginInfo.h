/* The plugin's description for DPF (DISTRHO Plugin Framework): an instrument, MIDI in, stereo out. */
#ifndef DISTRHO_PLUGIN_INFO_H_INCLUDED
#define DISTRHO_PLUGIN_INFO_H_INCLUDED

#include "singingbowl_dsp.h"

/* no DISTRHO_PLUGIN_BRAND: DPF writes it into the LV2 TTL as MOD's mod:brand and mod:label, which lv2_validate
   reports as undefined properties without MOD's ontology (the maker is the plugin's getMaker()) */
#define DISTRHO_PLUGIN_NAME  "Singing Bowl"
#define DISTRHO_PLUGIN_URI   "urn:singingbowl:instrument"
#define DISTRHO_PLUGIN_CLAP_ID "org.singingbowl.instrument"
#define DISTRHO_PLUGIN_BRAND_ID Sbwl
#define DISTRHO_PLUGIN_UNIQUE_ID Sbw1

/* the window (SingingBowlUI.cpp, DPF's DGL with NanoVG): `singingbowl plugin build --no-ui` leaves it out */
#ifndef SB_WITH_UI
#define SB_WITH_UI 1
#endif
#define DISTRHO_PLUGIN_HAS_UI          SB_WITH_UI
#if SB_WITH_UI
#define DISTRHO_UI_USE_NANOVG          1
#define DISTRHO_UI_USER_RESIZABLE      1
#define DISTRHO_PLUGIN_WANT_DIRECT_ACCESS 1  /* the window reads the DSP's snapshot in the same process */
#define DISTRHO_UI_DEFAULT_WIDTH       SB_UI_WIDTH   /* singingbowl.synth.plugin.window */
#define DISTRHO_UI_DEFAULT_HEIGHT      SB_UI_HEIGHT
#define DISTRHO_UI_URI                 DISTRHO_PLUGIN_URI "#UI"
#endif
#define DISTRHO_PLUGIN_IS_RT_SAFE      1
#define DISTRHO_PLUGIN_IS_SYNTH        1
#define DISTRHO_PLUGIN_NUM_INPUTS      0
#define DISTRHO_PLUGIN_NUM_OUTPUTS     SB_CHANNELS
#define DISTRHO_PLUGIN_WANT_MIDI_INPUT 1
#define DISTRHO_PLUGIN_WANT_LATENCY    0
#define DISTRHO_PLUGIN_WANT_PROGRAMS   1
#define DISTRHO_PLUGIN_WANT_STATE      0
#define DISTRHO_PLUGIN_WANT_TIMEPOS    0

#define DISTRHO_PLUGIN_LV2_CATEGORY    "lv2:InstrumentPlugin"
#define DISTRHO_PLUGIN_VST3_CATEGORIES "Instrument|Synth|Stereo"
#define DISTRHO_PLUGIN_CLAP_FEATURES   "instrument", "synthesizer", "stereo"

#endif
