"""Scenarios named after the paper's figures (configuration only; running them is snake.run.simulate's job)."""

from snake.scenarios.catalog import SCENARIOS, ControllerSpec, Scenario, get_scenario, paper_initial_angles

__all__ = ["SCENARIOS", "ControllerSpec", "Scenario", "get_scenario", "paper_initial_angles"]
