"""The 3-D view of the cell in the browser (viser): the robot on its track as the collision
filter sees it, the cabin and the pilot's head, the scene's obstacles; a recorded run
replayed with a time slider, or a live flight followed as it runs; beside it the sensed
signals and each axis against its limits. Draws what it is given: it imports the robot's
model, never the chain that feeds it."""
