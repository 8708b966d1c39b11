"""The project's exceptions: each message says what was wrong and what is allowed."""

from __future__ import annotations


class DCoachError(Exception):
    """Base class of every error the testbed raises on purpose."""


class ConfigError(DCoachError, ValueError):
    """A configuration value is out of its allowed range or of the wrong kind."""


class OptionError(ConfigError):
    """A command line its parser refuses (an unknown option, a value of the wrong kind): the
    message is the parser's."""


class ActionError(DCoachError, ValueError):
    """An action given to an environment is malformed (wrong shape, NaN or infinite)."""


class CheckpointError(DCoachError):
    """A checkpoint file is missing, corrupt, or was made for another task or network."""


class SessionError(DCoachError):
    """A session folder is missing, corrupt, from another task or version, or already in use."""


class FolderError(DCoachError):
    """A folder to write into cannot be used: it is read-only, full or not writable, or it holds
    files of another kind (a sweep where a session is expected, a session where an evaluation is)."""


class SaveError(DCoachError):
    """Writing a session's files failed (a full disk, a folder made read-only, a file in the way):
    the session stops at once, its folder holding the last good save."""


class DeviceError(DCoachError):
    """A device (servo bus, camera) failed: the port is gone, it stopped answering, or it faulted."""


class ServoFault(DeviceError):
    """A servo reported a hardware error (overload, overheating, voltage...); the arm was stopped."""


class DatasetError(DCoachError):
    """A dataset folder (LeRobotDataset v3) is missing, malformed, or lacks what a command needs of
    it (an image of the task's size, an action of the task's dimension, corrections for COACH)."""
