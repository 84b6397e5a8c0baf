# The build the Panda examples share: $(BUILD)/panda.h and $(BUILD)/panda.c derived from the
# Panda's URDF (example-robot-data) with serialdyn, then $(PROGRAM).c linked against them.
# A Makefile sets PROGRAM and FRAMES (serialdyn derive options for frames, may be empty) and
# includes this.

PYTHON ?= python3
SERIALDYN ?= serialdyn
URDF ?= $(shell $(PYTHON) -c "import importlib.metadata as m; print(m.distribution('example-robot-data').locate_file('cmeel.prefix/share/example-robot-data/robots/panda_description/urdf/panda.urdf'))")
BUILD ?= build
CFLAGS ?= -std=c99 -O2 -Wall -Wextra -pedantic -Werror

.PHONY: run clean

run: $(BUILD)/$(PROGRAM)
	$(BUILD)/$(PROGRAM)

$(BUILD)/$(PROGRAM): $(PROGRAM).c $(wildcard ../*.h) $(BUILD)/panda.c
	$(CC) $(CFLAGS) -I$(BUILD) -I.. -o $@ $(PROGRAM).c $(BUILD)/panda.c -lm

$(BUILD)/panda.c:
	$(SERIALDYN) derive "$(URDF)" --tip panda_hand $(FRAMES) --out $(BUILD) --name panda

clean:
	rm -rf $(BUILD)
