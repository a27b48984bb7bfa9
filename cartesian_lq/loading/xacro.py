"""xacro files expanded to URDF text, with no ROS installation.

The expansion is the ``xacro`` package's own (the ROS tool, published on PyPI with
PyYAML as its only dependency): includes, macros with arguments, properties,
``xacro:arg`` with ``$(arg name)``, YAML parameter files (``xacro.load_yaml``). What
ROS would look up is looked up here instead: ``$(find pkg)`` is the package's folder
among :func:`cartesian_lq.loading.packages.default_package_dirs` (the caller's
``package_dirs``, ``ROS_PACKAGE_PATH``, ``AMENT_PREFIX_PATH``'s ``share`` folders),
and ``package://`` URIs of meshes stay as they are, resolved later against the same
folders. ``xacrodoc`` wraps the same package and adds ``rospkg`` and a converter to
MJCF, neither of which loading needs.
"""

from __future__ import annotations

import contextlib
import re
import xml.dom.minidom
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path

from ..errors import PackageNotFoundError, URDFNotFoundError, XacroError
from .packages import default_package_dirs, find_package

_UNDEFINED_ARGUMENT = re.compile(r"Undefined substitution argument (\S+)")


class _DeclaredArguments(dict):
    """The argument mapping xacro fills, recording each ``xacro:arg`` it declares.

    xacro asks ``name not in mapping`` of every ``<xacro:arg>`` it meets (to set its
    default when not given); the names asked are the declared arguments.
    """

    def __init__(self, given: Mapping[str, str]) -> None:
        super().__init__(given)
        self.declared: set[str] = set()

    def __contains__(self, name: object) -> bool:
        if isinstance(name, str):
            self.declared.add(name)
        return super().__contains__(name)


@contextlib.contextmanager
def _find_packages_in(folders: Sequence[str], what: str) -> Iterator[None]:
    """Within the block, xacro's ``$(find pkg)`` looks in ``folders``."""
    from xacro import substitution_args

    original = substitution_args._eval_find
    substitution_args._eval_find = lambda name: str(find_package(name, folders, what).resolve())
    try:
        yield
    finally:
        substitution_args._eval_find = original


def _cause(error: BaseException) -> BaseException:
    """The innermost error xacro wrapped (its XacroException keeps it as ``exc``)."""
    seen: set[int] = set()
    while id(error) not in seen:
        seen.add(id(error))
        inner = getattr(error, "exc", None) or error.__cause__ or error.__context__
        if not isinstance(inner, BaseException):
            break
        error = inner
    return error


def expand_xacro(
    path: str | Path,
    arguments: Mapping[str, object] | None = None,
    package_dirs: Sequence[str | Path] | None = None,
) -> str:
    """The URDF text of a xacro file.

    Args:
        path: the xacro file.
        arguments: values of its ``xacro:arg`` arguments, by name (the ``name:=value``
            of the xacro tool); converted with ``str``.
        package_dirs: extra folders where ``$(find pkg)`` looks first.

    Raises:
        URDFNotFoundError: no file at ``path``.
        PackageNotFoundError: ``$(find pkg)`` names a package found nowhere.
        XacroError: an argument given that the file does not declare, one it uses
            without a value or default, or any other error of the expansion (one
            line, naming the argument or xacro's message).
    """
    path = Path(path)
    if not path.is_file():
        raise URDFNotFoundError(f"no xacro file at {path}")
    try:
        import xacro
    except ImportError as error:  # pragma: no cover - xacro is a core dependency
        raise XacroError("reading xacro needs the xacro package: pip install xacro") from error
    what = f"xacro {path}"
    given = {str(name): str(value) for name, value in (arguments or {}).items()}
    mapping = _DeclaredArguments(given)
    folders = default_package_dirs(package_dirs)
    try:
        with _find_packages_in(folders, what):
            document = xacro.process_file(str(path), mappings=mapping)
    except PackageNotFoundError:
        raise
    except Exception as error:  # xacro raises XacroException, ArgException, OSError...
        cause = _cause(error)
        if isinstance(cause, PackageNotFoundError):
            raise PackageNotFoundError(str(cause), cause.package) from error
        undefined = _UNDEFINED_ARGUMENT.search(str(error))
        if type(cause).__name__ == "ArgException" or undefined:
            name = undefined.group(1) if undefined else str(cause)
            raise XacroError(
                f"{what} uses the argument {name!r}, which has no value and no default; "
                f"give it with xacro_args={{{name!r}: ...}} (--xacro-arg {name}:=VALUE)"
            ) from error
        message = " ".join(str(error).split()) or type(cause).__name__
        raise XacroError(f"cannot expand {what}: {message}") from error
    unknown = sorted(set(given) - mapping.declared)
    if unknown:
        declared = ", ".join(sorted(mapping.declared)) or "none"
        raise XacroError(
            f"{what} declares no argument {', '.join(map(repr, unknown))}; "
            f"its arguments are: {declared}"
        )
    return _text(document)


def _text(document: xml.dom.minidom.Document) -> str:
    return document.toxml()
