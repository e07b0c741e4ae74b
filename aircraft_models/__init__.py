"""The project's aircraft data: flight conditions, airframe and the generated JSBSim aircraft.

This folder is the single source of truth. It ships inside the wheel as the data package
`jsb_npc.aircraft_models` (pyproject.toml maps it there) and is found with importlib.resources.
"""
