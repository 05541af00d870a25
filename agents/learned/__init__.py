"""Learned correctors: the slot network, training (PPO/SAC via SB3), behaviour cloning, saved models.

``models/`` holds the shipped model (``slot_ppo.zip`` and its metadata).
"""
