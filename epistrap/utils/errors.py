"""User-facing errors: the CLI prints ``epistrap: error: <message>`` and exits non-zero."""


class EpistrapError(Exception):
    """A bad input (config value, file, checkpoint). The message names the bad value, one line."""

    exit_code = 2
