# Masses [kg], centres of mass [m] and principal inertias [kg m^2] of the acme6 links.
links:
  base_link: {mass: 4.0, com: [0.0, 0.0, 0.05], inertia: [0.0072, 0.0072, 0.0100]}
  link_1: {mass: 3.7, com: [0.0, 0.0, 0.0], inertia: [0.0103, 0.0103, 0.0067]}
  link_2: {mass: 7.0, com: [0.0, 0.0, 0.175], inertia: [0.0790, 0.0790, 0.0120]}
  link_3: {mass: 2.5, com: [0.0, 0.0, 0.15], inertia: [0.0210, 0.0210, 0.0040]}
  link_4: {mass: 1.2, com: [0.0, 0.04, 0.0], inertia: [0.0022, 0.0019, 0.0022]}
  link_5: {mass: 1.2, com: [0.0, 0.0, 0.04], inertia: [0.0022, 0.0022, 0.0019]}
  link_6: {mass: 0.25, com: [0.0, 0.02, 0.0], inertia: [0.00009, 0.00011, 0.00009]}
