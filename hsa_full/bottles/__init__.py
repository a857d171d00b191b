"""Bottles on Coasters: procedural bottles, the 6-DoF hand pose, and the authors' grasp and place
tests on object point clouds (antipodal contacts in the closing region of the parallel-jaw hand)."""
