"""The simulated world: scene files, geometry and markers, measurement of
states as integers, and the pybullet simulator."""
