"""The objects, hand and clouds that bottles on coasters and 6-DoF pick-place share (imports only the core):

* ``sets``       - procedural object sets: bottles (surfaces of revolution), coasters, clutter blocks;
* ``hand``       - the parallel-jaw hand in any 6-DoF pose and the authors' point-cloud grasp checks;
* ``clouds``     - a scene's world cloud from the object set and the slots' poses;
* ``footprints`` - the xy rectangles of rotated bounding boxes and their overlap test.
"""
