"""The one exception type for bad user input (files, flags, configs).

Command-line entry points catch it, print its one-paragraph message and exit with code 2,
so users never see a traceback for a mistake in their input.
"""


class InputError(Exception):
    """Bad input from a user: the message names the file and the field at fault."""

    exit_code = 2


class PluginError(InputError):
    """A plug-in failed or broke its contract while running (its name is in the message)."""
