"""Run by franka-sim's own interpreter (not imported by the tests): the simulator's models.

``python franka_sim_model.py FOLDER`` writes into FOLDER, from the FR3 description that
franka-sim ships (``franka_sim/models/fr3.urdf``), two files:

* ``fr3.urdf``: the description without its visual and collision elements (the meshes
  it names are not installed), for the controller's model;
* ``fr3.xml``: the MuJoCo model the server loads through ``FR3_MJCF``, compiled from
  that URDF with the fixed links kept and every joint given armature 0.1 kg m² and
  damping 1 N m s/rad (without armature the wrist's 5.6e-7 kg m² joint is unstable in
  the simulator's idle hold). The URDF's Coulomb friction (0.2 N m) stays.

It prints the armature and damping it wrote, as JSON, for the test to use.
"""

import json
import re
import sys
from pathlib import Path

import franka_sim
import mujoco

ARMATURE = 0.1
DAMPING = 1.0


def main(folder: Path) -> None:
    source = Path(franka_sim.__file__).parent / "models" / "fr3.urdf"
    text = source.read_text()
    text = re.sub(r"<visual\b.*?</visual>", "", text, flags=re.S)
    text = re.sub(r"<collision\b.*?</collision>", "", text, flags=re.S)
    (folder / "fr3.urdf").write_text(text)
    compiler = '<mujoco><compiler discardvisual="true" fusestatic="false"/></mujoco>'
    spec = mujoco.MjSpec.from_string(re.sub(r"(<robot [^>]*>)", r"\1" + compiler, text, count=1))
    for joint in spec.joints:
        joint.armature = ARMATURE
        joint.damping = DAMPING
    spec.compile()  # fails here, not in the server, if the model is not usable
    (folder / "fr3.xml").write_text(spec.to_xml())
    print(json.dumps({"armature": ARMATURE, "damping": DAMPING, "source": str(source)}))


if __name__ == "__main__":
    main(Path(sys.argv[1]))
