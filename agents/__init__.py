"""Correction policies and what is done with them.

- the policies: ``policy`` (the protocol, :func:`~agents.policy.make_policy`), ``rule`` (the
  thesis's §5.2 corrector), ``proportional``, ``obs`` (reading the env's observation), and
  ``learned`` (the slot network, training, behaviour cloning, the shipped ``models/``);
- ``evaluation``: episodes, statistics, comparisons, the thesis's case studies;
- ``run_log``: the logged run's record format and loop;
- ``reports``: pages and plots read back from records.

``docs/architecture.md`` says what each may import.
"""
