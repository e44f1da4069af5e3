"""Kinematic-vs-dynamics metrics of finished runs and the tables made of them."""
