"""Backends that advance the planar state (omega, phi, gamma) under a control u."""
