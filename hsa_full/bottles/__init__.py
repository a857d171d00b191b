"""Bottles on Coasters: scenes of procedural bottles, coasters and clutter, the batched MDP with the authors'
grasp and place tests on object point clouds (the objects and the hand are :mod:`hsa_full.objects`)."""
