"""The results table of a campaign: one row per run, in ``runs.parquet`` and ``runs.csv``.

Rows are kept in campaign order (``index``) whatever order the workers finish them in, and
both files are rewritten atomically (:mod:`auvcover.fileio`) as rows come in, at most every
:data:`FLUSH_PERIOD_S`, and when the campaign ends or is interrupted: a Ctrl-C keeps every
finished row and never leaves a half-written file.

Columns: ``index``, ``run_id``, ``world``, ``world_group``, ``world_seed``, ``mission``,
``seed``, one column per grid key (``plan.offset_m``, ``current.gust_mps``: the value text),
``command`` (``auvcover run …`` reproducing the run), ``plan_command``, ``error`` (empty when
the run finished), ``completed`` (all loops, not aborted), every
:class:`~auvcover.online.MissionResult` field (``name``/``type`` as ``mission_name`` /
``mission_type``; ``event_counts`` as JSON) and the report's headline figures
(``true_rms_m``, ``true_p95_m``, ``true_max_m``, ``est_*``, ``recovery_s``,
``profile_lost_s``, ``time_per_behaviour_s`` as JSON), ``cpu_time_s``. Only :data:`WALL_CLOCK_COLUMNS`
depend on the machine; every other column is the same for any number of workers.
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from ..errors import SweepError
from ..fileio import atomic_path

__all__ = ["ResultsTable", "WALL_CLOCK_COLUMNS", "FLUSH_PERIOD_S", "PARQUET", "CSV"]

#: columns measured on the machine's clocks: the only ones that differ between identical campaigns
WALL_CLOCK_COLUMNS = ("wall_time_s", "real_time_factor", "cpu_time_s")
#: the files are rewritten at most this often while rows come in [s]
FLUSH_PERIOD_S = 1.0
PARQUET = "runs.parquet"
CSV = "runs.csv"

_LEAD = (
    "index",
    "run_id",
    "world",
    "world_group",
    "world_seed",
    "mission",
    "seed",
)
_TAIL = ("command", "plan_command", "error", "completed")


def _arrow() -> tuple[Any, Any, Any]:
    from ..errors import MissingExtraError

    try:
        import pyarrow as pa
        import pyarrow.csv as pcsv
        import pyarrow.parquet as pq
    except ImportError:
        raise MissingExtraError(
            "the results table needs pyarrow", hint="pip install 'auvcover[sweep]'"
        ) from None
    return pa, pq, pcsv


class ResultsTable:
    """Rows of one campaign folder, keyed by ``run_id``.

    Parameters
    ----------
    folder : the campaign folder (must exist).
    param_keys : the grid columns, in order.
    """

    def __init__(self, folder: str | Path, param_keys: Iterable[str] = ()):
        self.folder = Path(folder)
        self.param_keys = tuple(param_keys)
        self.rows: dict[str, dict[str, Any]] = {}
        self._last_write = -float("inf")
        self._dirty = False

    @property
    def parquet_path(self) -> Path:
        return self.folder / PARQUET

    @property
    def csv_path(self) -> Path:
        return self.folder / CSV

    def exists(self) -> bool:
        return self.parquet_path.is_file()

    def load(self) -> None:
        """Read the rows of an earlier (possibly interrupted) campaign in this folder."""
        _, pq, _ = _arrow()
        try:
            rows = pq.read_table(self.parquet_path).to_pylist()
        except Exception as exc:  # noqa: BLE001 - any unreadable file is one bad-input line
            raise SweepError(
                f"cannot read the results table: {exc}",
                where=str(self.parquet_path),
                hint="remove it or use another -o folder",
            ) from None
        for r in rows:
            if "run_id" not in r:
                raise SweepError(
                    "not an auvcover sweep table (no run_id column)", where=str(self.parquet_path)
                )
            self.rows[str(r["run_id"])] = r

    def add(self, row: dict[str, Any]) -> None:
        self.rows[str(row["run_id"])] = row
        self._dirty = True

    def ordered(self) -> list[dict[str, Any]]:
        """Rows in campaign order."""
        return sorted(self.rows.values(), key=lambda r: int(r["index"]))

    def complete_rows(self) -> list[dict[str, Any]]:
        """Rows in campaign order with every column (None where a row has no value)."""
        cols = self.columns()
        return [{c: r.get(c) for c in cols} for r in self.ordered()]

    def columns(self) -> list[str]:
        seen: dict[str, None] = dict.fromkeys(_LEAD)
        seen.update(dict.fromkeys(self.param_keys))
        seen.update(dict.fromkeys(_TAIL))
        for r in self.ordered():
            seen.update(dict.fromkeys(r))
        return list(seen)

    def flush(self, force: bool = False) -> bool:
        """Rewrite both files when rows came in (and ``FLUSH_PERIOD_S`` passed, unless
        ``force``); returns whether it wrote."""
        now = time.monotonic()
        if not self._dirty or (not force and now - self._last_write < FLUSH_PERIOD_S):
            return False
        pa, pq, pcsv = _arrow()
        cols = self.columns()
        rows = self.ordered()
        data = {c: [r.get(c) for r in rows] for c in cols}
        for c in self.param_keys:
            data[c] = [None if v is None else str(v) for v in data[c]]
        table = pa.table({c: pa.array(v) for c, v in data.items()})
        with atomic_path(self.parquet_path, "-o") as tmp:
            pq.write_table(table, tmp)
        with atomic_path(self.csv_path, "-o") as tmp:
            pcsv.write_csv(table, tmp)
        self._last_write = now
        self._dirty = False
        return True
