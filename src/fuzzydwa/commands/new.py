"""``fuzzydwa new world``: start a scenario file of your own from a commented template."""

from __future__ import annotations

from pathlib import Path

import click

from fuzzydwa.commands.options import examples

__all__ = ["new_group"]


@click.group("new", short_help="Write a commented file to start from (a world).",
             epilog=examples("fuzzydwa new world my_world.yaml --from trap-c",
                             "fuzzydwa new world my_world.yaml"))
def new_group() -> None:
    """Write a commented file to start from."""


@new_group.command("world", short_help="Write a commented scenario file to edit and run.",
                   epilog=examples(
                       "fuzzydwa new world my_world.yaml                  # a small example room",
                       "fuzzydwa new world my_world.yaml --from trap-c    # a bundled scenario",
                       "fuzzydwa new world tb3.yaml --map ../shared/data/ros_maps/"
                       "turtlebot3_world/map.yaml",
                       "fuzzydwa run my_world.yaml --seed 3"))
@click.argument("path", metavar="NAME.yaml", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--from", "base", default=None, metavar="SCENARIO",
              help="Start from a bundled scenario (see `fuzzydwa scenarios`) or a scenario file.")
@click.option("--map", "map_file", default=None, metavar="FILE",
              type=click.Path(dir_okay=False, path_type=Path),
              help="A map file (ROS .yaml, Moving AI .map, .npy or image) for the world; start "
                   "and goal are drawn in its free space.")
@click.option("--force", is_flag=True, help="Overwrite NAME.yaml if it exists.")
def world_command(path: Path, base: str | None, map_file: Path | None, force: bool) -> None:
    """Write NAME.yaml: every section of a scenario file, commented, ready for `fuzzydwa run`.

    Without --from or --map it is a 10 m x 8 m room with one obstacle of each kind; the keys
    not set are listed as comments with their defaults and units.
    """
    from fuzzydwa.errors import ScenarioError
    from fuzzydwa.scenario.build import load_scenario, scenario_hooks
    from fuzzydwa.scenario.template import world_template

    if path.suffix.lower() not in (".yaml", ".yml"):
        raise ScenarioError("a scenario file must end with .yaml or .yml", str(path))
    if path.exists() and not force:
        raise ScenarioError("exists already (pass --force to overwrite it)", str(path))
    spec = base_dir = None
    origin = ""
    if base is not None:
        hooks = scenario_hooks(load_scenario(base))
        if hooks.spec is None:
            raise ScenarioError("--from takes a bundled scenario or a scenario file", base)
        spec, base_dir = hooks.spec, hooks.base_dir
        origin = f" from {base}"
    if map_file is not None:
        origin += f" on the map {map_file}"
    text = world_template(path, base=spec, base_dir=base_dir, map_file=map_file, origin=origin)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    load_scenario(path).setup()  # start and goal free, goal reachable: checked once here
    click.echo(f"wrote {path}; run it with: fuzzydwa run {path}")
