"""The project's exceptions: each message says what was wrong and what is allowed."""

from __future__ import annotations


class DCoachError(Exception):
    """Base class of every error the testbed raises on purpose."""


class ConfigError(DCoachError, ValueError):
    """A configuration value is out of its allowed range or of the wrong kind."""


class ActionError(DCoachError, ValueError):
    """An action given to an environment is malformed (wrong shape, NaN or infinite)."""


class CheckpointError(DCoachError):
    """A checkpoint file is missing, corrupt, or was made for another task or network."""


class SessionError(DCoachError):
    """A session folder is missing, corrupt, from another task or version, or already in use."""


class DeviceError(DCoachError):
    """A device (servo bus, camera) failed: the port is gone, it stopped answering, or it faulted."""


class ServoFault(DeviceError):
    """A servo reported a hardware error (overload, overheating, voltage...); the arm was stopped."""
