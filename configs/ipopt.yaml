# Settings of the IPOPT minimum-energy planner (nhplan settings ipopt prints all of them).
N: 100            # control intervals
degree: 0         # piecewise-constant controls
integrator: rk4
M: 4              # RK4 steps per interval
expand: auto      # expanded where there are state or path constraints (src_constrained)
ipopt:
  print_level: 0
