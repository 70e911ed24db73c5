"""oos: an onboard autonomy executive for robotic servicing of modular satellites.

Subpackages, in the order data flows through them: `executive` (world state, HTN planner,
the executive node), `kin_core` (the C++ kinematics core and workspace model), `msgs` (the
wire contract), `sim` (the simulated arm and link), `ground` (a ground station), `cli`
(the `oos` command).
"""

__version__ = "0.2.0"
