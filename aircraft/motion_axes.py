"""The six motion axes, in the order of every six-vector robocue keeps per axis: surge,
sway and heave (x, y, z), then roll, pitch and yaw. Specific forces and body rates of the
pilots, the scaling and the vestibular channels of cueing, the head envelope of the
workspace and the columns of the files that carry them are all in this order."""

MOTION_AXES = ("x", "y", "z", "roll", "pitch", "yaw")
