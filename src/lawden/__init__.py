"""lawden: optimal space trajectories by Pontryagin's principle.

Three applications (launcher upper stage, low-thrust transfers, multi-debris
mission planning) on one Pontryagin engine (:mod:`lawden.pmp`) and one
orbital-mechanics core (:mod:`lawden.orbits`).  Named after D. F. Lawden,
whose primer vector gives the optimal thrust direction.
"""

__version__ = "0.1.0"

from lawden.errors import CaseFileError, InvalidInputError, LawdenError  # noqa: E402
from lawden.results import Result  # noqa: E402

__all__ = ["__version__", "LawdenError", "InvalidInputError", "CaseFileError", "Result"]
