"""Where ROS packages are: ``package://pkg/...`` URIs and xacro's ``$(find pkg)``.

A description names files of ROS packages; no ROS installation is needed to find them.
The folders searched, in this order (:func:`package_search_dirs`): the caller's
``package_dirs``, the folders of ``ROS_PACKAGE_PATH`` (ROS 1), the ``share`` folder of
each prefix of ``AMENT_PREFIX_PATH`` (ROS 2), and example-robot-data's ``share``
folder. A folder may be a package itself (named like it, or with a ``package.xml``
naming it) or hold packages (``folder/pkg``, or a subfolder whose ``package.xml``
names it).
"""

from __future__ import annotations

import importlib.metadata
import os
import re
from collections.abc import Sequence
from pathlib import Path

from ..errors import PackageNotFoundError, URDFNotFoundError

_PACKAGE_NAME = re.compile(r"<name>\s*([^<\s]+)\s*</name>")


def example_robot_data_dir() -> Path:
    """Return the folder that holds example-robot-data's ``robots/`` tree.

    The ``example-robot-data`` wheel ships its files under
    ``cmeel.prefix/share/example-robot-data`` and has no Python loader; its
    ``package://example-robot-data/...`` URIs resolve against the ``share`` folder
    above the returned one.

    Raises:
        URDFNotFoundError: the distribution is not installed.
    """
    try:
        distribution = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as error:
        raise URDFNotFoundError(
            "example-robot-data is not installed; `pip install example-robot-data`"
        ) from error
    folder = Path(str(distribution.locate_file("cmeel.prefix/share/example-robot-data")))
    if not (folder / "robots").is_dir():
        raise URDFNotFoundError(f"example-robot-data has no robots folder at {folder}")
    return folder


def environment_package_dirs() -> list[str]:
    """The folders of ``ROS_PACKAGE_PATH`` and the ``share`` folders of ``AMENT_PREFIX_PATH``."""
    folders = [p for p in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if p]
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    folders += [str(Path(prefix) / "share") for prefix in prefixes]
    return folders


def default_package_dirs(extra: Sequence[str | Path] | None = None) -> list[str]:
    """Folders against which ``package://`` URIs resolve, user folders first.

    Args:
        extra: the caller's folders, searched first.

    Returns:
        ``extra``, then :func:`environment_package_dirs`, then example-robot-data's
        ``share`` folder (when installed), each once.
    """
    folders = [str(Path(p).expanduser()) for p in (extra or ())]
    folders += environment_package_dirs()
    try:
        folders.append(str(example_robot_data_dir().parent))
    except URDFNotFoundError:
        pass
    return list(dict.fromkeys(folders))


def _declared_name(folder: Path) -> str | None:
    try:
        match = _PACKAGE_NAME.search((folder / "package.xml").read_text(errors="replace"))
    except OSError:
        return None
    return match.group(1) if match else None


def package_folder(name: str, package_dirs: Sequence[str | Path]) -> Path | None:
    """The folder of the ROS package ``name`` among ``package_dirs``, or None.

    Args:
        name: the package's name.
        package_dirs: folders that are packages or hold packages (see the module
            docstring).
    """
    for entry in package_dirs:
        folder = Path(entry)
        if not folder.is_dir():
            continue
        if folder.name == name or _declared_name(folder) == name:
            return folder
        if (folder / name).is_dir():
            return folder / name
        for child in sorted(folder.iterdir()):
            if child.is_dir() and _declared_name(child) == name:
                return child
    return None


def find_package(name: str, package_dirs: Sequence[str | Path], what: str) -> Path:
    """The folder of the ROS package ``name``, or a one-line PackageNotFoundError.

    Args:
        name: the package's name.
        package_dirs: the folders searched, in order.
        what: who needs it, for the message (e.g. ``"xacro arm.urdf.xacro"``).

    Raises:
        PackageNotFoundError: no folder holds the package; the message names it and
            says how to give its folder.
    """
    folder = package_folder(name, package_dirs)
    if folder is None:
        raise PackageNotFoundError(
            f"{what} needs the ROS package {name!r}, which is in none of the "
            f"{len(package_dirs)} package folders searched; give the folder that holds it "
            "with package_dirs= (--package-dir on the command line), ROS_PACKAGE_PATH or "
            "AMENT_PREFIX_PATH",
            name,
        )
    return folder


def resolve_package_uri(uri: str, package_dirs: Sequence[str]) -> Path | None:
    """Return the file a ``package://`` (or ``file://``, or plain) URI names, or None.

    Args:
        uri: the URI.
        package_dirs: folders that are packages or hold packages.
    """
    if uri.startswith("package://"):
        relative = uri[len("package://") :]
        for folder in package_dirs:
            candidate = Path(folder) / relative
            if candidate.exists():
                return candidate
        name, _, rest = relative.partition("/")
        package = package_folder(name, package_dirs)
        if package is not None and (package / rest).exists():
            return package / rest
        return None
    path = Path(uri[len("file://") :] if uri.startswith("file://") else uri)
    return path if path.exists() else None
