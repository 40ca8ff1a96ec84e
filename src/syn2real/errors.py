"""Errors a user can fix. The CLI prints them as one paragraph, without a traceback."""

from __future__ import annotations


class UserError(Exception):
    """Bad input: a missing path, a corrupt file, a bad params value. The message says what and how to fix."""


class DataError(UserError):
    """A dataset file is missing, unreadable or has an unexpected shape."""


class NonFiniteLossError(UserError):
    """A loss term became NaN/inf during training."""
