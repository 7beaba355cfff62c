"""graspopt: static stability of planar multifingered grasps, from Python.

The potential-energy stiffness method (Yamada et al.) of the graspopt library, the same code
as the ``graspopt`` command line and the same numbers::

    import graspopt, pyarrow as pa
    s = graspopt.load("scenarios/paper_fig22_23_joint_angle.toml")
    report = s.analyze(0)                 # == json.loads(`graspopt analyze FILE --format json`)
    table = pa.table(s.sweep())           # every grid point, the columns of the Parquet output
    best = pa.table(s.best())             # the best list, as `graspopt sweep` writes it

Tables implement the Arrow PyCapsule stream interface (``__arrow_c_stream__``): pyarrow
(``pyarrow.table(t)``, or ``t.to_arrow()``, which does not import pandas), polars
(``polars.DataFrame(t)``) and pandas (``t.to_pandas()``, through pyarrow) read them without
copying. None of those packages is needed to import graspopt.
"""

from ._native import (
    Scenario,
    ScenarioError,
    Table,
    __version__,
    load,
    loads,
)

__all__ = ["Scenario", "ScenarioError", "Table", "__version__", "load", "loads"]
