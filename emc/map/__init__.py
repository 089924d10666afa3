"""Maps from the course simulator's heightmaps, and a drawing of any world.

`python -m emc.map import IMAGE|YAML --out WORLD.json [--cabinet X,Y,HEADING ...|--cabinets squares]
[--start X,Y]` writes a hospital world file; `python -m emc.map show WORLD [--out PNG]` draws one.
`emc.map.world.load_any_world` (what `--world` uses) reads a world file, or a heightmap YAML with
its `NAME.world.json` sidecar. Nothing here imports the simulator.
"""
