"""The only place that joins cueing, robot motion and the robot link: the motion chain, the
main job (run), the live loop, the motion service and their records."""
