"""The simulated executor: a pymunk brush with the offset effect, uneven paper, an angled camera."""
