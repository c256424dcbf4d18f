# SPDX-License-Identifier: MIT
# Host-compiled C++ tests of the firmware libraries (doctest, g++ with sanitizers).
#
#   make -C tests/firmware -j2        build every suite and helper program
#   make -C tests/firmware run        build, then run every suite
#   make -C tests/firmware list       print the suites and programs found
#
# Rules (generic; nothing to edit when a suite is added):
# - Every directory tests/firmware/<suite>/ holding test_*.cpp is one suite, built into
#   build/tests-firmware/bin/test_<suite> from: its test_*.cpp, its other .cpp files (support code,
#   unless they define main), every .cpp under firmware/lib/ and firmware/emulator/ that does not
#   include Arduino.h, and tests/firmware/doctest_main.cpp unless the suite brings its own doctest
#   main (DOCTEST_CONFIG_IMPLEMENT in one of its files).
# - A non-test .cpp in a suite directory that defines `int main(` is a helper program, built into
#   build/tests-firmware/bin/<name> (e.g. protocol/echo_device.cpp). It links the sources of the
#   firmware/lib folders named on a line `// program-libs: a b` in it, else all library sources.
# - One object file per source under build/tests-firmware/obj/, with header dependencies.

ROOT := $(abspath $(CURDIR)/../..)
OUT := $(ROOT)/build/tests-firmware
OBJ := $(OUT)/obj
BIN := $(OUT)/bin

CXX ?= g++
ifeq ($(CXX),c++)
CXX := g++
endif
SAN := -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
CXXFLAGS := -std=c++14 -O1 -g -Wall -Wextra -Werror $(SAN)
LDFLAGS := $(SAN)

LIB_DIRS := $(patsubst %/,%,$(wildcard $(ROOT)/firmware/lib/*/))
INCLUDES := $(addprefix -I,$(LIB_DIRS) $(wildcard $(ROOT)/firmware/lib/*/src) $(ROOT)/firmware/emulator \
              $(CURDIR)) -isystem /usr/include/doctest

# Library sources: everything under firmware/lib and firmware/emulator, minus Arduino-only files.
ALL_LIB_SRC := $(shell find $(ROOT)/firmware/lib $(ROOT)/firmware/emulator -name '*.cpp' 2>/dev/null | sort)
ARDUINO_SRC := $(if $(ALL_LIB_SRC),$(shell grep -l -E '^\s*\#\s*include\s*[<"]Arduino\.h[>"]' $(ALL_LIB_SRC)))
LIB_SRC := $(filter-out $(ARDUINO_SRC),$(ALL_LIB_SRC))
LIB_OBJ := $(patsubst $(ROOT)/%.cpp,$(OBJ)/%.o,$(LIB_SRC))
MAIN_OBJ := $(OBJ)/tests/firmware/doctest_main.o

SUITE_DIRS := $(sort $(patsubst %/,%,$(dir $(wildcard $(CURDIR)/*/test_*.cpp))))
SUITES := $(notdir $(SUITE_DIRS))
SUITE_BINS := $(addprefix $(BIN)/test_,$(SUITES))

OTHER_SRC := $(filter-out $(wildcard $(CURDIR)/*/test_*.cpp),$(wildcard $(CURDIR)/*/*.cpp))
PROGRAM_SRC := $(if $(OTHER_SRC),$(shell grep -l -E '^int main\b' $(OTHER_SRC)))
PROGRAMS := $(basename $(notdir $(PROGRAM_SRC)))
PROGRAM_BINS := $(addprefix $(BIN)/,$(PROGRAMS))

.PHONY: all run list clean
.DELETE_ON_ERROR:
all: $(SUITE_BINS) $(PROGRAM_BINS)

# $(1) = suite name
define SUITE_RULES
$(1)_SRC := $$(filter-out $(PROGRAM_SRC),$$(wildcard $(CURDIR)/$(1)/*.cpp))
$(1)_OBJ := $$(patsubst $(ROOT)/%.cpp,$(OBJ)/%.o,$$($(1)_SRC))
$(1)_OWN_MAIN := $$(if $$(shell grep -l DOCTEST_CONFIG_IMPLEMENT $$($(1)_SRC)),yes,)
$(BIN)/test_$(1): $$($(1)_OBJ) $(LIB_OBJ) $$(if $$($(1)_OWN_MAIN),,$(MAIN_OBJ))
	@mkdir -p $$(@D)
	$$(CXX) $$^ $(LDFLAGS) -o $$@
endef
$(foreach s,$(SUITES),$(eval $(call SUITE_RULES,$(s))))

# $(1) = program source
program_libs = $(strip $(shell sed -n 's|^// program-libs:||p' $(1)))
program_lib_obj = $(if $(program_libs),$(filter $(addprefix $(OBJ)/firmware/lib/,$(addsuffix /%,$(program_libs))),$(LIB_OBJ)),$(LIB_OBJ))
define PROGRAM_RULES
$(BIN)/$(basename $(notdir $(1))): $(patsubst $(ROOT)/%.cpp,$(OBJ)/%.o,$(1)) $(call program_lib_obj,$(1))
	@mkdir -p $$(@D)
	$$(CXX) $$^ $(LDFLAGS) -o $$@
endef
$(foreach p,$(PROGRAM_SRC),$(eval $(call PROGRAM_RULES,$(p))))

$(OBJ)/%.o: $(ROOT)/%.cpp
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS) $(INCLUDES) -I$(dir $<) -MMD -MP -c $< -o $@

run: all
	@status=0; for t in $(SUITE_BINS); do echo "== $$t"; $$t || status=1; done; exit $$status

list:
	@echo "suites: $(SUITES)"
	@echo "programs: $(PROGRAMS)"
	@echo "library sources: $(patsubst $(ROOT)/%,%,$(LIB_SRC))"

clean:
	rm -rf $(OUT)

-include $(shell find $(OBJ) -name '*.d' 2>/dev/null)
