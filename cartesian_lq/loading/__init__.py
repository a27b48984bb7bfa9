"""Descriptions → one serial chain: URDF, xacro and MJCF files, the tip rule, the SRDF.

* :mod:`.urdf`: a URDF read by yourdfpy, built by Pinocchio, reduced to the chain;
* :mod:`.xacro`: a xacro file expanded by the ``xacro`` package, then read as a URDF;
* :mod:`.mjcf`: an MJCF file built by Pinocchio's MJCF parser, its drive read;
* :mod:`.tip`: the tip rule, one for every format;
* :mod:`.packages`: where ``package://`` URIs and ``$(find pkg)`` lead;
* :mod:`.srdf`: a named rest configuration from the SRDF next to a URDF;
* :mod:`.report`: what ``cartesian-lq inspect`` reports of a description.

:func:`load_description` reads any of the three formats, told apart by their content.
"""

from .chain import DESCRIPTION_FORMATS, ChainModel, reduce_to_chain
from .dispatch import description_format, load_description
from .packages import (
    default_package_dirs,
    environment_package_dirs,
    example_robot_data_dir,
    find_package,
    package_folder,
    resolve_package_uri,
)
from .srdf import SRDF_PREFERRED_STATES, read_srdf_state, srdf_files
from .tip import (
    TIP_NAMES,
    TOOL_JOINT_WORDS,
    ArmBranch,
    TipChoice,
    Tree,
    TreeJoint,
    choose_tip,
    is_tool_joint,
    tip_name_rank,
)
from .urdf import (
    CONTINUOUS_RANGE_RAD,
    MOVABLE_JOINT_TYPES,
    UNSUPPORTED_JOINT_TYPES,
    default_tip,
    find_chain,
    load_chain,
    read_urdf,
    resolve_tip,
    unresolved_files,
    urdf_tree,
)

__all__ = [
    "CONTINUOUS_RANGE_RAD",
    "DESCRIPTION_FORMATS",
    "MOVABLE_JOINT_TYPES",
    "SRDF_PREFERRED_STATES",
    "TIP_NAMES",
    "TOOL_JOINT_WORDS",
    "UNSUPPORTED_JOINT_TYPES",
    "ArmBranch",
    "ChainModel",
    "TipChoice",
    "Tree",
    "TreeJoint",
    "choose_tip",
    "default_package_dirs",
    "default_tip",
    "description_format",
    "environment_package_dirs",
    "example_robot_data_dir",
    "find_chain",
    "find_package",
    "is_tool_joint",
    "load_chain",
    "load_description",
    "package_folder",
    "read_srdf_state",
    "read_urdf",
    "reduce_to_chain",
    "resolve_package_uri",
    "resolve_tip",
    "srdf_files",
    "tip_name_rank",
    "unresolved_files",
    "urdf_tree",
]
