# The car's wheelbase known to +-5 % and a start 1 cm / 0.01 rad off (seeded).
seed: 1
draws: 100
parameters:
  L: {uniform: 0.05, relative: true}
initial_state: {x: {normal: 0.01}, y: {normal: 0.01}, theta: {normal: 0.01}}
