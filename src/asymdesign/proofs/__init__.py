"""Verified stability proofs operating on the System: Lyapunov certificates, eigenvalue
enclosures, proofs over parameter sets."""

from .enclosure import DEFAULT_MAX_PREC as DEFAULT_MAX_PREC
from .enclosure import ENCLOSURE_MAX_N as ENCLOSURE_MAX_N
from .enclosure import POLYNOMIAL_MAX_N as POLYNOMIAL_MAX_N
from .enclosure import Enclosure as Enclosure
from .enclosure import enclosure as enclosure
