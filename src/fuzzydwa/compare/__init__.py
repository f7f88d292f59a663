"""The paper's comparison (``fuzzydwa compare``): a study of one scenario with its verdict.

* :mod:`~fuzzydwa.compare.runner`: every planner on every seed of one scenario (any source
  kind), figures, the episode viewer and the written outputs.
* :mod:`~fuzzydwa.compare.verdict`: the paper's claims and the rule that judges them.
* :mod:`~fuzzydwa.compare.sections`: the comparison's sections of the study layer's report.
* :mod:`~fuzzydwa.compare.figures`: its own figures (the summary, the verdict's differences).
* :mod:`~fuzzydwa.compare.outcome`: what a comparison produced.

Runs, records, the summary, the progress bar and the report writer are the study layer's
(:mod:`fuzzydwa.study`), shared with ``bench``.
"""
