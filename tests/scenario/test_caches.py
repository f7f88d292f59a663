"""A scenario file is parsed once while it is unchanged, and its maps are built once.

Repeated episodes of one scenario (every seed of a comparison or a campaign) share the parsed
file and the known and true grids with their distance fields; nothing a caller gets back is
shared in a way it could change for the next one.
"""

from __future__ import annotations

import os

import numpy as np

from fuzzydwa.errors import ScenarioError
from fuzzydwa.scenario import load_scenario
from fuzzydwa.scenario.schema import read_yaml

DOC = """\
name: cached
map: {size_m: [6, 4], resolution_m: 0.1}
start: {x: 0.5, y: 0.5}
goal: {x: 5.0, y: 3.0}
obstacles:
  static:
    - {rect: [2.0, 1.0, 2.5, 2.5]}
"""


def test_an_unchanged_file_is_read_once_and_its_data_is_a_copy(tmp_path) -> None:
    p = tmp_path / "s.yaml"
    p.write_text(DOC)
    data, root = read_yaml(p, ScenarioError, "scenario")
    data["name"] = "changed by a caller"
    again, root2 = read_yaml(p, ScenarioError, "scenario")
    assert again["name"] == "cached" and root2 is root
    p.write_text(DOC.replace("cached", "edited"))
    os.utime(p, ns=(1, 1))  # a new modification time, whatever the clock's resolution
    assert read_yaml(p, ScenarioError, "scenario")[0]["name"] == "edited"


def test_setups_of_one_scenario_share_their_maps(tmp_path) -> None:
    p = tmp_path / "s.yaml"
    p.write_text(DOC)
    sc = load_scenario(p)
    a, b = sc.setup(0), sc.setup(1)
    assert a.world.known is b.world.known and a.world.true is b.world.true
    fresh = sc.base_grid().with_occupied(a.world.known.occupied)
    assert np.array_equal(a.world.known.distance.values, fresh.distance.values)
    assert a.start_pose != b.start_pose or a.seed != b.seed
