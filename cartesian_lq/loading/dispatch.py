"""Which format a description file is, told by its content, and reading it into a chain."""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from pathlib import Path

from lxml import etree

from ..errors import DescriptionFormatError, URDFNotFoundError, XacroError
from .chain import ChainModel

_XACRO_USE = re.compile(rb"\$\{|\$\((arg|find|env|optenv|eval|cwd)\b")
_XACRO_ELEMENT = re.compile(rb"<xacro:")
_XACRO_NAMESPACE = re.compile(rb"xmlns:xacro")


def description_format(path: str | Path) -> str:
    """``"urdf"``, ``"xacro"`` or ``"mjcf"``: what the file at ``path`` holds.

    Told by the content, not the name: the root element ``<mujoco>`` is MJCF; a
    ``<robot>`` root is xacro where the file's name ends in ``.xacro`` or its text uses
    xacro: ``${...}``, ``$(arg|find|...)``, or ``xacro:`` elements with the xacro
    namespace declared. Otherwise it is URDF: many exported URDFs keep the namespace
    declaration, or ``xacro:`` elements without it, which a URDF reader drops.

    Args:
        path: the file.

    Raises:
        URDFNotFoundError: no file at ``path``.
        DescriptionFormatError: the file is not XML, or its root is neither
            ``<robot>`` nor ``<mujoco>``.
    """
    path = Path(path)
    if not path.is_file():
        raise URDFNotFoundError(f"no description file at {path}")
    data = path.read_bytes()
    root = _root_tag(data)
    if root is None:
        raise DescriptionFormatError(
            f"{path} is not an arm description: not XML (a URDF, xacro or MJCF file is)"
        )
    if root == "mujoco":
        return "mjcf"
    if root == "robot":
        uses = _XACRO_USE.search(data) or (
            _XACRO_ELEMENT.search(data) and _XACRO_NAMESPACE.search(data)
        )
        xacro = path.suffix == ".xacro" or uses
        return "xacro" if xacro else "urdf"
    raise DescriptionFormatError(
        f"{path} is not an arm description: its root element is <{root}>, not <robot> "
        "(URDF, xacro) or <mujoco> (MJCF)"
    )


def _root_tag(data: bytes) -> str | None:
    """The local name of the first element of ``data``, or None if it is not XML."""
    try:
        for _, element in etree.iterparse(
            _Bytes(data), events=("start",), recover=True, huge_tree=True
        ):
            return etree.QName(element).localname
    except etree.LxmlError:
        return None
    return None


class _Bytes:
    """A file-like view of bytes for lxml's iterparse."""

    def __init__(self, data: bytes) -> None:
        self._data = data
        self._offset = 0

    def read(self, size: int = -1) -> bytes:
        end = len(self._data) if size < 0 else self._offset + size
        chunk = self._data[self._offset : end]
        self._offset += len(chunk)
        return chunk


def load_description(
    path: str | Path,
    *,
    tip: str | None = None,
    base: str | None = None,
    package_dirs: Sequence[str | Path] | None = None,
    locked_joints: Mapping[str, float] | None = None,
    xacro_args: Mapping[str, object] | None = None,
) -> ChainModel:
    """Read a URDF, xacro or MJCF file (:func:`description_format`) into its chain.

    Args:
        path: the description file.
        tip: tip link (MJCF: a body or site); default the tip rule's.
        base: base link (MJCF: a body); default the root.
        package_dirs: extra folders for ``package://`` URIs and ``$(find pkg)``.
        locked_joints: values [rad or m] of joints to lock, by name.
        xacro_args: values of a xacro file's ``xacro:arg`` arguments, by name.

    Raises:
        URDFNotFoundError, DescriptionFormatError, XacroError, PackageNotFoundError,
        URDFError, MJCFError, FrameNotFoundError, AmbiguousTipError, ChainError,
        CoupledJointsError: one line each, naming the problem.
    """
    kind = description_format(path)
    if kind == "mjcf":
        if xacro_args:
            raise XacroError(f"{path} is an MJCF file; xacro arguments apply to xacro files")
        from .mjcf import load_mjcf_chain

        return load_mjcf_chain(
            path, tip=tip, base=base, package_dirs=package_dirs, locked_joints=locked_joints
        )
    from .urdf import load_chain

    text = None
    if kind == "xacro":
        from .xacro import expand_xacro

        text = expand_xacro(path, xacro_args, package_dirs)
    elif xacro_args:
        raise XacroError(f"{path} is a plain URDF; xacro arguments apply to xacro files")
    return load_chain(
        path,
        tip=tip,
        base=base,
        package_dirs=package_dirs,
        locked_joints=locked_joints,
        text=text,
        description_format=kind,
    )
