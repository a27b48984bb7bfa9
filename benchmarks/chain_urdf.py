"""A generated spatial n-link serial chain URDF, for benchmarks at any size."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def chain_urdf(links: int, seed: int = 0) -> str:
    """URDF text of an n-link serial chain: revolute joints about alternating y, z axes.

    Links are 0.1-0.3 m long along x (first link along z), 0.5-3 kg uniform rods, with
    effort limits that shrink towards the tip and a little viscous damping.
    """
    rng = np.random.default_rng(seed)
    lengths = rng.uniform(0.1, 0.3, links)
    masses = np.linspace(3.0, 0.5, links)
    parts = ['<?xml version="1.0"?>', f'<robot name="chain{links}">', '<link name="base_link"/>']
    parent = "base_link"
    offset = "0 0 0.1"
    for i in range(links):
        length, mass = lengths[i], masses[i]
        axis = "0 1 0" if i % 2 else "0 0 1"
        inertia = mass * length**2 / 12.0
        small = 1e-4 * mass
        effort = 20.0 + 400.0 * (links - i) / links
        parts.append(
            f'<link name="link{i}"><inertial><origin xyz="{length / 2} 0 0"/>'
            f'<mass value="{mass}"/><inertia ixx="{small}" ixy="0" ixz="0" iyy="{inertia}" '
            f'iyz="0" izz="{inertia}"/></inertial></link>'
        )
        parts.append(
            f'<joint name="joint{i}" type="revolute"><parent link="{parent}"/>'
            f'<child link="link{i}"/><origin xyz="{offset}" rpy="0 0 0"/>'
            f'<axis xyz="{axis}"/><limit lower="-2.9" upper="2.9" effort="{effort:.1f}" '
            f'velocity="3"/><dynamics damping="0.1"/></joint>'
        )
        parent = f"link{i}"
        offset = f"{length} 0 0"
    parts.append('<link name="tip"/>')
    parts.append(
        f'<joint name="tip_joint" type="fixed"><parent link="{parent}"/><child link="tip"/>'
        f'<origin xyz="{lengths[-1]} 0 0"/></joint>'
    )
    parts.append("</robot>")
    return "\n".join(parts)


def write_chain(links: int, folder: str | Path, seed: int = 0) -> Path:
    """Write :func:`chain_urdf` to ``folder/chain<links>.urdf`` and return the path."""
    path = Path(folder) / f"chain{links}.urdf"
    path.write_text(chain_urdf(links, seed))
    return path
