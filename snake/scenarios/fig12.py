"""Fig. 12 of the paper as a script: `python -m snake.scenarios.fig12` writes renders/fig12/ (both backends,
videos, figures, comparison). The scenario's configuration is snake.scenarios.catalog.SCENARIOS["fig12"]."""

from snake.scenarios.script import run_figure

if __name__ == "__main__":
    run_figure("fig12")
