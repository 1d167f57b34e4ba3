"""Simulation: references, the engine, results, scenarios."""

from .engine import Event, RunPlan, SimulationDiverged, SimulationError, run, simulate_system
from .references import LSPB, Hold, PerJoint, Poly9, Sine, Step
from .results import JointMetrics, SimResult
from .scenario import Scenario, ScenarioError, available, load_scenario, simulate

__all__ = ["Event", "RunPlan", "run", "SimulationDiverged", "SimulationError", "simulate_system", "LSPB", "Hold",
           "PerJoint", "Poly9", "Sine", "Step", "JointMetrics", "SimResult", "Scenario",
           "ScenarioError", "available", "load_scenario", "simulate"]
