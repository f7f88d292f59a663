"""Benchmark campaigns: planners x scenario sources x seeds, run in parallel, stored in SQLite.

* :mod:`~fuzzydwa.bench.spec`: the campaign file (pydantic, strict, errors with file:line).
* :mod:`~fuzzydwa.bench.runner`: chunked parallel runs (local processes or Dask).
* :mod:`~fuzzydwa.bench.db`: the results database.
* :mod:`~fuzzydwa.bench.readout`: ``fuzzydwa report`` (the database through the study layer).
* :mod:`~fuzzydwa.bench.loopback`: a Dask cluster on this machine, for trying ``--scheduler``.

Where the worlds come from is the scenario level's: the source kinds and their registry
(:mod:`fuzzydwa.scenario.kinds`), the sources and ``kind:TARGET`` references
(:mod:`fuzzydwa.scenario.sources`), random worlds (:mod:`fuzzydwa.scenario.generator`), BARN
(:mod:`fuzzydwa.scenario.barn`) and CrowdNav (:mod:`fuzzydwa.scenario.crowdnav`). Records,
statistics, the summary and the report writer are the study layer's (:mod:`fuzzydwa.study`),
shared with ``compare``.
"""

from fuzzydwa.bench.db import ResultsDB
from fuzzydwa.bench.runner import CampaignSummary, RunTask, plan_runs, run_campaign
from fuzzydwa.bench.spec import Campaign, CampaignError, load_campaign_file, parse_campaign

__all__ = [
    "Campaign",
    "CampaignError",
    "CampaignSummary",
    "ResultsDB",
    "RunTask",
    "load_campaign_file",
    "parse_campaign",
    "plan_runs",
    "run_campaign",
]
