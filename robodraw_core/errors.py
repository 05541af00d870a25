"""User-facing errors: the command line prints these as one line, without a traceback."""

from __future__ import annotations


class RobodrawError(Exception):
    """A problem with the user's input or configuration, worded for the user.

    The message names the file or field, what was expected and what was found.
    """


class InputError(RobodrawError):
    """An input file (image, InkML, JSON, YAML) is missing, unreadable or malformed."""


class ConfigError(RobodrawError):
    """A configuration value is unknown, mistyped or out of range."""


class MissingExtraError(RobodrawError):
    """An optional dependency is not installed."""

    def __init__(self, module: str, extra: str) -> None:
        super().__init__(
            f"this feature needs the optional dependency '{module}': "
            f"install it with  pip install 'robodraw[{extra}]'"
        )
        self.module = module
        self.extra = extra
