"""``robocue run``: a scenario flown through the chain and the robot link, recorded, and what
is made of the record (the delivered motion, how the robot followed, the summary, the report)."""
