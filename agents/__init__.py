"""Correction policies: the thesis's rule corrector, baselines, and SB3 training/evaluation."""
