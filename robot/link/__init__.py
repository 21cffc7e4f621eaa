"""The link to the robot controller: Zenoh sessions and messages, EGM, the bridge with its
reference player and guards, the process launcher; the mock controller in ``mock``."""
