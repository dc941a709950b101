"""seatopt: the driver-seat optimisation of a 12-body fire truck (docs/design.md#14-python-and-cluster-runs).

``simulate`` runs the paper's bump manoeuvre with a constant seat and returns the signals
of ``study simulate``'s signals.csv as numpy arrays; ``Case`` is one case of the study
(road, criterion, variable set) as an objective for any Python optimiser;
``evaluate_policy`` runs a learned policy (``study train``) on a bump case beside skyhook. Errors raise
``SeatoptError`` (a ``ValueError``) with the message the ``study`` CLI prints.
"""

from ._seatopt import Case, SeatoptError, __version__, check_run_file, check_run_record, evaluate_policy, run_key, simulate, study_definition

__all__ = ["Case", "SeatoptError", "__version__", "check_run_file", "check_run_record", "evaluate_policy", "run_key", "simulate", "study_definition"]
