# Operational-space control of the Franka Panda's hand at 1 kHz on serialdyn's C: `make run`.
# $(BUILD)/panda.h and $(BUILD)/panda.c are derived from the Panda's URDF (example-robot-data),
# with the hand's pose, Jacobian and J' dtheta (--frame panda_hand).

PYTHON ?= python3
SERIALDYN ?= serialdyn
URDF ?= $(shell $(PYTHON) -c "import importlib.metadata as m; print(m.distribution('example-robot-data').locate_file('cmeel.prefix/share/example-robot-data/robots/panda_description/urdf/panda.urdf'))")
BUILD ?= build
CFLAGS ?= -std=c99 -O2 -Wall -Wextra -pedantic -Werror

.PHONY: run clean

run: $(BUILD)/controller
	$(BUILD)/controller

$(BUILD)/controller: controller.c $(BUILD)/panda.c
	$(CC) $(CFLAGS) -I$(BUILD) -o $@ controller.c $(BUILD)/panda.c -lm

$(BUILD)/panda.c:
	$(SERIALDYN) derive "$(URDF)" --tip panda_hand --frame panda_hand --out $(BUILD) --name panda

clean:
	rm -rf $(BUILD)
