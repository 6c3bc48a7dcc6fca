"""What every command handler shares: exit statuses, the program name and the error line."""

from __future__ import annotations

import sys

from ..criteria import CriterionNames

__all__ = [
    "EXIT_BROKEN_PIPE",
    "EXIT_CERTIFIED",
    "EXIT_INVALID",
    "EXIT_NOT_CERTIFIED",
    "METHOD_CHOICES",
    "PROG",
    "WEDGE_N",
    "error",
]

EXIT_CERTIFIED = 0
EXIT_NOT_CERTIFIED = 1
EXIT_INVALID = 2
EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE, what a shell reports for a process killed by SIGPIPE

PROG = "asymdesign"
#: ``--method`` choices: ``best`` and every registered criterion (a live view of the registry).
METHOD_CHOICES = CriterionNames(with_best=True, best_first=True, with_proofs=True)
#: Default number of sampled head angles of ``asymdesign grasp wedge``.
WEDGE_N = 41


def error(message: object) -> int:
    """Print ``asymdesign: error: <message>`` as a single line on stderr.

    Parameters
    ----------
    message : object
        An exception or a string; its whitespace (newlines included) is collapsed to single
        spaces, an empty message is replaced by the exception's class name.

    Returns
    -------
    int
        :data:`EXIT_INVALID`.
    """
    text = " ".join(str(message).split()) or type(message).__name__
    print(f"{PROG}: error: {text}", file=sys.stderr)
    return EXIT_INVALID
