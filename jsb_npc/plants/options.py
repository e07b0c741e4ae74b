"""The vocabulary of plant options (no heavy imports: the scenario schema validates against it)."""

from __future__ import annotations

__all__ = ["PLANT_MODELS", "KINEMATICS", "THROTTLE_POLICIES", "INTEGRATORS", "DEFAULT_INTEGRATORS", "INPUT_DELAYS"]

#: paper: RK4 of Eq. (26); jsbsim: the paper-matching aircraft; jsbsim-full: full-nonlinear, variable speed;
#: jsbsim-aircraft: any JSBSim aircraft (plant.aircraft), its own engines and FCS, variable speed
PLANT_MODELS = ("paper", "jsbsim", "jsbsim-full", "jsbsim-aircraft")
#: jsbsim: JSBSim's exact 6-DOF kinematics; paper: the verification switch (the paper's small-angle alpha', beta')
KINEMATICS = ("jsbsim", "paper")
#: jsbsim-full's throttle: held at trim, idle, full, or a PI speed hold
THROTTLE_POLICIES = ("trim", "idle", "full", "speed-hold")
#: JSBSim integrator codes
INTEGRATORS = {"none": 0, "euler": 1, "trapezoidal": 2, "ab2": 3, "ab3": 4, "ab4": 5, "ab5": 9}
#: (rate rotational, rate translational, position rotational, position translational): the most
#: accurate set in the doublet study against RK4 of the paper model (docs/plants.md, "Integrators")
DEFAULT_INTEGRATORS = ("ab2", "euler", "ab2", "ab2")
#: how the jsbsim plant removes run()'s one-frame input delay: predict (default), refresh (the verification
#: path: a zero-length step after each control change), none (the delay accepted)
INPUT_DELAYS = ("predict", "refresh", "none")
