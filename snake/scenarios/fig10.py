"""Fig. 10 of the paper as a script: `python -m snake.scenarios.fig10` writes renders/fig10/ (both backends,
videos, figures, comparison). The scenario's configuration is snake.scenarios.catalog.SCENARIOS["fig10"]."""

from snake.scenarios.script import run_figure

if __name__ == "__main__":
    run_figure("fig10")
