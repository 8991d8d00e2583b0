"""The toolbox's own error for bad input: one line naming the file, the key and what is expected."""

from __future__ import annotations


class ConfigError(ValueError):
    """Invalid user input. str() is the one-line message shown by the CLI (exit status 2)."""

    def __init__(self, source: str, key: str, expected: str):
        self.source, self.key, self.expected = source, key, expected
        where = f"{source}: " if source else ""
        message = f"{where}{key}: {expected}" if key else f"{where}{expected}"
        # one line whatever the input held: control characters are shown escaped
        super().__init__("".join(c if c.isprintable() else repr(c)[1:-1] for c in message))
