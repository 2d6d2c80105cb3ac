"""Reference values, each with its source.

``THESIS`` is ../shared/reference/thesis-tables.json (copied into tests/data):
the tables and figures of Bhatt (1984), ROBOPT, transcribed from the seed's
OCR text and checked.  Units: ft, slug, s, lb*ft; degrees where marked.
"""

import json
from pathlib import Path

import numpy as np

DATA = Path(__file__).parent / "data"
THESIS = json.loads((DATA / "thesis-tables.json").read_text())

# Thesis §8.3 / table 4: the optimal Fourier design, printed to 2 decimals.
X_THESIS = tuple(THESIS["thesis_ellipse"]["x_optimal_rounded"])
X_ROUNDING = 0.005  # half a unit of the printed second decimal

TABLE4 = np.array(THESIS["table4_torque_histories"]["rows"])  # time, T12, T23, T34
TABLE5 = np.array(THESIS["table5_structural_errors"]["rows"])  # time, XPU, XPG, YPU, YPG
EXAMPLES = Path(__file__).parent.parent / "examples"


def printed_half_unit(values, digits=3):
    """Half a unit in the last place of numbers printed with ``digits`` significant digits."""
    v = np.abs(np.asarray(values, dtype=float))
    exp = np.floor(np.log10(np.where(v > 0, v, 1.0))) + 1
    return 0.5 * 10.0 ** (exp - digits)
