"""Maps from the course simulator's heightmaps, and a drawing of any world.

`python -m emc.map import IMAGE|YAML --out WORLD.json [--cabinet X,Y,HEADING ...|--cabinets squares]
[--start X,Y]` writes a hospital world file; `python -m emc.map show WORLD [--out PNG]` draws one.
`emc.world_file.load_world` reads a heightmap YAML (with its `NAME.world.json` sidecar) through
`emc.map.world.load_heightmap_world`. Nothing here imports the simulator.
"""
