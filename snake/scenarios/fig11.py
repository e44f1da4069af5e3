"""Fig. 11 of the paper as a script: `python -m snake.scenarios.fig11` writes renders/fig11/ (both backends,
videos, figures, comparison). The scenario's configuration is snake.scenarios.catalog.SCENARIOS["fig11"]."""

from snake.scenarios.script import run_figure

if __name__ == "__main__":
    run_figure("fig11")
