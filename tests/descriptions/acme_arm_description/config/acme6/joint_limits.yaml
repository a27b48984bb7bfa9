# Joint kinematics and limits of the acme6: origin [m], axis, range [rad], effort [N m].
joints:
  joint_1: {parent: base_link, child: link_1, xyz: "0 0 0.15", axis: "0 0 1", lower: -2.9, upper: 2.9, effort: 150.0, velocity: 3.0}
  joint_2: {parent: link_1, child: link_2, xyz: "0 0.12 0", axis: "0 1 0", lower: -2.5, upper: 0.5, effort: 150.0, velocity: 3.0}
  joint_3: {parent: link_2, child: link_3, xyz: "0 -0.1 0.35", axis: "0 1 0", lower: -0.5, upper: 2.8, effort: 150.0, velocity: 3.0}
  joint_4: {parent: link_3, child: link_4, xyz: "0 0 0.3", axis: "0 1 0", lower: -2.9, upper: 2.9, effort: 28.0, velocity: 3.0}
  joint_5: {parent: link_4, child: link_5, xyz: "0 0.09 0", axis: "0 0 1", lower: -1.0, upper: 2.6, effort: 28.0, velocity: 3.0}
  joint_6: {parent: link_5, child: link_6, xyz: "0 0 0.09", axis: "0 1 0", lower: -2.9, upper: 2.9, effort: 28.0, velocity: 3.0}
