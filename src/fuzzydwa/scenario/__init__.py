"""Scenario files: schema, bundled scenarios, and building runnable setups from them."""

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
