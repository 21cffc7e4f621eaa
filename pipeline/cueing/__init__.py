"""Cueing: aircraft samples in, the pilot's head cue out (conditioning, scaling, washout,
tilt coordination, the vestibular model)."""
