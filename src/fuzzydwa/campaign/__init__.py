"""Benchmark campaigns: planners x scenario sources x seeds, run in parallel, stored in SQLite.

* :mod:`~fuzzydwa.campaign.spec`: the campaign file (pydantic, strict, errors with file:line)
  and the registry of source kinds.
* :mod:`~fuzzydwa.campaign.sources`: scenario sources (bundled/YAML, random, BARN, ROS and
  Moving AI maps) and ``kind:TARGET`` scenario references of every kind.
* :mod:`~fuzzydwa.campaign.generator`: seeded random worlds with a guaranteed free path.
* :mod:`~fuzzydwa.campaign.barn`: BARN worlds, reference paths and the BARN score.
* :mod:`~fuzzydwa.campaign.runner`: chunked parallel runs (local processes or Dask).
* :mod:`~fuzzydwa.campaign.db`: the results database.
* :mod:`~fuzzydwa.campaign.report`: ``fuzzydwa report`` (the database through the study layer).

Records, statistics, the summary and the report writer are the study layer's
(:mod:`fuzzydwa.study`), shared with ``compare``.
"""

from fuzzydwa.campaign.db import ResultsDB
from fuzzydwa.campaign.runner import CampaignSummary, RunTask, plan_runs, run_campaign
from fuzzydwa.campaign.sources import build_source, is_reference, load_reference
from fuzzydwa.campaign.spec import Campaign, CampaignError, load_campaign_file, parse_campaign

__all__ = [
    "Campaign",
    "CampaignError",
    "CampaignSummary",
    "ResultsDB",
    "RunTask",
    "build_source",
    "is_reference",
    "load_campaign_file",
    "load_reference",
    "parse_campaign",
    "plan_runs",
    "run_campaign",
]
