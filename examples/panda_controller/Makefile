# Computed-torque control of the Franka Panda at 1 kHz on serialdyn's C: `make run`.
PROGRAM = controller
FRAMES = 
include ../panda.mk
