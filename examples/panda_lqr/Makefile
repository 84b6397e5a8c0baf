# One linearised-MPC (finite-horizon LQR) step for the Franka Panda on serialdyn's C
# derivatives: `make run`.
PROGRAM = lqr
FRAMES = 
include ../panda.mk
