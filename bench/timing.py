"""The timing scheme of bench/cases_bench.py and bench/monolithic_bench.py: contenders, each timing
BATCH macro steps into ``out[key]``, alternate batch by batch in a rotating order; per round the
median batch, per macro step."""
from __future__ import annotations

import collections
import statistics
import time

clock = time.perf_counter
BATCH = 10          # macro steps per timed batch; contenders alternate batch by batch


def batch_of(step, key: str):
    """A contender: BATCH calls of ``step``, their wall time appended to ``out[key]``."""
    def run(out):
        t0 = clock()
        for _ in range(BATCH):
            step()
        out[key].append(clock() - t0)
    return run


def rotated_rounds(contenders, steps: int, repeats: int) -> tuple[dict[str, list[float]], int]:
    """``repeats`` rounds of ``max(1, steps // BATCH)`` batches of every contender, the order rotated
    batch by batch (no contender always first): ``({key: [median s per macro step, one per round]},
    batches per round)``."""
    per_round = collections.defaultdict(list)
    n_batches = max(1, steps // BATCH)
    for _ in range(repeats):
        out = collections.defaultdict(list)
        for b in range(n_batches):
            k = b % len(contenders)
            for run in contenders[k:] + contenders[:k]:
                run(out)
        for key, v in out.items():
            per_round[key].append(statistics.median(v) / BATCH)
    return per_round, n_batches
