"""Robot motion: the head pose to joint setpoints (IK, trajectory limiting, the motion
stage), the workspace analysis and the neutral check."""
