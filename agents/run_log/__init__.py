"""Logged runs: the run directory's record format (``record``) and the loop that writes it (``loop``)."""
