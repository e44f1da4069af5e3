"""Fig. 9 of the paper as a script: `python -m snake.scenarios.fig9` writes renders/fig9/ (both backends,
videos, figures, comparison). The scenario's configuration is snake.scenarios.catalog.SCENARIOS["fig9"]."""

from snake.scenarios.script import run_figure

if __name__ == "__main__":
    run_figure("fig9")
