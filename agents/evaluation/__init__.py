"""Evaluation: episodes of a policy, their statistics, comparisons, fan-out, the thesis's cases.

- ``runner``: one episode of a policy in an env → a JSON-ready record (the one episode runner).
- ``stats``: Wilson and bootstrap intervals, summaries of episode records, quality curves.
- ``evaluate``: seeded episodes of one policy → a summary with CIs.
- ``compare``: several policies (and env variants) on the same seeds; ``fanout``: with Ray.
- ``replicate``: the thesis's case studies beside the thesis's numbers.
"""
