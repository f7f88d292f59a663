"""Tuning fuzzy-dwa on a campaign: ``fuzzydwa tune`` (needs the ``tune`` extra, Optuna).

* :mod:`~fuzzydwa.tune.space`: the search space, declared in one place (no Optuna needed).
* :mod:`~fuzzydwa.tune.evaluate`: a configuration's objective on a campaign's runs, through the
  campaign executor (local processes or Dask), with early stopping per world.
* :mod:`~fuzzydwa.tune.runner`: the Optuna study (SQLite storage, resume, pruning, holdout).
* :mod:`~fuzzydwa.tune.trials`: a study's trials read back: feasibility (collisions are a
  constraint), the best feasible trial.
* :mod:`~fuzzydwa.tune.session`: the records it fills (options, plan, holdout, result).
* :mod:`~fuzzydwa.tune.writer`: the study report.

Only :mod:`~fuzzydwa.tune.runner`, :mod:`~fuzzydwa.tune.trials`, :mod:`~fuzzydwa.tune.session`
and :mod:`~fuzzydwa.tune.writer` import Optuna.
"""

from fuzzydwa.tune.space import PARAMETERS, Param, SearchSpace

__all__ = ["PARAMETERS", "Param", "SearchSpace"]
