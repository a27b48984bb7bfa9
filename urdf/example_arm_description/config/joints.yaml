# Each arm joint: its origin in the parent link, its axis, range [rad], effort [N m],
# speed [rad/s] and viscous friction [N m s/rad]; each link's mass [kg], centre of
# mass [m] and principal inertias [kg m^2]. example_arm.xml says the same in MJCF.
joint_1: {xyz: "0 0 0.1", axis: "0 0 1", lower: -2.9, upper: 2.9, effort: 40, velocity: 2.0, damping: 0.5}
joint_2: {xyz: "0 0 0.1", axis: "0 1 0", lower: -2.0, upper: 2.0, effort: 40, velocity: 2.0, damping: 0.5}
joint_3: {xyz: "0 0 0.3", axis: "0 1 0", lower: -0.2, upper: 2.6, effort: 40, velocity: 2.0, damping: 0.5}
joint_4: {xyz: "0 0 0.25", axis: "0 0 1", lower: -2.9, upper: 2.9, effort: 10, velocity: 3.0, damping: 0.1}
joint_5: {xyz: "0 0 0.05", axis: "0 1 0", lower: -2.0, upper: 2.0, effort: 10, velocity: 3.0, damping: 0.1}
joint_6: {xyz: "0 0 0.05", axis: "0 0 1", lower: -2.9, upper: 2.9, effort: 10, velocity: 3.0, damping: 0.1}
link_1: {mass: 2.0, com: "0 0 0.05", inertia: "0.006 0.006 0.004"}
link_2: {mass: 1.5, com: "0 0 0.15", inertia: "0.012 0.012 0.002"}
link_3: {mass: 1.0, com: "0 0 0.12", inertia: "0.006 0.006 0.001"}
link_4: {mass: 0.4, com: "0 0 0.02", inertia: "0.0004 0.0004 0.0003"}
link_5: {mass: 0.3, com: "0 0 0.02", inertia: "0.0003 0.0003 0.0002"}
link_6: {mass: 0.2, com: "0 0 0.01", inertia: "0.0001 0.0001 0.0001"}
