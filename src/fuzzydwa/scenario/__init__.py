"""Scenarios: files, bundled ones, sources of worlds, and building runnable setups from them.

* :mod:`~fuzzydwa.scenario.schema`, :mod:`~fuzzydwa.scenario.build`: scenario files and what
  they build (``Scenario.setup(seed)``, ``.planner(name)``), the ``REFERENCES`` registry.
* :mod:`~fuzzydwa.scenario.selection`: the one syntax of seeds and world numbers.
* :mod:`~fuzzydwa.scenario.kinds`: the source kinds' entry models and ``SOURCE_KINDS``.
* :mod:`~fuzzydwa.scenario.sources`: the sources (bundled/YAML, random, BARN, ROS and Moving AI
  maps) and ``kind:TARGET`` references of every kind; :mod:`~fuzzydwa.scenario.crowdnav`:
  CrowdNav's crowds.
* :mod:`~fuzzydwa.scenario.generator`: seeded random worlds with a guaranteed free path;
  :mod:`~fuzzydwa.scenario.barn`: BARN worlds, reference paths and the BARN score.
* :mod:`~fuzzydwa.scenario.template`: ``fuzzydwa new`` scenario templates.
"""

from fuzzydwa.scenario.build import Scenario, bundled_scenarios, load_scenario, make_config
from fuzzydwa.scenario.schema import ScenarioSpec, load_scenario_file, parse_scenario

__all__ = [
    "Scenario",
    "ScenarioSpec",
    "bundled_scenarios",
    "load_scenario",
    "load_scenario_file",
    "make_config",
    "parse_scenario",
]
