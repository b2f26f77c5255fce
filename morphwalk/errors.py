"""One exception hierarchy for morphwalk.

Every error a user can cause (a bad parameter, a bad command, a scenario file with a mistake, an
optional extra that is not installed) is a :class:`MorphwalkError`. Messages name the offending
parameter, its value and the valid range, so that a user never has to read a numpy traceback.
"""

from __future__ import annotations

import importlib
from collections.abc import Iterable
from types import ModuleType


class MorphwalkError(Exception):
    """Base class of every error raised on purpose by morphwalk."""


class ParameterError(MorphwalkError, ValueError):
    """A parameter is missing, of the wrong type or out of its valid range."""


class CommandError(MorphwalkError, ValueError):
    """A motion command (speed, curvature, yaw rate, lateral speed) is invalid."""


class GeometryError(MorphwalkError, ValueError):
    """The moving-frame geometry is singular, e.g. ``1 + κΔw <= 0`` (COM at or beyond the arc centre)."""


class ScenarioError(MorphwalkError):
    """A scenario file is malformed. Carries the file, the key (or line) and the reason."""

    def __init__(self, file: str | None, key: str | None, reason: str) -> None:
        self.file = file
        self.key = key
        self.reason = reason
        where = file or "<scenario>"
        if key:
            where = f"{where}: {key}"
        super().__init__(f"{where}: {reason}")


class ResourceError(MorphwalkError, MemoryError):
    """A job would need more memory (or other resources) than the machine has.

    Raised *before* anything is allocated (see :mod:`morphwalk.budget`); the message names the
    estimate, what is available and the option that lowers the estimate.

    Attributes:
        estimate_bytes: What the job would allocate [B].
        available_bytes: What the machine has available [B].
    """

    def __init__(self, message: str, *, estimate_bytes: int | None = None, available_bytes: int | None = None) -> None:
        super().__init__(message)
        self.estimate_bytes = estimate_bytes
        self.available_bytes = available_bytes


class MissingExtraError(MorphwalkError, ImportError):
    """An optional dependency is not installed; the message names the extra that provides it."""


def require_in_ranges(record: object, section: str, ranges: Iterable[tuple[str, float, float]], *,
                      optional: tuple[str, ...] = ()) -> None:
    """Check that each named field of ``record`` is a number (not a bool) in its closed range.

    Args:
        record: The object whose attributes are checked (a frozen dataclass in ``__post_init__``).
        section: Prefix of the names in messages (``"stabilizer"`` gives ``stabilizer.dcm_gain``);
            ``""`` for none.
        ranges: ``(name, low, high)`` per field.
        optional: Fields that may also be None.

    Raises:
        ParameterError: Naming the field, its value and the range.
    """
    prefix = f"{section}." if section else ""
    for name, low, high in ranges:
        value = getattr(record, name)
        if value is None and name in optional:
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not low <= value <= high:
            raise ParameterError(f"{prefix}{name} = {value!r} is out of range: must be in [{low:g}, {high:g}]")


def require_extra(module_name: str, extra: str) -> ModuleType:
    """Import an optional module, or raise :class:`MissingExtraError` naming the extra to install.

    Args:
        module_name: Importable module name, e.g. ``"mujoco"``.
        extra: Name of the morphwalk extra that installs it, e.g. ``"mujoco"``.

    Returns:
        The imported module.
    """
    try:
        return importlib.import_module(module_name)
    except ImportError as exc:
        raise MissingExtraError(
            f"this feature needs the optional package '{module_name}', which is not installed: "
            f'install it with: pip install "morphwalk[{extra}]"'
        ) from exc
