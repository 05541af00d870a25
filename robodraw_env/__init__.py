"""robodraw_env: the Gymnasium env, its registration, the sim executor and vision."""
