"""The commands (python -m tasks.X). Importing this package registers the tasks' environments."""

import dcoach.registry  # noqa: F401  (registers dcoach/Reacher-v0 and dcoach/Pusher-v0 with gymnasium)
