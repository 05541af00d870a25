"""Real-robot backend: motion-controller drivers, camera capture, safety envelope, run logs."""
