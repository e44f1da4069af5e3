"""Rendering of logged trajectories (videos, GIFs, figures). Never steps physics."""
