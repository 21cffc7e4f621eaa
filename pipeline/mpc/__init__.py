"""Model predictive cueing in the robot's joint space: the problem (the vestibular model and
the joints' integrators over a horizon), its clearance rows, the quadratic-programme solvers
and the cueing stage that runs it frame by frame."""
