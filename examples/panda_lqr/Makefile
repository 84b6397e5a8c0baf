# One linearised-MPC (finite-horizon LQR) step for the Franka Panda on serialdyn's C
# derivatives: `make run`. $(BUILD)/panda.h and panda.c come from the Panda's URDF
# (example-robot-data).

PYTHON ?= python3
URDF ?= $(shell $(PYTHON) -c "import importlib.metadata as m; print(m.distribution('example-robot-data').locate_file('cmeel.prefix/share/example-robot-data/robots/panda_description/urdf/panda.urdf'))")
BUILD ?= build
CFLAGS ?= -std=c99 -O2 -Wall -Wextra -pedantic -Werror

.PHONY: run clean

run: $(BUILD)/lqr
	$(BUILD)/lqr

$(BUILD)/lqr: lqr.c $(BUILD)/panda.c
	$(CC) $(CFLAGS) -I$(BUILD) -o $@ lqr.c $(BUILD)/panda.c -lm

$(BUILD)/panda.c:
	$(PYTHON) -c "import serialdyn as sd; sd.generate_c(sd.derive(sd.from_urdf('$(URDF)', tip='panda_hand')), '$(BUILD)', 'panda', functions=['gravity', 'forward_dynamics', 'forward_dynamics_derivatives'])"

clean:
	rm -rf $(BUILD)
