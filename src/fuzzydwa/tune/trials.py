"""Reading a study's trials: which are finished, which broke the constraint, which is best.

A trial's constraint value is the number of its runs that broke the constraint
(:class:`fuzzydwa.tune.evaluate.Constraint`), stored by :mod:`fuzzydwa.tune.runner` as the
trial's user attribute ``constraint``. The best trial is chosen here, not by Optuna's
``Study.best_trial``, so that an infeasible trial is never the best whatever the Optuna version
and for studies made before the constraint existed.
"""

from __future__ import annotations

import optuna
from optuna.trial import TrialState

__all__ = ["finished_trials", "violation", "best_feasible", "is_infeasible",
           "infeasible_trials"]


def finished_trials(study: optuna.Study) -> list[optuna.trial.FrozenTrial]:
    """Complete and pruned trials, by number."""
    return study.get_trials(deepcopy=False, states=(TrialState.COMPLETE, TrialState.PRUNED))


def violation(trial: optuna.trial.FrozenTrial) -> float | None:
    """Runs of ``trial`` that broke the constraint (0: feasible), None when unknown.

    A trial of a study made before the constraint existed has no ``constraint`` attribute;
    its ``collided_runs`` attribute (runs with a collision, recorded for every finished
    trial since the first version) gives the count instead. A trial with neither is unknown,
    and never the best.
    """
    value = trial.user_attrs.get("constraint")
    if isinstance(value, list) and value:
        return float(value[0])
    collided = trial.user_attrs.get("collided_runs")
    return float(collided) if collided is not None else None


def best_feasible(study: optuna.Study) -> optuna.trial.FrozenTrial | None:
    """The complete trial of highest objective among those that broke no constraint.

    An infeasible trial, or one whose feasibility is unknown, is never the best, whatever it
    scores. Ties go to the earlier trial (the paper's, trial 0, when it ties).
    """
    best: optuna.trial.FrozenTrial | None = None
    for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
        if t.value is None or violation(t) != 0.0:
            continue
        if best is None or t.value > float(best.value):  # type: ignore[arg-type]
            best = t
    return best


def is_infeasible(trial: optuna.trial.FrozenTrial) -> bool:
    """Whether ``trial`` cannot be best: it broke the constraint (or, complete, is unknown).

    A pruned trial counts when it broke the constraint in the runs it did.
    """
    n = violation(trial)
    return bool(n) if trial.state == TrialState.PRUNED else n != 0.0


def infeasible_trials(study: optuna.Study) -> list[optuna.trial.FrozenTrial]:
    """Finished trials that cannot be best (:func:`is_infeasible`), by number."""
    return [t for t in finished_trials(study) if is_infeasible(t)]
