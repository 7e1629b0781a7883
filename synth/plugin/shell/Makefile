#!/usr/bin/make -f
# Builds the plugin from the generated files beside this one (singingbowl_dsp.o, singingbowl_dsp.h,
# singingbowl_data.cpp: `singingbowl plugin build` writes them) with DPF (Debian: dpf-source).
# SB_UI=1 (the default) builds the window in (DGL with NanoVG on OpenGL; the LV2's DSP and window in one
# binary, the window reading the DSP's snapshot directly); SB_UI=0 the DSP-only plugin.
NAME = singingbowl
SB_UI ?= 1
FILES_DSP = SingingBowlPlugin.cpp singingbowl_data.cpp
ifeq ($(SB_UI),1)
FILES_UI = SingingBowlUI.cpp
endif
DPF_PATH ?= /usr/share/dpf
DPF_TARGET_DIR ?= $(CURDIR)/bin
DPF_BUILD_DIR ?= $(CURDIR)/obj
include $(DPF_PATH)/Makefile.plugins.mk
BUILD_CXX_FLAGS += -DSB_WITH_UI=$(SB_UI)
EXTRA_LIBS += $(CURDIR)/singingbowl_dsp.o -lm
# SB_TARGETS: the formats to build (a Windows build: vst3 clap)
ifneq ($(SB_TARGETS),)
TARGETS = $(SB_TARGETS)
else ifeq ($(SB_UI),1)
TARGETS = lv2 vst3 clap
else
TARGETS = lv2_dsp vst3 clap
endif
all: $(TARGETS)
