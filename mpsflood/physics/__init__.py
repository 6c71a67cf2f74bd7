"""The physics: the step recipe, the pressure solver, rigid bodies and the open boundaries."""
