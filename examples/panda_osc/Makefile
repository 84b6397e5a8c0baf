# Operational-space control of the Franka Panda's hand at 1 kHz on serialdyn's C: `make run`.
# The hand's pose, Jacobian and J' dtheta come along (--frame panda_hand).
PROGRAM = controller
FRAMES = --frame panda_hand
include ../panda.mk
