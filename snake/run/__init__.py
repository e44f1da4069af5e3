"""The closed loop: command pipeline, simulation loop, runner (outputs of a scenario run)."""
