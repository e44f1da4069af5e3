"""Fig. 8 of the paper as a script: `python -m snake.scenarios.fig8` writes renders/fig8/ (both backends,
videos, figures, comparison). The scenario's configuration is snake.scenarios.catalog.SCENARIOS["fig8"]."""

from snake.scenarios.script import run_figure

if __name__ == "__main__":
    run_figure("fig8")
