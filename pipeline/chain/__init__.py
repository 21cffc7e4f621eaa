"""The motion chain: cueing joined to robot motion, frame by frame (a cueing algorithm chosen
by name, its stage, the robot stage, their costs), its records, and the chain as a service
over Zenoh with the publishers that feed it."""
