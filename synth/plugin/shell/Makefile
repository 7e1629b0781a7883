#!/usr/bin/make -f
# Builds the plugin from the generated files beside this one (singingbowl_dsp.o, singingbowl_dsp.h,
# singingbowl_data.cpp: `singingbowl plugin build` writes them) with DPF (Debian: dpf-source).
NAME = singingbowl
FILES_DSP = SingingBowlPlugin.cpp singingbowl_data.cpp
DPF_PATH ?= /usr/share/dpf
DPF_TARGET_DIR ?= $(CURDIR)/bin
DPF_BUILD_DIR ?= $(CURDIR)/obj
include $(DPF_PATH)/Makefile.plugins.mk
EXTRA_LIBS += $(CURDIR)/singingbowl_dsp.o -lm
TARGETS = lv2_dsp vst3 clap
all: $(TARGETS)
