"""Type stubs of graspopt (the extension module graspopt._native, re-exported here)."""

import os
from typing import Any, Iterable, List, Optional, SupportsIndex, Union, final

__all__ = ["Scenario", "ScenarioError", "Table", "__version__", "load", "loads"]

__version__: str

class ScenarioError(ValueError):
    """A scenario that cannot be used; the message names the file, the field and the value."""

@final
class Table:
    """Evaluated grid points (or a best list) as Arrow record batches in memory.

    Read it with ``pyarrow.table(t)`` (or ``t.to_arrow()``), ``polars.DataFrame(t)`` or
    ``t.to_pandas()``.
    """

    @property
    def column_names(self) -> List[str]:
        """The column names, in order."""
    def __len__(self) -> int:
        """The number of rows."""
    def __arrow_c_stream__(self, requested_schema: Optional[object] = None) -> object:
        """A new ``arrow_array_stream`` PyCapsule; another ``requested_schema`` raises ValueError."""
    def __arrow_c_schema__(self) -> object:
        """An ``arrow_schema`` PyCapsule of the table's schema."""
    def to_arrow(self) -> Any:
        """The table as a ``pyarrow.Table`` (needs pyarrow), without importing pandas."""
    def to_pandas(self) -> Any:
        """The table as a ``pandas.DataFrame`` (needs pyarrow)."""

@final
class Scenario:
    """A parsed and validated scenario (made by ``load`` or ``loads``)."""

    @property
    def name(self) -> str:
        """The scenario's ``name``."""
    @property
    def size(self) -> int:
        """The number of grid points."""
    @property
    def variables(self) -> List[str]:
        """The sweep variables' names, in grid order."""
    @property
    def columns(self) -> List[str]:
        """The table's column names (the CSV header)."""
    def analyze(
        self, index: SupportsIndex = 0, verify: bool = False, detail: bool = False
    ) -> dict[str, Any]:
        """The report of grid point ``index``: ``json.loads`` of ``graspopt analyze --format json``.

        The GIL is released meanwhile; Ctrl-C raises KeyboardInterrupt."""
    def sweep(self, threads: Optional[int] = None, shard: Optional[str] = None) -> Table:
        """Every grid point (of the shard ``"K/N"``), in index order; MemoryError where the table cannot be allocated."""
    def evaluate(self, indices: Iterable[SupportsIndex]) -> Table:
        """The given grid points, in the given order (duplicates kept); MemoryError where the table cannot be allocated."""
    def best(self, threads: Optional[int] = None) -> Table:
        """The best list (``rank`` first); ValueError without ``[select]``."""

def load(path: Union[str, "os.PathLike[str]"]) -> Scenario:
    """Reads and validates a scenario file (OSError, ScenarioError)."""

def loads(text: str) -> Scenario:
    """Parses and validates scenario TOML text (ScenarioError; the file is ``<string>``)."""
