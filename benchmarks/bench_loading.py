"""``load_arm`` time on the Panda as a URDF, a xacro and an MJCF file.

The three files describe the same arm (example-robot-data's ``panda.urdf``):

* URDF: the file itself;
* xacro: the URDF made into a vendor-style package (``panda_bench_description``): a
  macro file whose every name takes a ``prefix`` argument, included by ``$(find)``
  from a ``robot.urdf.xacro`` that declares ``xacro:arg prefix``;
* MJCF: MuJoCo's own conversion of the URDF (visuals and collisions dropped, static
  bodies kept, inertias as written), saved by ``mj_saveLastXML``.

Each is loaded with every default (the tip rule chooses ``panda_hand_tcp`` and locks
the fingers) once cold, then ``--rounds`` times; the median and the fastest are
written with the machine to ``benchmarks/results/loading.json``. Run:
``python benchmarks/bench_loading.py [--rounds N] [--json FILE]``.
"""

from __future__ import annotations

import argparse
import datetime
import json
import statistics
import sys
import tempfile
import time
import warnings
from pathlib import Path

from lxml import etree

sys.path.insert(0, str(Path(__file__).parent))
from bench_step import machine_info

import cartesian_lq as cl
from cartesian_lq.loading import example_robot_data_dir

RESULTS = Path(__file__).parent / "results" / "loading.json"
PACKAGE = "panda_bench_description"


def panda_urdf() -> Path:
    """example-robot-data's Panda URDF."""
    return example_robot_data_dir() / "robots" / "panda_description" / "urdf" / "panda.urdf"


def write_xacro(folder: Path) -> Path:
    """The Panda as a xacro package under ``folder``; returns its ``robot.urdf.xacro``."""
    package = folder / PACKAGE
    (package / "urdf").mkdir(parents=True, exist_ok=True)
    (package / "package.xml").write_text(
        f'<?xml version="1.0"?><package format="3"><name>{PACKAGE}</name></package>'
    )
    root = etree.parse(str(panda_urdf())).getroot()
    for element in root.iter():
        for key in ("name", "link", "joint"):
            value = element.get(key)
            if element.tag in ("link", "joint", "parent", "child", "mimic") and value:
                element.set(key, "${prefix}" + value)
    macro = etree.Element("robot", nsmap={"xacro": "http://www.ros.org/wiki/xacro"})
    body = etree.SubElement(
        macro, "{http://www.ros.org/wiki/xacro}macro", name="panda", params="prefix"
    )
    for child in root:
        if isinstance(child.tag, str):
            body.append(child)
    (package / "urdf" / "panda_macro.xacro").write_bytes(etree.tostring(macro, pretty_print=True))
    top = package / "urdf" / "robot.urdf.xacro"
    top.write_text(
        '<?xml version="1.0"?>\n'
        '<robot name="panda" xmlns:xacro="http://www.ros.org/wiki/xacro">\n'
        '  <xacro:arg name="prefix" default=""/>\n'
        f'  <xacro:include filename="$(find {PACKAGE})/urdf/panda_macro.xacro"/>\n'
        '  <xacro:panda prefix="$(arg prefix)"/>\n'
        "</robot>\n"
    )
    return top


def write_mjcf(folder: Path) -> Path:
    """MuJoCo's conversion of the Panda URDF, saved as MJCF under ``folder``."""
    import mujoco

    root = etree.parse(str(panda_urdf())).getroot()
    for link in root.findall("link"):
        for element in link.findall("visual") + link.findall("collision"):
            link.remove(element)
    extension = etree.SubElement(root, "mujoco")
    etree.SubElement(
        extension,
        "compiler",
        discardvisual="true",
        balanceinertia="false",
        inertiafromgeom="false",
        fusestatic="false",
        angle="radian",
    )
    mujoco.MjModel.from_xml_string(etree.tostring(root, encoding="unicode"))
    path = folder / "panda.xml"
    mujoco.mj_saveLastXML(
        str(path), mujoco.MjModel.from_xml_string(etree.tostring(root, encoding="unicode"))
    )
    return path


def time_loads(source: Path, rounds: int, **options: object) -> dict[str, object]:
    """Cold, median and fastest ``load_arm`` time [ms] and what was loaded."""
    times = []
    for _ in range(rounds + 1):
        start = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            arm = cl.load_arm(source, **options)
        times.append(1e3 * (time.perf_counter() - start))
    return {
        "format": arm.chain.description_format,
        "tip": arm.tip,
        "nv": arm.nv,
        "locked_joints": sorted(arm.locked_joints),
        "first_ms": times[0],
        "median_ms": statistics.median(times[1:]),
        "fastest_ms": min(times[1:]),
        "rounds": rounds,
    }


def main(argv: list[str] | None = None) -> int:
    """Time the three loads and write the JSON report."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=20, help="timed loads per format")
    parser.add_argument("--json", type=Path, default=RESULTS, help="where to write")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        xacro = write_xacro(folder)
        mjcf = write_mjcf(folder)
        rows = {
            "urdf": time_loads(panda_urdf(), args.rounds),
            "xacro": time_loads(xacro, args.rounds, package_dirs=[folder]),
            "mjcf": time_loads(mjcf, args.rounds),
        }
    report = {
        "command": "python benchmarks/bench_loading.py " + " ".join(argv or sys.argv[1:]),
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "machine": machine_info(),
        "rows": rows,
    }
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(report, indent=2) + "\n")
    for name, row in rows.items():
        print(
            f"{name:6s} first {row['first_ms']:7.1f} ms  median {row['median_ms']:7.1f} ms  "
            f"fastest {row['fastest_ms']:7.1f} ms  tip {row['tip']} ({row['nv']} joints)"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
