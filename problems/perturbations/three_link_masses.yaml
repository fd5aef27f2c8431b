# +-5 % on the masses of the free-floating three-link URDF robot, and on its momentum.
seed: 1
draws: 100
parameters:
  m_base_link: {uniform: 0.05, relative: true}
  m_link1: {uniform: 0.05, relative: true}
  m_link2: {uniform: 0.05, relative: true}
  m_link3: {uniform: 0.05, relative: true}
  p: {uniform: 0.05, relative: true}
