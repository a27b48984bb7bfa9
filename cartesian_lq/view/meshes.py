"""The arm's visual model for meshcat: mesh files found, COLLADA files made drawable.

:func:`build_visual_model` resolves the URDF's mesh URIs as the loader resolves them and
leaves out, with a :class:`~cartesian_lq.errors.MeshWarning`, any mesh it cannot find;
:func:`split_dae_primitives` rewrites a COLLADA document so that meshcat draws every
material of it.
"""

from __future__ import annotations

import warnings
import xml.etree.ElementTree as ET
from copy import deepcopy
from pathlib import Path
from typing import TYPE_CHECKING

import pinocchio as pin
from lxml import etree

from ..errors import MeshWarning
from ..loading import resolve_package_uri

if TYPE_CHECKING:
    from ..arm import Arm

__all__ = ["build_visual_model", "split_dae_primitives"]


def _urdf_text(arm: Arm) -> str:
    xml = arm.urdf_xml
    return xml.decode("utf-8") if isinstance(xml, bytes) else str(xml)


def _resolve_mesh(uri: str, arm: Arm) -> Path | None:
    found = resolve_package_uri(uri, list(arm.package_dirs))
    if found is not None:
        return found.resolve()
    if "://" not in uri:
        relative = arm.urdf_path.parent / uri
        if relative.exists():
            return relative.resolve()
    return None


def build_visual_model(arm: Arm) -> pin.GeometryModel:
    """The visual GeometryModel of the arm's (reduced) Pinocchio model.

    Mesh URIs (``package://``, ``file://``, absolute, or relative to the URDF file) are
    resolved against ``arm.package_dirs``; a ``<visual>`` whose mesh file cannot be found
    is left out with a :class:`MeshWarning`. If Pinocchio still cannot read the meshes
    (a corrupt file), every mesh is left out with a warning and only primitive shapes
    are drawn. Never raises for a mesh problem.

    Args:
        arm: the arm whose URDF's visuals are read (its model is not modified).
    """
    root = ET.fromstring(_urdf_text(arm))
    missing: list[str] = []
    for link in root.iter("link"):
        for visual in list(link.findall("visual")):
            mesh = visual.find("geometry/mesh")
            if mesh is None:
                continue
            uri = mesh.get("filename", "")
            path = _resolve_mesh(uri, arm)
            if path is None:
                missing.append(f"{link.get('name')}: {uri}")
                link.remove(visual)
            else:
                mesh.set("filename", str(path))
    if missing:
        warnings.warn(
            f"{arm.name}: {len(missing)} visual mesh file(s) not found, drawn without "
            f"them: {'; '.join(missing)} (searched {list(arm.package_dirs)})",
            MeshWarning,
            stacklevel=3,
        )
    text = ET.tostring(root, encoding="unicode")
    package_dirs = list(arm.package_dirs)
    try:
        return pin.buildGeomFromUrdfString(arm.model, text, pin.VISUAL, package_dirs=package_dirs)
    except (ValueError, RuntimeError) as error:
        for link in root.iter("link"):
            for visual in list(link.findall("visual")):
                if visual.find("geometry/mesh") is not None:
                    link.remove(visual)
        warnings.warn(
            f"{arm.name}: Pinocchio could not read the visual meshes ({error}); "
            "drawing primitive shapes only",
            MeshWarning,
            stacklevel=3,
        )
        text = ET.tostring(root, encoding="unicode")
        return pin.buildGeomFromUrdfString(arm.model, text, pin.VISUAL, package_dirs=package_dirs)


_DAE_PRIMITIVES = (
    "triangles",
    "polylist",
    "polygons",
    "lines",
    "linestrips",
    "trifans",
    "tristrips",
)


def split_dae_primitives(text: str) -> str:
    """Rewrite a COLLADA document so that every ``<geometry>`` has one primitive group.

    meshcat 0.3.2's viewer merges the meshes of a DAE file into one geometry with one
    material group per mesh; a mesh with several primitive groups (one per material,
    e.g. example-robot-data's UR5) then loses the materials of all but one group and
    is partly not drawn. Each such geometry becomes one geometry per group (ids
    suffixed ``__part<k>``), instanced at the same nodes with the same materials.
    Documents without such geometries are returned unchanged.

    Args:
        text: the COLLADA document.
    """
    try:
        root = etree.fromstring(text.encode("utf-8"))
    except etree.XMLSyntaxError:
        return text

    def local(element: etree._Element) -> str:
        return etree.QName(element).localname if isinstance(element.tag, str) else ""

    split: dict[str, list[str]] = {}
    for library in [e for e in root.iter() if local(e) == "library_geometries"]:
        for geometry in [g for g in library if local(g) == "geometry"]:
            mesh = next((c for c in geometry if local(c) == "mesh"), None)
            if mesh is None:
                continue
            count = sum(local(c) in _DAE_PRIMITIVES for c in mesh)
            if count < 2 or not geometry.get("id"):
                continue
            position = library.index(geometry)
            parts = []
            for k in range(count):
                part = deepcopy(geometry)
                part_mesh = next(c for c in part if local(c) == "mesh")
                groups = [c for c in part_mesh if local(c) in _DAE_PRIMITIVES]
                for index, group in enumerate(groups):
                    if index != k:
                        part_mesh.remove(group)
                ids = {e.get("id") for e in part.iter() if e.get("id")}
                suffix = f"__part{k}"
                for element in part.iter():
                    if element.get("id"):
                        element.set("id", element.get("id") + suffix)
                    reference = element.get("source")
                    if reference and reference.startswith("#") and reference[1:] in ids:
                        element.set("source", reference + suffix)
                library.insert(position + 1 + k, part)
                parts.append(part.get("id"))
            split[geometry.get("id")] = parts
            library.remove(geometry)
    if not split:
        return text
    for instance in [e for e in root.iter() if local(e) == "instance_geometry"]:
        part_ids = split.get(instance.get("url", "")[1:])
        if part_ids is None:
            continue
        parent = instance.getparent()
        position = parent.index(instance)
        for k, part_id in enumerate(part_ids):
            copy = deepcopy(instance)
            copy.set("url", "#" + part_id)
            parent.insert(position + 1 + k, copy)
        parent.remove(instance)
    return etree.tostring(root, xml_declaration=True, encoding="utf-8").decode("utf-8")
