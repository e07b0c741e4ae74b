"""jsb-npc: the nonlinear predictive flight controller of Eq. (12), flown against the paper model and JSBSim.

Typical use::

    from jsb_npc import load_case, run_scenario, load_run
    result = run_scenario(load_case("A1.2").with_overrides(["controller.q0=10"]))
    result.to_pandas(); result.metrics; result.plot("a12.png"); result.save("results")
    again = load_run("results/A1.2-paper")      # the same RunResult type, read back

The packages follow the data flow: scenario -> aircraft (design model) -> control <-> plants -> sim (loop)
-> runs (result, run folder, export) -> report / studies; `cli` is argument parsing only.
"""

from .lazy_names import lazy_names

#: where each name of the public API lives (imported on first use: `import jsb_npc` or `import jsb_npc.jit` loads
#: neither pandas, matplotlib, JSBSim nor the compiled core)
_WHERE = {
    "FlightCondition": "aircraft", "PaperAircraftModel": "aircraft", "derive_fc2": "aircraft",
    "load_flight_condition": "aircraft", "output_map": "aircraft", "CommandGenerator": "control",
    "ControllerError": "control", "ControllerSettings": "control", "PredictiveController": "control",
    "UserError": "errors", "PaperPlant": "plants", "Plant": "plants", "PlantError": "plants", "RunResult": "runs",
    "load_run": "runs", "Scenario": "scenario", "ScenarioError": "scenario", "load_case": "scenario",
    "load_scenario": "scenario", "parse_scenario": "scenario", "DepartureLimits": "sim", "Simulation": "sim",
    "build_simulation": "sim", "run_scenario": "sim", "load_study": "studies.store", "TimingError": "timing",
}


__getattr__, __dir__ = lazy_names(__name__, _WHERE)
del lazy_names  # dir() shows the public names and the package's own modules

__all__ = [
    "CommandGenerator", "ControllerError", "ControllerSettings", "PredictiveController", "FlightCondition",
    "derive_fc2", "load_flight_condition", "output_map", "PaperAircraftModel", "PaperPlant", "Plant", "PlantError",
    "RunResult", "load_run", "build_simulation", "run_scenario", "Scenario", "ScenarioError", "load_scenario",
    "parse_scenario", "load_case", "load_study", "DepartureLimits", "Simulation", "TimingError", "UserError",
]
