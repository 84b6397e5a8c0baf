# Computed-torque control of the Franka Panda at 1 kHz on serialdyn's C: `make run`.
FRAMES =
include ../panda.mk
