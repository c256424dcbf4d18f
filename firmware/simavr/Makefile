# SPDX-License-Identifier: MIT
# Builds the simavr harness (tofprox_simavr) with the emulated TMF8820 linked in.
# Needs: libsimavr-dev libsimavrparts1 libelf-dev pkg-config g++ (tools/setup.sh installs them).
BUILD ?= ../../build/simavr
EMU := ../emulator
CXX ?= g++
SIMAVR_CFLAGS := $(shell pkg-config --cflags simavr 2>/dev/null || echo -I/usr/include/simavr)
SIMAVR_LIBS := $(shell pkg-config --libs simavr 2>/dev/null || echo -lsimavr) -l:libelf.so.1 -lpthread -lutil
CXXFLAGS ?= -O2 -g -Wall -Wextra
CXXFLAGS += -std=c++14 -I$(EMU) -I. $(SIMAVR_CFLAGS)

SRCS := tofprox_simavr.cpp twi_bridge.cpp uart_bridge.cpp \
        $(EMU)/tmf8820_emulator.cpp $(EMU)/tmf8820_emulator_app.cpp $(EMU)/tmf8820_emulator_c.cpp
OBJS := $(patsubst %.cpp,$(BUILD)/%.o,$(notdir $(SRCS)))
HDRS := $(wildcard *.h) $(wildcard $(EMU)/*.h)

vpath %.cpp . $(EMU)

all: $(BUILD)/tofprox_simavr

$(BUILD)/tofprox_simavr: $(OBJS)
	$(CXX) -o $@ $^ $(SIMAVR_LIBS)

$(BUILD)/%.o: %.cpp $(HDRS) | $(BUILD)
	$(CXX) $(CXXFLAGS) -c $< -o $@

$(BUILD):
	mkdir -p $@

clean:
	rm -rf $(BUILD)

.PHONY: all clean
