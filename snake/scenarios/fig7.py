"""Fig. 7 of the paper as a script: `python -m snake.scenarios.fig7` writes renders/fig7/ (both backends,
videos, figures, comparison). The scenario's configuration is snake.scenarios.catalog.SCENARIOS["fig7"]."""

from snake.scenarios.script import run_figure

if __name__ == "__main__":
    run_figure("fig7")
