"""Where the runs execute (serially or on a Dask cluster) and the execution of a list of specs
with finished runs taken from their folders."""
from __future__ import annotations

import json
import os
import sys
from dataclasses import asdict
from pathlib import Path

from .base import ClusterError, REPO, UsageError
from .specs import RunSpec, run_spec


class SerialExecutor:
    """Runs the tasks one after the other in this process (``--serial``)."""

    name = "serial"
    n_workers = 1

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def map_unordered(self, fn, items, **kwargs):
        """Yield (index, result) as the tasks finish."""
        for i, item in enumerate(items):
            yield i, fn(item, **kwargs)

    def map(self, fn, items, **kwargs):
        return [fn(item, **kwargs) for item in items]


class DaskExecutor:
    """Tasks on a dask.distributed cluster: an embedded LocalCluster (default) or ``address``."""

    name = "dask"

    def __init__(self, address: str | None = None, n_workers: int | None = None):
        self.address = address
        self.n_requested = n_workers or os.cpu_count() or 1
        self.cluster = None
        self.client = None

    def __enter__(self):
        import logging
        import site

        from distributed import Client, LocalCluster
        try:
            if self.address is None:
                self.cluster = LocalCluster(n_workers=self.n_requested, threads_per_worker=1, processes=True,
                                            dashboard_address=":0", silence_logs=logging.ERROR)
                self.client = Client(self.cluster)
            else:
                self.client = Client(self.address, timeout=10)
            # tasks name this module by reference (Dask pickles task graphs with the standard
            # pickler): put the repository on the scheduler's and the workers' sys.path
            self.client.run_on_scheduler(site.addsitedir, str(REPO))
            self.client.run(site.addsitedir, str(REPO))
        except (OSError, TimeoutError) as exc:
            self.__exit__()
            where = self.address or "a LocalCluster"
            raise ClusterError(f"cannot {'reach' if self.address else 'start'} {where}: {exc}") from None
        return self

    @property
    def n_workers(self) -> int:
        return max(1, len(self.client.scheduler_info(n_workers=-1).get("workers", {})))

    def __exit__(self, *exc):
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()
        self.client = self.cluster = None
        return False

    def map_unordered(self, fn, items, **kwargs):
        from distributed import as_completed
        futures = self.client.map(fn, list(items), pure=False, **kwargs)
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for fut in as_completed(futures):
                yield index[fut.key], fut.result()
        finally:
            for f in futures:
                f.cancel()

    def map(self, fn, items, **kwargs):
        futures = self.client.map(fn, list(items), pure=False, **kwargs)
        return self.client.gather(futures)


def make_executor(args):
    if args.serial:
        if args.scheduler:
            raise UsageError("--serial and --scheduler exclude each other")
        return SerialExecutor()
    return DaskExecutor(args.scheduler, args.workers)


def _bar(total, quiet, desc):
    from tqdm import tqdm
    return tqdm(total=total, unit="run", desc=desc, disable=quiet, file=sys.stderr, dynamic_ncols=True)


def execute(specs: list[RunSpec], executor, runs_dir: Path, timeout=None, keep_csv=False, quiet=False,
            desc="runs") -> list[dict]:
    """Rows of ``specs`` (in order): finished ones from their folders, the others run in parallel."""
    rows: list[dict | None] = [None] * len(specs)
    todo = []
    for i, s in enumerate(specs):
        f = runs_dir / s.key / "row.json"
        if f.is_file():
            try:
                r = json.loads(f.read_text())
                if r.get("run_id") == s.key:
                    r["cached"] = True
                    rows[i] = r
                    continue
            except (OSError, ValueError):
                pass
        todo.append(i)
    # identical specs in one design run once
    first: dict[str, int] = {}
    unique = [i for i in todo if first.setdefault(specs[i].key, i) == i]
    with _bar(len(specs), quiet, desc) as bar:
        bar.update(len(specs) - len(todo))
        for j, row in executor.map_unordered(run_spec, [asdict(specs[i]) for i in unique], runs_dir=str(runs_dir),
                                             timeout=timeout, keep_csv=keep_csv):
            rows[unique[j]] = row
            bar.update(1)
        for i in todo:
            if rows[i] is None:
                rows[i] = dict(rows[first[specs[i].key]], cached=True)
                bar.update(1)
    return rows
