"""The exhaustive optimum of the default policy's search space, for small instances.

Every combination of choices (which physical agent delivers; which 1..k agents inspect;
which agents monitor) is built with the default policy's own rules (gcs.planner.default.
Builder: recharges, waypoint split, slots) and judged by the planner's objective, with
branch and bound on the partial objective. Written once here; tests/planner uses it too.
"""

from __future__ import annotations

from gcs.planner import Snapshot
from gcs.planner.default import CUT_NOTE, Builder, Outcome
from gcs.planner.objective import INTERRUPT_S, PENDING_S, WEIGHTS
from gcs.planner.sim import make_context


def solve(snap: Snapshot) -> tuple[float, dict[str, tuple[str, ...]], int]:
    """(best objective, its choices per task id, leaves evaluated)."""
    b = Builder(snap, make_context(snap))
    start = b.start()
    # Things the final objective may still take off a partial sum: the energy of starting
    # recharges dropped when nothing follows, and the bonus for keeping a running task.
    refund = 100.0 * sum(c.energy for c in start.values())
    baseline = sum(WEIGHTS[r.type] * INTERRUPT_S for r in b.running.values())
    bonus_left = {t.id: sum(WEIGHTS[r.type] * INTERRUPT_S for r in b.running.values() if r.id == t.id) for t in b.tasks}
    best = [float("inf"), {}]
    leaves = [0]

    def dfs(i: int, cursors, partial: float, choices: dict) -> None:
        still = sum(bonus_left[t.id] for t in b.tasks[i:])
        if partial - refund - still >= best[0] - 1e-9:
            return
        if i == len(b.tasks):
            leaves[0] += 1
            final, cut = b.finish(cursors)
            val = b.total(Outcome(final, [], [(t, CUT_NOTE) for t in cut], dict(choices)))
            if val < best[0] - 1e-9:
                best[0], best[1] = val, dict(choices)
            return
        task = b.tasks[i]
        any_ok = False
        for choice in b.all_options(task, cursors):
            got = b.apply(task, choice, cursors)
            if got is None:
                continue
            any_ok = True
            choices[task.id] = choice
            dfs(i + 1, got[0], partial + got[1], choices)
            del choices[task.id]
        if not any_ok:
            dfs(i + 1, cursors, partial + WEIGHTS[task.type] * PENDING_S, choices)

    dfs(0, start, baseline, {})
    return best[0], best[1], leaves[0]
