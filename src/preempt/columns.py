"""Names shared by every layer: the F/T channels and the outcomes of an attempt.

Defined once here so the store, the CSV checker, the robot interfaces, the confusion
matrix and the makespan model cannot drift apart.
"""

from __future__ import annotations

#: The six F/T channels, in the dataset's column order (forces in N, torques in N m).
FT_COLUMNS: tuple[str, ...] = ("F_x", "F_y", "F_z", "T_x", "T_y", "T_z")

#: The six outcomes of an attempt under a predictor, in the paper's order: true/false
#: positive/negative, and no decision before a success (ncs) or a failure (ncf) ended it.
OUTCOMES: tuple[str, ...] = ("tp", "fn", "tn", "fp", "ncs", "ncf")
#: Outcomes whose attempt truly succeeds (the reactive success set).
SUCCESS_OUTCOMES: tuple[str, ...] = ("tp", "fn", "ncs")
#: Outcomes whose attempt truly fails.
FAILURE_OUTCOMES: tuple[str, ...] = ("tn", "fp", "ncf")
