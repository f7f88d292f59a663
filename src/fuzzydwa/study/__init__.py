"""The study layer: what ``compare`` and ``bench`` share, from one run to the written report.

* :mod:`~fuzzydwa.study.run`: one episode (:func:`~fuzzydwa.study.run.run_episode`) and one
  run as a record (:func:`~fuzzydwa.study.run.run_record`: an error becomes a record).
* :mod:`~fuzzydwa.study.records`: the one run record (:class:`~fuzzydwa.study.records.
  RunRecord`), its table row (``metrics.csv``), labels of metrics and outcomes.
* :mod:`~fuzzydwa.study.progress`: the one progress bar (rich, on stderr).
* :mod:`~fuzzydwa.study.stats`: Wilson and bootstrap intervals, the sign test, replays.
* :mod:`~fuzzydwa.study.summary`: the one aggregation, per source and planner (and pooled).
* :mod:`~fuzzydwa.study.writer`: the one report writer (``report.html``, ``report.md``,
  ``summary.json``, charts); ``compare`` adds its verdict, setup and figures as sections.

``compare`` (:mod:`fuzzydwa.compare.runner`) runs one scenario's seeds in this process and
keeps the episodes for its figures; ``bench`` (:mod:`fuzzydwa.bench.runner`) sends a
campaign's runs to worker processes or a Dask cluster and stores the records in SQLite
(:mod:`fuzzydwa.bench.db`); ``report`` reads them back. Both produce the same records, and
everything after a record is this package. The one syntax of seeds and world numbers
(``20``, ``0-9``, ``0-98:2``, ``0,3,5``, a list) is the scenario level's
(:mod:`fuzzydwa.scenario.selection`), since sources and references take it too.
"""
