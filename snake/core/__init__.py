"""Core math of the paper, pure numpy, no mujoco: kinematics (eq. 1-7), linear algebra, angles."""
