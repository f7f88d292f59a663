"""``fuzzydwa report``: a campaign's runs from its results database, through the study layer.

The runs become :class:`~fuzzydwa.study.records.RunRecord` objects
(:meth:`~fuzzydwa.bench.db.ResultsDB.records`), are summarised by
:func:`fuzzydwa.study.summary.summarise` in the campaign file's order of planners and sources,
and written by :func:`fuzzydwa.study.writer.write_report`: ``report.html``, ``report.md``,
``summary.json`` and the charts (``outcomes.png``, ``success_rate.png``, ``time_diff.png``,
``length_diff.png``, ``barn_score.png``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from fuzzydwa.bench.db import ResultsDB
from fuzzydwa.bench.spec import CampaignError
from fuzzydwa.errors import ConfigError
from fuzzydwa.registry import suggest
from fuzzydwa.study.summary import Summary, summarise
from fuzzydwa.study.writer import write_report

__all__ = ["report_from_db"]


def report_from_db(db_path: str | Path, out_dir: str | Path, *, baseline: str | None = None,
                   campaign: str | None = None, n_boot: int = 2000, seed: int = 0,
                   confidence: float = 0.95) -> tuple[Summary, list[Path]]:
    """Read a results database, summarise one campaign and write its report.

    Args:
        db_path: the SQLite file.
        out_dir: output folder (created).
        baseline: baseline planner label.
        campaign: which campaign (needed when the database holds several).
        n_boot: bootstrap resamples.
        seed: bootstrap seed.
        confidence: interval coverage.

    Raises:
        CampaignError: a missing database, an unknown campaign or baseline, or no runs.
    """
    with ResultsDB(db_path, create=False) as db:
        names = db.campaigns()
        if campaign is None:
            if len(names) > 1:
                raise CampaignError(f"the database holds several campaigns "
                                    f"({', '.join(names)}): choose one with --campaign",
                                    str(db_path))
            if not names:
                raise CampaignError("the database holds no runs", str(db_path))
            campaign = names[0]
        elif campaign not in names:
            hint = suggest(campaign, names)
            raise CampaignError(f"no campaign '{campaign}' in the database{hint}", str(db_path))
        records = db.records(campaign)
        spec = db.campaign_spec(campaign) or {}
    if not records:
        raise CampaignError("the database holds no runs", str(db_path))
    try:
        summary = summarise(records, baseline=baseline, name=campaign,
                            planners=_spec_planner_labels(spec),
                            sources=[s.get("name") or s.get("type")
                                     for s in spec.get("sources", [])],
                            confidence=confidence, n_boot=n_boot, seed=seed)
    except ConfigError as exc:
        raise CampaignError(exc.message, exc.where) from None
    files = write_report(summary, records, out_dir, title=f"Campaign report: {campaign}",
                         subtitle=f"baseline {summary.baseline}; sources "
                                  f"{', '.join(summary.sources)}")
    return summary, files


def _spec_planner_labels(spec: dict[str, Any]) -> list[str]:
    if not spec:
        return []
    from fuzzydwa.bench.spec import CampaignSpec

    try:
        return [v.label for v in CampaignSpec.model_validate(spec).variants()]
    except Exception:  # an older or foreign spec: fall back to sorted order
        return []
