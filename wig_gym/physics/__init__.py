"""Physics core of wig-gym: the note's longitudinal model, with no Gymnasium in it.

Pure functions and small frozen objects on NumPy arrays (batched over a leading
axis) or Python floats. Everything an environment, a controller or the paper
reproduction needs:

* :data:`X113`, :class:`VehicleParams` - vehicle parameters and units;
* :data:`TABLE1` - the note's derivative table, as data;
* :func:`get_model` - the compiled equations of motion with RK4 steps;
* :func:`trim` - trimmed flight at any height and flight-path angle;
* :func:`state_matrix`, :func:`control_matrix`, :func:`paper_state_matrix`,
  :func:`characteristic_coefficients`, :func:`height_stability_margin`,
  :func:`root_locus` - the linear analysis of the note.
"""

from .aero import AeroTables, build_tables, table_derivatives
from .dynamics import (
    DEFAULT_DT_SECONDS,
    N_CONTROL,
    N_GUST,
    N_STATE,
    STATE_NAMES,
    STEP_BACKEND,
    Model,
    get_model,
)
from .linear import (
    LINEAR_STATE_NAMES,
    MODE_NAMES,
    RootLocus,
    characteristic_coefficients,
    control_matrix,
    height_stability_margin,
    linearize,
    model_derivatives,
    paper_state_matrix,
    root_locus,
    state_matrix,
)
from .params import X113, X113_PROPELLER, VehicleParams
from .table import HEIGHTS, TABLE1
from .trim import Trim, trim

__all__ = [
    "DEFAULT_DT_SECONDS",
    "HEIGHTS",
    "LINEAR_STATE_NAMES",
    "MODE_NAMES",
    "N_CONTROL",
    "N_GUST",
    "N_STATE",
    "STATE_NAMES",
    "STEP_BACKEND",
    "TABLE1",
    "X113",
    "X113_PROPELLER",
    "AeroTables",
    "Model",
    "RootLocus",
    "Trim",
    "VehicleParams",
    "build_tables",
    "characteristic_coefficients",
    "control_matrix",
    "get_model",
    "height_stability_margin",
    "linearize",
    "model_derivatives",
    "paper_state_matrix",
    "root_locus",
    "state_matrix",
    "table_derivatives",
    "trim",
]
