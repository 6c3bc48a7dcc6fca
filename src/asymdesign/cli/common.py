"""What every command handler shares: exit statuses, the program name and the error line."""

from __future__ import annotations

import sys
from collections.abc import Iterator, Sequence
from typing import Any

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


class MethodChoices(Sequence[str]):
    """The ``--method`` choices: ``best``, every registered criterion and proof, read live from
    the registry (:class:`asymdesign.criteria.CriterionNames`), which is imported on the first
    read only: building the parser (``asymdesign --version``, ``asymdesign --help``) reads
    none (the options give a ``metavar``, their help ``%(choices)s``)."""

    def _names(self) -> Sequence[str]:
        from ..criteria import CriterionNames

        return CriterionNames(with_best=True, best_first=True, with_proofs=True)

    def __getitem__(self, i: Any) -> Any:
        return self._names()[i]

    def __len__(self) -> int:
        return len(self._names())

    def __iter__(self) -> Iterator[str]:
        return iter(self._names())

    def __contains__(self, value: object) -> bool:
        return value in self._names()

    def __eq__(self, other: object) -> bool:
        if isinstance(other, (tuple, list, MethodChoices)):
            return tuple(self) == tuple(other)
        return NotImplemented

    def __hash__(self) -> int:
        return hash(tuple(self))

    def __repr__(self) -> str:
        return repr(tuple(self))


#: ``--method`` choices: ``best`` and every registered criterion and proof (a live view).
METHOD_CHOICES = MethodChoices()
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
