"""One syntax of seeds and world numbers: campaign files, references and ``compare --seeds``."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

from fuzzydwa.bench.spec import parse_campaign
from fuzzydwa.cli import cli
from fuzzydwa.errors import ConfigError
from fuzzydwa.scenario.selection import expand_selection, parse_seeds


@pytest.mark.parametrize(("text", "seeds"), [
    (3, (0, 1, 2)), ("3", (0, 1, 2)), (np.int64(2), (0, 1)),   # a count, however written
    ("0-4", (0, 1, 2, 3, 4)), ("0-8:4", (0, 4, 8)),             # inclusive ranges
    ("0,3,5", (0, 3, 5)), ("5, 0-1", (5, 0, 1)),                # lists, in their order
    ([4, 2, 4], (4, 2)), ((np.int64(7),), (7,)),                # explicit seeds, no repeats
])
def test_one_syntax_for_every_seed_selection(text, seeds):
    assert parse_seeds(text) == seeds
    assert tuple(expand_selection(text) or ()) == seeds
    # the same text in a campaign file means the same seeds
    in_yaml = ([int(v) for v in text] if isinstance(text, list | tuple)
               else int(text) if isinstance(text, np.integer) else text)
    data = {"name": "c", "seeds": in_yaml, "planners": ["dwa"],
            "sources": [{"type": "scenario", "refs": ["open-field"]}]}
    assert tuple(parse_campaign(data, check_planners=False).spec.seed_list()) == seeds


@pytest.mark.parametrize("bad", ["x", "5-2", "1:2", "0", 0, "-1", [-1], "all", "", True])
def test_bad_seeds_name_the_option(bad):
    with pytest.raises(ConfigError) as info:
        parse_seeds(bad, "--seeds")
    assert info.value.where == "--seeds" and "seeds" in info.value.message


def test_compare_takes_every_form_of_seeds_on_the_command_line(tiny_room):
    room = str(tiny_room("tiny-seeds"))
    for arg, n in (("2", 2), ("1-2", 2), ("0,2", 2), ("3-3", 1)):
        res = CliRunner().invoke(cli, ["compare", room, "--planners", "dwa", "--seeds", arg,
                                       "--no-progress"])
        assert res.exit_code == 0, res.output
        assert f"{n} seed(s)" in res.output
    for arg in ("x", "0", "2-1"):
        res = CliRunner().invoke(cli, ["compare", room, "--planners", "dwa", "--seeds", arg,
                                       "--no-progress"])
        lines = [ln for ln in res.output.splitlines() if ln.strip()]
        assert res.exit_code == 2 and len(lines) == 1 and lines[0].startswith("error: --seeds")
